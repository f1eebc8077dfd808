#pragma once
// A wide bounding volume hierarchy: each node holds the boxes of up to `wide_width` children side by side
// (structure of arrays), so that one SIMD slab test tells which of them a ray enters: 8 with AVX2 (one AVX
// register per plane, Embree's BVH8), else 4 (SSE, BVH4). Collapsed from the binned-SAH binary BVH
// (accel/bvh.h) by opening the largest child until the node is full. A child is an interior node or a leaf;
// a leaf is one block of up to simd_width items of one kind, which its owner lays out for one SIMD test
// (spheres, quads, boxes) or tests one by one (media, instances). Built once; immutable while rendering.
// The width changes the order nodes are visited in, never which hit is nearest.

#include "accel/bvh.h"
#include "math/simd.h"

#include <algorithm>
#include <bit>
#include <functional>

namespace glint {

/// What a child of a wide node is: nothing, an interior node, or a leaf of an owner-defined kind
/// (wide_first_leaf_kind and above).
inline constexpr uint8_t wide_empty = 0;
inline constexpr uint8_t wide_node = 1;
inline constexpr uint8_t wide_first_leaf_kind = 2;

/// A child reference: a node index, or for a leaf the owner's index of its block.
struct WideRef {
    uint32_t index = 0;
    uint8_t kind = wide_empty;
};

/// A child reference packed into one word, as nodes and the traversal stack hold it: kind in the top four
/// bits, index below (so at most 2^28 nodes or blocks; build_wide_bvh checks).
inline constexpr uint32_t wide_index_bits = 28;
inline constexpr uint32_t wide_index_limit = 1u << wide_index_bits;
inline uint32_t pack_wide_ref(WideRef r) { return static_cast<uint32_t>(r.kind) << wide_index_bits | r.index; }
inline WideRef unpack_wide_ref(uint32_t packed) {
    return {packed & (wide_index_limit - 1), static_cast<uint8_t>(packed >> wide_index_bits)};
}

/// Children per node: one SIMD register of floats.
inline constexpr int wide_width = simd_width;
using WideFloats = WideF;

struct alignas(64) WideNode {
    /// Children's boxes, [plane][child]: planes lower x, y, z, then upper x, y, z. An empty slot has an
    /// empty box (+inf lower, -inf upper), which no ray enters.
    float bounds[6][wide_width];
    uint32_t child[wide_width];  ///< packed references (pack_wide_ref); 0 (wide_empty) in an empty slot
    /// Bit i set where slot i holds a child. A ray with a NaN component passes every slab test (the NaNs
    /// are dropped), so the empty slots must be masked out by this rather than by their boxes alone.
    uint8_t occupied = 0;
    WideRef ref(int i) const { return unpack_wide_ref(child[i]); }
};
static_assert(sizeof(WideNode) == (wide_width == 8 ? 256 : 128));

struct WideBvh {
    HugePageVector<WideNode> nodes;
    WideRef root;  ///< a leaf when everything fits in one block; then no box is tested before it
    Aabb bounds;
    bool empty() const { return root.kind == wide_empty; }
};

/// A leaf of items tested one by one (instances, media): their indices, ~0u in unused slots.
struct ItemBlock {
    uint32_t item[simd_width];
    ItemBlock() { std::fill(item, item + simd_width, ~0u); }
    /// The block of up to simd_width indices.
    static ItemBlock of(std::span<const uint32_t> items) {
        ItemBlock b;
        std::copy(items.begin(), items.end(), b.item);
        return b;
    }
};

/// Stores a leaf's items (indices into the build's input, all of `kind`) and returns the leaf's index.
using MakeWideLeaf = std::function<uint32_t(uint8_t kind, std::span<const uint32_t> items)>;

/// Builds a wide BVH over items with the given bounds and leaf kinds (each >= wide_first_leaf_kind).
/// Precondition: fewer than wide_index_limit items (compile_scene() refuses bigger groups), so that every
/// node and leaf index fits its packed reference.
/// `max_leaf_items` (1 to simd_width) bounds the items per leaf: 1 where an item costs much more than a box
/// test; `one_per_leaf_kinds` asks that for some kinds only (build_bvh).
WideBvh build_wide_bvh(std::span<const Aabb> item_bounds, std::span<const uint8_t> item_kinds,
                       const MakeWideLeaf& make_leaf, uint32_t max_leaf_items = simd_width, uint32_t one_per_leaf_kinds = 0);

/// A ray prepared for slab tests against wide nodes: origin, reciprocal direction, and for each axis which
/// plane row is the near one.
struct WideRay {
    WideFloats ox, oy, oz, ix, iy, iz;
    int near_x, near_y, near_z;  // 0..2 (lower row) or 3..5 (upper row)
    int far_x, far_y, far_z;  // the other row

