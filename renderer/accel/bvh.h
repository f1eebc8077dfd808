#pragma once
// A binary bounding volume hierarchy, stored as a flat depth-first array of 32-byte nodes: the first child
// of an interior node follows it, the second is at `offset`. Built once; immutable while rendering.

#include "geometry/aabb.h"

#include <span>
#include <vector>

namespace glint {

struct BvhNode {
    Aabb bounds;
    uint32_t offset = 0;  ///< leaf: first entry in `Bvh::items`; interior: index of the second child
    uint16_t count = 0;  ///< number of items in a leaf; 0 for an interior node
    uint8_t axis = 0;  ///< split axis of an interior node, for front-to-back traversal
    uint8_t pad = 0;
    bool is_leaf() const { return count != 0; }
};
static_assert(sizeof(BvhNode) == 32);

struct Bvh {
    std::vector<BvhNode> nodes;
    std::vector<uint32_t> items;  ///< item indices in leaf order
    bool empty() const { return nodes.empty(); }
    Aabb bounds() const { return nodes.empty() ? Aabb{} : nodes[0].bounds; }
};

/// Builds a BVH over items with the given bounds (binned surface-area heuristic). Empty boxes are skipped.
Bvh build_bvh(std::span<const Aabb> item_bounds);

/// Visits, nearest node first, every leaf item whose node the ray enters before `t_max`. `hit(item, t_max)`
/// tests one item and shortens `t_max` on a closer hit, returning true then. Returns whether any item hit.
template <class HitItem>
bool traverse_bvh(const Bvh& bvh, const Ray& ray, float t_min, float& t_max, HitItem&& hit) {
    if (bvh.nodes.empty()) return false;
    Vec3 inv_dir = 1.0f / ray.direction;
    bool negative[3] = {inv_dir.x < 0.0f, inv_dir.y < 0.0f, inv_dir.z < 0.0f};
    uint32_t stack[64];
    int top = 0;
    uint32_t node_index = 0;
    bool any = false;
    for (;;) {
        const BvhNode& node = bvh.nodes[node_index];
        if (intersect_aabb(node.bounds, ray.origin, inv_dir, t_min, t_max) != infinity) {
            if (node.is_leaf()) {
                for (uint32_t i = 0; i < node.count; ++i) any |= hit(bvh.items[node.offset + i], t_max);
            } else {
                // Visit the child on the ray's near side of the split first.
                uint32_t first = node_index + 1, second = node.offset;
                if (negative[node.axis]) std::swap(first, second);
                stack[top++] = second;
                node_index = first;
                continue;
            }
        }
        if (top == 0) break;
        node_index = stack[--top];
    }
    return any;
}

}  // namespace glint
