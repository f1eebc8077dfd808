#pragma once
// A binary bounding volume hierarchy, stored as a flat depth-first array of 32-byte nodes: the first child
// of an interior node follows it, the second is at `offset`. The wide BVH that renders is collapsed from it
// (accel/wide_bvh.h).

#include "geometry/aabb.h"
#include "util/huge_pages.h"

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
    HugePageVector<BvhNode> nodes;
    HugePageVector<uint32_t> items;  ///< item indices in leaf order
    bool empty() const { return nodes.empty(); }
    Aabb bounds() const { return nodes.empty() ? Aabb{} : nodes[0].bounds; }
};

/// Builds a BVH over items with the given bounds (binned surface-area heuristic), with leaves of at most
/// `max_leaf_items` (1 to 8) items, all of one kind when `item_kinds` (one per item) is given. Empty boxes
/// are skipped. With `parallel`, big subtrees are built on threads of their own; the tree is the same.
/// Kinds whose bit is set in `one_per_leaf_kinds` (bit k for kind k < 32) get leaves of one item each: items
/// costly enough that a box test sparing one pays (media, whose test hashes the ray).
Bvh build_bvh(std::span<const Aabb> item_bounds, std::span<const uint8_t> item_kinds = {}, uint32_t max_leaf_items = 4,
              bool parallel = true, uint32_t one_per_leaf_kinds = 0);

}  // namespace glint