    explicit GLINT_HOT_INLINE WideRay(const Ray& ray) {
        Vec3 inv = 1.0f / ray.direction;
        ox = WideFloats(ray.origin.x), oy = WideFloats(ray.origin.y), oz = WideFloats(ray.origin.z);
        ix = WideFloats(inv.x), iy = WideFloats(inv.y), iz = WideFloats(inv.z);
        // By the sign bit, so that a -0 direction (inv = -inf) takes the upper plane as its near one. In
        // arithmetic, not branches: a scattered ray's signs are random, and GCC made one of these a jump
        // that missed its prediction on a third of the rays.
        auto sign = [](float v) { return static_cast<int>(std::bit_cast<uint32_t>(v) >> 31); };
        near_x = 3 * sign(inv.x);
        near_y = 1 + 3 * sign(inv.y);
        near_z = 2 + 3 * sign(inv.z);
        far_x = near_x ^ 3;  // 0 <-> 3
        far_y = near_y ^ 5;  // 1 <-> 4
        far_z = near_z ^ 7;  // 2 <-> 5
    }
};

/// Which of a node's children the ray enters within (t_min, t_max), as bits, and their entry distances.
/// Planes are chosen near and far by the direction's sign, so a ray lying in a slab's plane gives NaN (0
/// times infinity) for that plane, which max_or_second / min_or_second drop: the closed slab holds the ray,
/// as in intersect_aabb(). The exit is widened by 2 ulps (Ize 2013) to stay conservative.
GLINT_HOT_INLINE int intersect_wide_node(const WideNode& node, const WideRay& r, float t_min, float t_max,
                                         WideFloats* entry) {
    using W = WideFloats;
    W nx = (W::load(node.bounds[r.near_x]) - r.ox) * r.ix;
    W ny = (W::load(node.bounds[r.near_y]) - r.oy) * r.iy;
    W nz = (W::load(node.bounds[r.near_z]) - r.oz) * r.iz;
    W fx = (W::load(node.bounds[r.far_x]) - r.ox) * r.ix;
    W fy = (W::load(node.bounds[r.far_y]) - r.oy) * r.iy;
    W fz = (W::load(node.bounds[r.far_z]) - r.oz) * r.iz;
    W enter = max_or_second(nx, max_or_second(ny, max_or_second(nz, W(t_min))));
    W exit = min_or_second(fx, min_or_second(fy, min_or_second(fz, W(t_max))));
    *entry = enter;
    return (enter <= exit * W(1.00000024f)).bits() & node.occupied;
}

/// traverse_wide_bvh as a state advanced a node or a leaf at a time (step()), for traverse_wide_bvh_pair.
/// The BVH's root is a node.
struct WideTraversal {
    struct Entry {  // no member initialisers: the stack must not be filled on every call
        float distance;
        uint32_t child;
    };
    // Each node pushes at most wide_width - 1 entries more than it pops; the binary build bounds the depth
    // by 40 + log2 of the item count plus three kind splits, and collapsing can only make it shallower.
    Entry stack[(wide_width - 1) * 80];
    int top = 0;
    uint32_t current = pack_wide_ref({0, wide_node});
    bool any = false, done = false;

    /// Of the children of `node` a ray enters (`mask`, not empty) at distances `entry`: the nearest becomes
    /// `current`, to visit next, while the others go onto the stack farthest first, so that the nearest of
    /// them comes off next. (The bundle query, intersect_scene_bundle, steps its own loop with these too.)
    GLINT_HOT_INLINE void enter_nearest(const WideNode& node, int mask, WideFloats entry) {
        int i0 = std::countr_zero(static_cast<unsigned>(mask));
        mask &= mask - 1;
        if (mask == 0) {  // one child entered: no order to find
            current = node.child[i0];
            return;
        }
        alignas(32) float distance[wide_width];
        entry.store(distance);
        int i1 = std::countr_zero(static_cast<unsigned>(mask));
        mask &= mask - 1;
        if (mask == 0) {  // two: the nearer next, the other on the stack
            if (distance[i1] < distance[i0]) std::swap(i0, i1);
            stack[top++] = {distance[i1], node.child[i1]};
            current = node.child[i0];
            return;
        }
        // Three or more: sorted onto the stack farthest first.
        Entry found[wide_width] = {{distance[i0], node.child[i0]}, {distance[i1], node.child[i1]}};
        int n = 2;
        for (; mask; mask &= mask - 1) {
            int i = std::countr_zero(static_cast<unsigned>(mask));
            found[n++] = {distance[i], node.child[i]};
        }
        for (int a = 1; a < n; ++a)
            for (int b = a; b > 0 && found[b - 1].distance < found[b].distance; --b) std::swap(found[b - 1], found[b]);
        for (int i = 0; i < n - 1; ++i) stack[top++] = found[i];
        current = found[n - 1].child;
    }

