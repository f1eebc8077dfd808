#include "accel/bvh.h"

#include <algorithm>
#include <thread>

namespace glint {
namespace {

constexpr int bin_count = 16;

struct BuildItem {
    Aabb bounds;
    Vec3 centroid;
    uint32_t index;
    uint8_t kind;
};

// Subtrees of at least this many items, down to this depth, are built on their own threads (at most four
// at once): the tree is the same as a serial build's, node for node.
constexpr uint32_t parallel_items = 50000;
constexpr int parallel_depth = 2;

class Builder {
public:
    Builder(std::vector<BuildItem>& items, uint32_t max_leaf_items, bool parallel, uint32_t one_per_leaf_kinds)
        : m_items(items), m_max_leaf_items(max_leaf_items), m_parallel(parallel), m_one_per_leaf_kinds(one_per_leaf_kinds) {}

    uint32_t build(uint32_t begin, uint32_t end, int depth) {
        uint32_t node_index = static_cast<uint32_t>(m_bvh.nodes.size());
        m_bvh.nodes.emplace_back();
        Aabb bounds, centroid_bounds;
        for (uint32_t i = begin; i < end; ++i) {
            bounds.expand(m_items[i].bounds);
            centroid_bounds.expand(m_items[i].centroid);
        }
        m_bvh.nodes[node_index].bounds = bounds;
        uint32_t count = end - begin;
        if (count <= m_max_leaf_items) {
            // A leaf holds items of one kind: a mixed handful splits into the first item's kind and the rest.
            uint8_t kind = m_items[begin].kind;
            auto* split = std::partition(m_items.data() + begin, m_items.data() + end,
                                         [kind](const BuildItem& it) { return it.kind == kind; });
            uint32_t mid = static_cast<uint32_t>(split - m_items.data());
            if (mid != end) {
                build(begin, mid, depth + 1);
                uint32_t second = build(mid, end, depth + 1);
                m_bvh.nodes[node_index].offset = second;
                return node_index;
            }
            // One kind: a leaf, unless its items go one per leaf (then split below, as a bigger node is).
            if (count == 1 || !one_per_leaf(kind)) return make_leaf(node_index, begin, end);
        }

        Vec3 extent = centroid_bounds.extent();
        int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
        uint32_t mid = begin;
        // The traversal stack holds 64 entries. Past depth 40 the builder splits at the median, which bounds
        // the depth by log2 of the item count whatever the input.
        if (extent[axis] > 0.0f && depth < 40) {
            // Binned SAH (Wald 2007): sweep bins from both sides, split at the cheapest boundary.
            Aabb bin_bounds[bin_count];
            uint32_t bin_items[bin_count] = {};
            float scale = bin_count / extent[axis];
            auto bin_of = [&](const BuildItem& it) {
                // Clamped as a float before the conversion: bounds that overflowed to infinity give NaN or
                // infinite positions here, which no int can hold (the fuzzer found a quad at 2e69).
                float f = (it.centroid[axis] - centroid_bounds.lower[axis]) * scale;
                if (!(f > 0.0f)) return 0;
                return f < static_cast<float>(bin_count - 1) ? static_cast<int>(f) : bin_count - 1;
            };
            for (uint32_t i = begin; i < end; ++i) {
                int b = bin_of(m_items[i]);
                bin_bounds[b].expand(m_items[i].bounds);
                ++bin_items[b];
            }
            float right_area[bin_count];
            uint32_t right_count[bin_count];
            Aabb acc;
            uint32_t n = 0;
            for (int b = bin_count - 1; b > 0; --b) {
                acc.expand(bin_bounds[b]);
                n += bin_items[b];
                right_area[b] = acc.area();
                right_count[b] = n;
            }
            float best_cost = infinity;
            int best_split = -1;
            acc = Aabb{};
            n = 0;
            for (int b = 1; b < bin_count; ++b) {
                acc.expand(bin_bounds[b - 1]);
                n += bin_items[b - 1];
                if (n == 0 || right_count[b] == 0) continue;
                float cost = acc.area() * static_cast<float>(blocks_of(n)) +
                             right_area[b] * static_cast<float>(blocks_of(right_count[b]));
                if (cost < best_cost) {
                    best_cost = cost;
                    best_split = b;
                }
            }
            if (best_split >= 0) {
                auto* split = std::partition(m_items.data() + begin, m_items.data() + end,
                                             [&](const BuildItem& it) { return bin_of(it) < best_split; });
                mid = static_cast<uint32_t>(split - m_items.data());
            }
        }
        if (mid == begin || mid == end) {
            mid = begin + count / 2;
            std::nth_element(m_items.begin() + begin, m_items.begin() + mid, m_items.begin() + end,
                             [axis](const BuildItem& a, const BuildItem& b) { return a.centroid[axis] < b.centroid[axis]; });
        }
        uint32_t second;
        if (m_parallel && count >= parallel_items && depth < parallel_depth) {
            // The two halves touch disjoint ranges of the items: build them apart, then append them in the
            // order a serial build lays them out.
            Builder left(m_items, m_max_leaf_items, true, m_one_per_leaf_kinds), right(m_items, m_max_leaf_items, true, m_one_per_leaf_kinds);
            std::thread worker([&] { left.build(begin, mid, depth + 1); });
            right.build(mid, end, depth + 1);
            worker.join();
            append(left.m_bvh);
            second = append(right.m_bvh);
        } else {
            build(begin, mid, depth + 1);
            second = build(mid, end, depth + 1);
        }
        m_bvh.nodes[node_index].offset = second;
        m_bvh.nodes[node_index].axis = static_cast<uint8_t>(axis);
        return node_index;
    }

