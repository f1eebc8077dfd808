#include "accel/wide_bvh.h"

namespace glint {
namespace {

class Collapser {
public:
    Collapser(const Bvh& binary, std::span<const uint8_t> kinds, const MakeWideLeaf& make_leaf)
        : m_binary(binary), m_kinds(kinds), m_make_leaf(make_leaf) {}

    WideRef collapse(uint32_t binary_index) {
        const BvhNode& node = m_binary.nodes[binary_index];
        if (node.is_leaf()) {
            std::span<const uint32_t> items(m_binary.items.data() + node.offset, node.count);
            uint8_t kind = m_kinds[items[0]];
            return {m_make_leaf(kind, items), kind};
        }
        // Gather up to wide_width descendants: open the child with the largest surface area while there is
        // room.
        uint32_t children[wide_width] = {binary_index + 1, node.offset};
        int n = 2;
        while (n < wide_width) {
            int best = -1;
            float best_area = -1.0f;
            for (int i = 0; i < n; ++i) {
                const BvhNode& c = m_binary.nodes[children[i]];
                if (!c.is_leaf() && c.bounds.area() > best_area) {
                    best_area = c.bounds.area();
                    best = i;
                }
            }
            if (best < 0) break;
            uint32_t opened = children[best];
            children[best] = opened + 1;
            children[n++] = m_binary.nodes[opened].offset;
        }
        uint32_t wide_index = static_cast<uint32_t>(m_wide.nodes.size());
        m_wide.nodes.emplace_back();
        WideNode slots{};
        for (int i = 0; i < wide_width; ++i) {
            Aabb b = i < n ? m_binary.nodes[children[i]].bounds : Aabb{};
            for (int axis = 0; axis < 3; ++axis) {
                slots.bounds[axis][i] = b.lower[axis];
                slots.bounds[3 + axis][i] = b.upper[axis];
            }
        }
        for (int i = 0; i < n; ++i) {
            slots.child[i] = pack_wide_ref(collapse(children[i]));
            slots.occupied |= static_cast<uint8_t>(1u << i);
        }
        m_wide.nodes[wide_index] = slots;
        return {wide_index, wide_node};
    }

    WideBvh take() { return std::move(m_wide); }

private:
    const Bvh& m_binary;
    std::span<const uint8_t> m_kinds;
    const MakeWideLeaf& m_make_leaf;
    WideBvh m_wide;
};

}  // namespace

WideBvh build_wide_bvh(std::span<const Aabb> item_bounds, std::span<const uint8_t> item_kinds,
                       const MakeWideLeaf& make_leaf, uint32_t max_leaf_items, uint32_t one_per_leaf_kinds) {
    Bvh binary = build_bvh(item_bounds, item_kinds, std::min<uint32_t>(max_leaf_items, simd_width), true, one_per_leaf_kinds);
    if (binary.empty()) return {};
    Collapser collapser(binary, item_kinds, make_leaf);
    WideRef root = collapser.collapse(0);
    WideBvh wide = collapser.take();
    wide.root = root;
    wide.bounds = binary.bounds();
    return wide;
}

}  // namespace glint