    /// Pops the next entry that starts before `t_max` (the closest hit so far, widened as the node test's
    /// exit) into `current`; false once there is none.
    GLINT_HOT_INLINE bool pop_before(float t_max) {
        for (;;) {
            if (top == 0) return false;
            const Entry& e = stack[--top];
            if (e.distance <= t_max * 1.00000024f) {
                current = e.child;
                return true;
            }
        }
    }

    /// The loop body of traverse_wide_bvh: one node or leaf, then (when the node entered no child, or
    /// after a leaf) the next entry from the stack; `done` once there is none.
    template <bool any_hit, class Leaf>
    GLINT_HOT_INLINE void step(const WideBvh& bvh, const WideRay& r, float t_min, float& t_max, Leaf&& leaf) {
        if ((current >> wide_index_bits) == wide_node) {
            const WideNode& node = bvh.nodes[current & (wide_index_limit - 1)];
            WideFloats entry;
            int mask = intersect_wide_node(node, r, t_min, t_max, &entry);
            if (mask != 0) {
                enter_nearest(node, mask, entry);
                return;
            }
        } else if (leaf(unpack_wide_ref(current), t_max)) {
            any = true;
            if constexpr (any_hit) {
                done = true;
                return;
            }
        }
        if (!pop_before(t_max)) done = true;
    }
};

/// Visits, nearest first, every leaf whose box the ray enters before `t_max`, skipping those that start
/// beyond a hit already found. `leaf(ref, t_max)` tests one leaf and shortens `t_max` on a closer hit,
/// returning true then. With `any_hit`, stops at the first leaf that reports a hit. Returns whether any did.
/// The ray comes prepared: one WideRay serves every BVH it goes through unchanged (a TLAS and the BLASes
/// of its identity instances).
template <bool any_hit, class Leaf>
GLINT_HOT_INLINE bool traverse_wide_bvh(const WideBvh& bvh, const WideRay& r, float t_min, float& t_max, Leaf&& leaf) {
    if (bvh.root.kind == wide_empty) return false;
    if (bvh.root.kind != wide_node) return leaf(bvh.root, t_max);
    WideTraversal state;
    do state.step<any_hit>(bvh, r, t_min, t_max, leaf);
    while (!state.done);
    return state.any;
}

/// traverse_wide_bvh for two rays at once, a step of each in turn while both go on, then of the other
/// alone, so that the core overlaps their chains of dependent loads and tests: each visits the same nodes
/// and leaves in the same order as alone, with its own bounds and leaf test. Returns whether each found a
/// hit, in bits 0 and 1. (Four rays, or two kept in arrays, measured slower on the book 1 cover.)
template <bool any_hit, class LeafA, class LeafB>
GLINT_HOT_INLINE int traverse_wide_bvh_pair(const WideBvh& bvh, const Ray& ray_a, float t_min_a, float& t_max_a, LeafA&& leaf_a,
                                            const Ray& ray_b, float t_min_b, float& t_max_b, LeafB&& leaf_b) {
    if (bvh.root.kind == wide_empty) return 0;
    if (bvh.root.kind != wide_node) return int(leaf_a(bvh.root, t_max_a)) | int(leaf_b(bvh.root, t_max_b)) << 1;
    const WideRay ra(ray_a), rb(ray_b);  // prepared only for a BVH of more than a leaf, as traverse_wide_bvh
    WideTraversal a, b;
    while (!a.done && !b.done) {
        a.step<any_hit>(bvh, ra, t_min_a, t_max_a, leaf_a);
        b.step<any_hit>(bvh, rb, t_min_b, t_max_b, leaf_b);
    }
    while (!a.done) a.step<any_hit>(bvh, ra, t_min_a, t_max_a, leaf_a);
    while (!b.done) b.step<any_hit>(bvh, rb, t_min_b, t_max_b, leaf_b);
    return int(a.any) | int(b.any) << 1;
}

/// traverse_wide_bvh for a ray not yet prepared; a BVH of one leaf or none needs no preparing.
template <bool any_hit, class Leaf>
bool traverse_wide_bvh(const WideBvh& bvh, const Ray& ray, float t_min, float& t_max, Leaf&& leaf) {
    if (bvh.root.kind == wide_empty) return false;
    if (bvh.root.kind != wide_node) return leaf(bvh.root, t_max);
    return traverse_wide_bvh<any_hit>(bvh, WideRay(ray), t_min, t_max, leaf);
}

}  // namespace glint
