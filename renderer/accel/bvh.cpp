#include "accel/bvh.h"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <thread>

namespace glint {
namespace {

constexpr int bin_count = 16;

/// A box in two SSE registers, x, y, z in the low lanes (the fourth is ignored). expand() takes the
/// minimum and maximum exactly as Aabb::expand (glm::min(a, b) is b < a ? b : a, which _mm_min_ps(b, a)
/// computes, NaN and signed zeros included), so bounds gathered here are the bits Aabb would give for the
/// same items in the same order.
struct Box4 {
    __m128 lo = _mm_set1_ps(infinity), hi = _mm_set1_ps(-infinity);
    void expand(__m128 l, __m128 h) {
        lo = _mm_min_ps(l, lo);
        hi = _mm_max_ps(h, hi);
    }
    void expand(const Box4& b) { expand(b.lo, b.hi); }
    void expand_point(__m128 p) { expand(p, p); }
    Aabb aabb() const {
        alignas(16) float l[4], h[4];
        _mm_store_ps(l, lo);
        _mm_store_ps(h, hi);
        return {Vec3(l[0], l[1], l[2]), Vec3(h[0], h[1], h[2])};
    }
};

/// An item as the builder moves it: 32 bytes, its box's corners in two registers, with its index and kind
/// in their fourth lanes (as bits, never computed with).
struct alignas(16) BuildItem {
    __m128 lo, hi;
    uint32_t index() const { return lane3(lo); }
    uint8_t kind() const { return static_cast<uint8_t>(lane3(hi)); }
    static uint32_t lane3(__m128 v) {  // SSE2 only: the portable build has no SSE4.1 extract
        return static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_shuffle_epi32(_mm_castps_si128(v), 3)));
    }
    /// Aabb::centroid()'s 0.5 * (lower + upper), lane by lane (the fourth lane masked to 0 first, so that no
    /// index bits are ever added as a denormal).
    __m128 centroid() const {
        const __m128 xyz = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
        return _mm_mul_ps(_mm_set1_ps(0.5f), _mm_add_ps(_mm_and_ps(lo, xyz), _mm_and_ps(hi, xyz)));
    }
    float centroid(int axis) const {
        alignas(16) float c[4];
        _mm_store_ps(c, centroid());
        return c[axis];
    }
};
static_assert(sizeof(BuildItem) == 32);

/// A node's range of items with its bounds and the bounds of its items' centroids.
struct Range {
    uint32_t begin, end;
    Box4 bounds, centroids;
};

// Subtrees of at least this many items, down to this depth, are built on their own threads (at most four
// at once): the tree is the same as a serial build's, node for node.
constexpr uint32_t parallel_items = 50000;
constexpr int parallel_depth = 2;

class Builder {
public:
    Builder(HugePageVector<BuildItem>& items, uint32_t max_leaf_items, bool parallel, uint32_t one_per_leaf_kinds)
        : m_items(items), m_max_leaf_items(max_leaf_items), m_parallel(parallel), m_one_per_leaf_kinds(one_per_leaf_kinds) {}

    /// The bounds of items [begin, end) and of their centroids, gathered in order.
    Range range_of(uint32_t begin, uint32_t end) const {
        Range r{begin, end, {}, {}};
        for (uint32_t i = begin; i < end; ++i) {
            r.bounds.expand(m_items[i].lo, m_items[i].hi);
            r.centroids.expand_point(m_items[i].centroid());
        }
        return r;
    }