    Bvh take() { return std::move(m_bvh); }

private:
    /// Appends a subtree built apart, moving its node and item indices past what is here; returns the index
    /// of its root.
    uint32_t append(const Bvh& sub) {
        uint32_t base_node = static_cast<uint32_t>(m_bvh.nodes.size()), base_item = static_cast<uint32_t>(m_bvh.items.size());
        for (BvhNode node : sub.nodes) {
            node.offset += node.is_leaf() ? base_item : base_node;
            m_bvh.nodes.push_back(node);
        }
        m_bvh.items.insert(m_bvh.items.end(), sub.items.begin(), sub.items.end());
        return base_node;
    }

    bool one_per_leaf(uint8_t kind) const { return kind < 32 && (m_one_per_leaf_kinds >> kind & 1u) != 0; }

    uint32_t make_leaf(uint32_t node_index, uint32_t begin, uint32_t end) {
        BvhNode& node = m_bvh.nodes[node_index];
        node.offset = static_cast<uint32_t>(m_bvh.items.size());
        node.count = static_cast<uint16_t>(end - begin);
        for (uint32_t i = begin; i < end; ++i) m_bvh.items.push_back(m_items[i].index);
        return node_index;
    }

    /// Items in a leaf are tested together, so a side costs its area times its leaves' worth of items
    /// (Embree's builders count blocks the same way): splits fall on multiples of the leaf size.
    uint32_t blocks_of(uint32_t items) const { return (items + m_max_leaf_items - 1) / m_max_leaf_items; }

    std::vector<BuildItem>& m_items;
    uint32_t m_max_leaf_items;
    bool m_parallel;
    uint32_t m_one_per_leaf_kinds;
    Bvh m_bvh;
};

}  // namespace

Bvh build_bvh(std::span<const Aabb> item_bounds, std::span<const uint8_t> item_kinds, uint32_t max_leaf_items,
              bool parallel, uint32_t one_per_leaf_kinds) {
    std::vector<BuildItem> items;
    items.reserve(item_bounds.size());
    for (size_t i = 0; i < item_bounds.size(); ++i) {
        if (item_bounds[i].empty()) continue;
        uint8_t kind = item_kinds.empty() ? 0 : item_kinds[i];
        items.push_back({item_bounds[i], item_bounds[i].centroid(), static_cast<uint32_t>(i), kind});
    }
    if (items.empty()) return {};
    Builder builder(items, std::clamp(max_leaf_items, 1u, 8u), parallel, one_per_leaf_kinds);
    builder.build(0, static_cast<uint32_t>(items.size()), 0);
    return builder.take();
}

}  // namespace glint