    /// Builds the subtree of `range` (whose bounds the caller gathered: a parent's bins give its children's
    /// at no cost) and returns its root's index.
    uint32_t build(const Range& range, int depth) {
        const uint32_t begin = range.begin, end = range.end;
        uint32_t node_index = static_cast<uint32_t>(m_bvh.nodes.size());
        m_bvh.nodes.emplace_back();
        m_bvh.nodes[node_index].bounds = range.bounds.aabb();
        const Aabb centroid_bounds = range.centroids.aabb();
        uint32_t count = end - begin;
        if (count <= m_max_leaf_items) {
            // A leaf holds items of one kind: a mixed handful splits into the first item's kind and the rest.
            uint8_t kind = m_items[begin].kind();
            auto* split = std::partition(m_items.data() + begin, m_items.data() + end,
                                         [kind](const BuildItem& it) { return it.kind() == kind; });
            uint32_t mid = static_cast<uint32_t>(split - m_items.data());
            if (mid != end) {
                build(range_of(begin, mid), depth + 1);
                uint32_t second = build(range_of(mid, end), depth + 1);
                m_bvh.nodes[node_index].offset = second;
                return node_index;
            }
            // One kind: a leaf, unless its items go one per leaf (then split below, as a bigger node is).
            if (count == 1 || !one_per_leaf(kind)) return make_leaf(node_index, begin, end);
        }

        Vec3 extent = centroid_bounds.extent();
        int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
        uint32_t mid = begin;
        Range left, right;
        bool gathered = false;
        // The traversal stack holds 64 entries. Past depth 40 the builder splits at the median, which bounds
        // the depth by log2 of the item count whatever the input.
        if (extent[axis] > 0.0f && depth < 40) {
            // Binned SAH (Wald 2007): sweep bins from both sides, split at the cheapest boundary. Each bin
            // also gathers its items' centroids, so that the two sides' bounds come from the bins.
            Box4 bin_bounds[bin_count], bin_centroids[bin_count];
            uint32_t bin_items[bin_count] = {};
            const float lower = centroid_bounds.lower[axis];
            const float scale = bin_count / extent[axis];
            auto bin_of = [&](float c) {
                // Clamped as a float before the conversion: bounds that overflowed to infinity give NaN or
                // infinite positions here, which no int can hold (the fuzzer found a quad at 2e69).
                float f = (c - lower) * scale;
                if (!(f > 0.0f)) return 0;
                return f < static_cast<float>(bin_count - 1) ? static_cast<int>(f) : bin_count - 1;
            };
            for (uint32_t i = begin; i < end; ++i) {
                const BuildItem& it = m_items[i];
                alignas(16) float c[4];
                __m128 centroid = it.centroid();
                _mm_store_ps(c, centroid);
                int b = bin_of(c[axis]);
                bin_bounds[b].expand(it.lo, it.hi);
                bin_centroids[b].expand_point(centroid);
                ++bin_items[b];
            }
            float right_area[bin_count];
            uint32_t right_count[bin_count];
            Box4 acc;
            uint32_t n = 0;
            for (int b = bin_count - 1; b > 0; --b) {
                acc.expand(bin_bounds[b]);
                n += bin_items[b];
                right_area[b] = acc.aabb().area();
                right_count[b] = n;
            }
            float best_cost = infinity;
            int best_split = -1;
            acc = Box4{};
            n = 0;
            for (int b = 1; b < bin_count; ++b) {
                acc.expand(bin_bounds[b - 1]);
                n += bin_items[b - 1];
                if (n == 0 || right_count[b] == 0) continue;
                float cost = acc.aabb().area() * static_cast<float>(blocks_of(n)) +
                             right_area[b] * static_cast<float>(blocks_of(right_count[b]));
                if (cost < best_cost) {
                    best_cost = cost;
                    best_split = b;
                }
            }
            if (best_split >= 0) {
                auto* split = std::partition(m_items.data() + begin, m_items.data() + end,
                                             [&](const BuildItem& it) { return bin_of(it.centroid(axis)) < best_split; });
                mid = static_cast<uint32_t>(split - m_items.data());
                if (mid != begin && mid != end) {
                    // Without NaNs, minimum and maximum do not depend on the order they are taken in, so
                    // the bins' union is the bits a pass over each side's items would give. (Bounds with
                    // NaNs, from infinite input, may take other bits here; the tree stays valid.)
                    left = {begin, mid, {}, {}};
                    right = {mid, end, {}, {}};
                    for (int b = 0; b < bin_count; ++b) {
                        Range& side = b < best_split ? left : right;
                        side.bounds.expand(bin_bounds[b]);
                        side.centroids.expand(bin_centroids[b]);
                    }
                    gathered = true;
                }
            }
        }
        if (mid == begin || mid == end) {
            mid = begin + count / 2;
            std::nth_element(m_items.begin() + begin, m_items.begin() + mid, m_items.begin() + end,
                             [axis](const BuildItem& a, const BuildItem& b) { return a.centroid(axis) < b.centroid(axis); });
        }
        if (!gathered) {
            left = range_of(begin, mid);
            right = range_of(mid, end);
        }
        uint32_t second;
        if (m_parallel && count >= parallel_items && depth < parallel_depth) {
            // The two halves touch disjoint ranges of the items: build them apart, then append them in the
            // order a serial build lays them out.
            Builder left_builder(m_items, m_max_leaf_items, true, m_one_per_leaf_kinds),
                right_builder(m_items, m_max_leaf_items, true, m_one_per_leaf_kinds);
            std::thread worker([&] { left_builder.build(left, depth + 1); });
            right_builder.build(right, depth + 1);
            worker.join();
            append(left_builder.m_bvh);
            second = append(right_builder.m_bvh);
        } else {
            build(left, depth + 1);
            second = build(right, depth + 1);
        }
        m_bvh.nodes[node_index].offset = second;
        m_bvh.nodes[node_index].axis = static_cast<uint8_t>(axis);
        return node_index;
    }

    Bvh take() { return std::move(m_bvh); }

    /// Room for the leaves' list of `count` items.
    void reserve(size_t count) { m_bvh.items.reserve(count); }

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
        for (uint32_t i = begin; i < end; ++i) m_bvh.items.push_back(m_items[i].index());
        return node_index;
    }

    /// Items in a leaf are tested together, so a side costs its area times its leaves' worth of items
    /// (Embree's builders count blocks the same way): splits fall on multiples of the leaf size.
    uint32_t blocks_of(uint32_t items) const { return (items + m_max_leaf_items - 1) / m_max_leaf_items; }

    HugePageVector<BuildItem>& m_items;
    uint32_t m_max_leaf_items;
    bool m_parallel;
    uint32_t m_one_per_leaf_kinds;
    Bvh m_bvh;
};

}  // namespace

Bvh build_bvh(std::span<const Aabb> item_bounds, std::span<const uint8_t> item_kinds, uint32_t max_leaf_items,
              bool parallel, uint32_t one_per_leaf_kinds) {
    HugePageVector<BuildItem> items;
    items.reserve(item_bounds.size());
    for (size_t i = 0; i < item_bounds.size(); ++i) {
        const Aabb& b = item_bounds[i];
        if (b.empty()) continue;
        uint32_t kind = item_kinds.empty() ? 0u : item_kinds[i];
        items.push_back({_mm_setr_ps(b.lower.x, b.lower.y, b.lower.z, std::bit_cast<float>(static_cast<uint32_t>(i))),
                         _mm_setr_ps(b.upper.x, b.upper.y, b.upper.z, std::bit_cast<float>(kind))});
    }
    if (items.empty()) return {};
    Builder builder(items, std::clamp(max_leaf_items, 1u, 8u), parallel, one_per_leaf_kinds);
    builder.reserve(items.size());
    builder.build(builder.range_of(0, static_cast<uint32_t>(items.size())), 0);
    return builder.take();
}

}  // namespace glint
