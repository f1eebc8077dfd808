#include "test_util.h"
#include <cstring>

#include "math/sampling.h"
#include "scene/builtin_scenes.h"

using namespace glint;
using glint::test::compile_ok;

namespace {

Vec3 random_vec(Rng& rng, float lo, float hi) {
    return Vec3(lo + (hi - lo) * rng.next_float(), lo + (hi - lo) * rng.next_float(), lo + (hi - lo) * rng.next_float());
}

/// A random scene of every bounded primitive kind, some in `groups` rotated, translated and scaled instances,
/// with a plane below all if asked; without moving spheres and media when `static_surfaces`.
Scene random_scene(uint64_t seed, int groups = 3, bool plane = false, bool static_surfaces = false) {
    Rng rng(seed, 99);
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.5f));
    uint32_t fog = add_isotropic(s, Color(0.8f));
    auto fill = [&](Group& g, int count) {
        for (int i = 0; i < count; ++i) {
            float kind = rng.next_float();
            Vec3 c = random_vec(rng, -20, 20);
            if (kind < 0.4f) {
                SphereShape sp{DVec3(c), 0.1f + 2.0f * rng.next_float(), std::nullopt};
                if (rng.next_float() < 0.3f && !static_surfaces) sp.center1 = DVec3(c + random_vec(rng, -2, 2));
                g.objects.push_back({sp, m});
            } else if (kind < 0.75f) {
                g.objects.push_back({QuadShape{DVec3(c), random_vec(rng, -3, 3), random_vec(rng, -3, 3)}, m});
            } else if (kind < 0.95f || static_surfaces) {
                g.objects.push_back({BoxShape{DVec3(c), DVec3(c + random_vec(rng, 0.1f, 3))}, m});
            } else {
                g.objects.push_back({SphereShape{c, 1.0f + rng.next_float(), std::nullopt}, fog, 0.3f});
            }
        }
    };
    fill(s.groups[0], 800);
    if (plane) s.groups[0].objects.push_back({PlaneShape{DVec3(0, -21, 0), Vec3(0, 1, 0)}, m});
    for (int k = 0; k < groups; ++k) {
        std::string name = "g";
        name += std::to_string(k);  // (GCC 12 gives a false -Wrestrict on "g" + std::to_string(k))
        uint32_t g = s.add_group(name);
        fill(s.groups[g], 60);
        s.groups[0].instances.push_back({g,
                                         {{TransformStep::Kind::scale, DVec3(0.5f + rng.next_float()), 0},
                                          {TransformStep::Kind::rotate, random_vec(rng, -1, 1), 360.0f * rng.next_float()},
                                          {TransformStep::Kind::translate, random_vec(rng, -10, 10), 0}}});
    }
    return s;
}

}  // namespace

TEST(Bvh, SameNearestHitAsBruteForceOnRandomScenes) {
    int hits = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        CompiledScene c = compile_ok(random_scene(seed));
        ASSERT_EQ(c.instances.size(), 4u);
        ASSERT_GT(c.blases[0].bvh.nodes.size(), 10u);
        Rng rng(seed, 7);
        for (int i = 0; i < 2500; ++i) {
            Ray r;
            r.origin = random_vec(rng, -30, 30);
            r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            r.time = rng.next_float();
            r.key = rng.next_u32();
            Hit a, b;
            bool ha = c.intersect(r, 1e-3f, infinity, &a);
            bool hb = c.intersect_brute_force(r, 1e-3f, infinity, &b);
            ASSERT_EQ(ha, hb) << "seed " << seed << " ray " << i;
            if (!ha) continue;
            ++hits;
            EXPECT_EQ(a.t, b.t) << "seed " << seed << " ray " << i;
            EXPECT_EQ(a.instance, b.instance);
            EXPECT_EQ(a.prim, b.prim);
        }
    }
    EXPECT_GT(hits, 3000);  // a good share of the 10,000 rays hit something: the comparison is not vacuous
}

// Several unbounded planes, along the axes and along none, beside a few spheres: the nearest hit is the
// nearest of each plane's own intersect_plane() and the spheres, the first plane on a tie, for the
// one-ray, pair and any-hit queries. (The brute-force reference shares the planes' code with the BVH's
// queries, so this checks that code against the one-plane test instead.)
TEST(Planes, TheNearestOfSeveralIsEachPlanesOwnNearestHit) {
    Scene s;
    const uint32_t m = add_lambertian(s, Color(0.5f));
    const Plane planes[] = {{Vec3(0, -2, 0), Vec3(0, 1, 0)},
                            {Vec3(3, 0, 0), Vec3(-1, 0, 0)},
                            {Vec3(0, 0, -4), normalize(Vec3(0.3f, 0.2f, 1.0f))},
                            {Vec3(0, 5, 0), Vec3(0, -1, 0)},
                            {Vec3(0, -2, 0), Vec3(0, 1, 0)}};  // the first again: ties go to the first
    for (const Plane& p : planes) s.groups[0].objects.push_back({PlaneShape{DVec3(p.point), p.normal}, m});
    for (int i = 0; i < 4; ++i) s.groups[0].objects.push_back({SphereShape{DVec3(-2.0 + 1.5 * i, 0, 0), 0.5, std::nullopt}, m});
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.planes.size(), 5u);
    Rng rng(5, 3);
    int plane_hits[5] = {}, sphere_hits = 0;
    for (int i = 0; i < 4000; ++i) {
        Ray r[2];
        for (Ray& ray : r) {
            ray.origin = random_vec(rng, -1.9f, 2.9f);
            ray.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        }
        Hit want[2];
        bool want_any[2] = {false, false};
        for (int k = 0; k < 2; ++k) {
            float t_max = infinity, t;
            for (uint32_t j = 0; j < 5; ++j)
                if (intersect_plane(planes[j], r[k], 0.0f, t_max, &t)) {
                    t_max = t, want_any[k] = true;
                    want[k].t = t, want[k].instance = plane_hit, want[k].prim = j;
                }
            Hit sphere;
            if (c.intersect_brute_force(r[k], 0.0f, infinity, &sphere) && sphere.instance != plane_hit && sphere.t < t_max)
                want[k] = sphere, want_any[k] = true;
        }
        Hit one, pair[2];
        const int found = c.intersect_pair_kernel<0>(r[0], &pair[0], r[1], &pair[1]);
        for (int k = 0; k < 2; ++k) {
            ASSERT_TRUE(want_any[k]) << i;  // every ray starts between the planes
            ASSERT_TRUE(c.intersect(r[k], 0.0f, infinity, &one)) << i;
            ASSERT_TRUE((found >> k) & 1) << i;
            for (const Hit* h : {&one, &pair[k]}) {
                EXPECT_EQ(h->t, want[k].t) << i;
                EXPECT_EQ(h->instance, want[k].instance) << i;
                EXPECT_EQ(h->prim, want[k].prim) << i;
            }
            EXPECT_TRUE(c.occluded(r[k], want[k].t * 1.001f)) << i;
            EXPECT_FALSE(c.occluded(r[k], want[k].t * 0.999f)) << i;
            if (want[k].instance == plane_hit) ++plane_hits[want[k].prim];
            else ++sphere_hits;
        }
    }
    for (int j = 0; j < 4; ++j) EXPECT_GT(plane_hits[j], 300) << j;  // each plane nearest for many rays
    EXPECT_EQ(plane_hits[4], 0);  // the copy of the first never wins its ties
    EXPECT_GT(sphere_hits, 300);
}

TEST(Bvh, LeavesCoverEveryItemOnceAndBoundsContainChildren) {
    Rng rng(5, 5);
    std::vector<Aabb> boxes;
    for (int i = 0; i < 5000; ++i) {
        Vec3 c = random_vec(rng, -100, 100);
        boxes.push_back(Aabb{c, c + random_vec(rng, 0, 2)});
    }
    boxes.push_back(Aabb{});  // empty boxes are left out
    Bvh bvh = build_bvh(boxes);
    std::vector<int> seen(boxes.size(), 0);
    for (size_t n = 0; n < bvh.nodes.size(); ++n) {
        const BvhNode& node = bvh.nodes[n];
        if (node.is_leaf()) {
            for (uint32_t i = 0; i < node.count; ++i) {
                uint32_t item = bvh.items[node.offset + i];
                ++seen[item];
                EXPECT_LE(node.bounds.lower.x, boxes[item].lower.x);
                EXPECT_GE(node.bounds.upper.z, boxes[item].upper.z);
            }
        } else {
            for (uint32_t child : {static_cast<uint32_t>(n + 1), node.offset}) {
                EXPECT_LE(node.bounds.lower.y, bvh.nodes[child].bounds.lower.y);
                EXPECT_GE(node.bounds.upper.y, bvh.nodes[child].bounds.upper.y);
            }
        }
    }
    for (size_t i = 0; i + 1 < boxes.size(); ++i) EXPECT_EQ(seen[i], 1) << i;
    EXPECT_EQ(seen.back(), 0);
}

// The builder takes a node's bounds from its parent's bins rather than from a pass over its items: each
// must still be exactly the box Aabb::expand gives over them (a bin given to the wrong side, or a side's
// bins left out, makes some node too big or too small).
TEST(Bvh, EveryNodesBoundsAreExactlyTheBoxOfItsItems) {
    Rng rng(8, 3);
    for (uint32_t leaf_items : {1u, 4u, 8u}) {
        std::vector<Aabb> boxes;
        std::vector<uint8_t> kinds;
        for (int i = 0; i < 20000; ++i) {
            // Clusters of equal centroids among scattered boxes, and two kinds, so that median and kind splits
            // happen beside the binned ones.
            Vec3 c = i % 5 == 0 ? Vec3(std::floor(rng.next_float() * 4.0f)) : random_vec(rng, -100, 100);
            boxes.push_back(Aabb{c, c + random_vec(rng, 0.01f, 2)});
            kinds.push_back(static_cast<uint8_t>(2 + (i % 7 == 0)));
        }
        Bvh bvh = build_bvh(boxes, kinds, leaf_items);
        // The box of each node's items, folded in leaf order, computed bottom-up from the back.
        std::vector<Aabb> expected(bvh.nodes.size());
        for (size_t n = bvh.nodes.size(); n-- > 0;) {
            const BvhNode& node = bvh.nodes[n];
            if (node.is_leaf())
                for (uint32_t i = 0; i < node.count; ++i) expected[n].expand(boxes[bvh.items[node.offset + i]]);
            else
                expected[n] = merge(expected[n + 1], expected[node.offset]);
        }
        for (size_t n = 0; n < bvh.nodes.size(); ++n)
            ASSERT_TRUE(bvh.nodes[n].bounds.lower == expected[n].lower && bvh.nodes[n].bounds.upper == expected[n].upper)
                << "node " << n << " of leaves of " << leaf_items;
    }
}

TEST(HugePageAllocator, BigBlocksAreHugePageAlignedAndSmallOnesKeepTheirTypesAlignment) {
    HugePageVector<WideNode> small(3);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(small.data()) % alignof(WideNode), 0u);
    HugePageVector<uint32_t> big;
    for (uint32_t i = 0; i < 3000000; ++i) big.push_back(i);  // grows through blocks under and over the threshold
    EXPECT_EQ(reinterpret_cast<uintptr_t>(big.data()) % HugePageAllocator<uint32_t>::huge_page, 0u);
    for (uint32_t i = 0; i < big.size(); i += 4099) ASSERT_EQ(big[i], i);
    HugePageVector<uint32_t> copy = big;
    EXPECT_EQ(copy, big);
}

TEST(Bvh, IdenticalCentroidsStillBuild) {
    std::vector<Aabb> boxes(10000, Aabb{Vec3(0), Vec3(1)});
    Bvh bvh = build_bvh(boxes);
    EXPECT_EQ(bvh.items.size(), boxes.size());
}

namespace {

/// Every leaf of a wide BVH, with the boxes on the path down to it.
void collect_leaves(const WideBvh& bvh, WideRef ref, std::vector<Aabb> path, std::vector<std::pair<WideRef, std::vector<Aabb>>>& out) {
    if (ref.kind != wide_node) {
        out.push_back({ref, path});
        return;
    }
    const WideNode& node = bvh.nodes[ref.index];
    for (int i = 0; i < wide_width; ++i) {
        bool occupied = node.occupied & (1 << i);
        EXPECT_EQ(occupied, node.ref(i).kind != wide_empty);
        if (!occupied) continue;
        std::vector<Aabb> p = path;
        p.push_back(Aabb{Vec3(node.bounds[0][i], node.bounds[1][i], node.bounds[2][i]),
                         Vec3(node.bounds[3][i], node.bounds[4][i], node.bounds[5][i])});
        collect_leaves(bvh, node.ref(i), p, out);
    }
}

}  // namespace

TEST(WideBvh, LeavesHoldEachItemOnceInBlocksOfOneKindInsideEveryBoxAbove) {
    Rng rng(8, 8);
    std::vector<Aabb> boxes;
    std::vector<uint8_t> kinds;
    for (int i = 0; i < 3000; ++i) {
        Vec3 c = random_vec(rng, -100, 100);
        boxes.push_back(Aabb{c, c + random_vec(rng, 0, 3)});
        kinds.push_back(static_cast<uint8_t>(wide_first_leaf_kind + rng.next_u32() % 3));
    }
    std::vector<std::vector<uint32_t>> leaves;
    std::vector<uint8_t> leaf_kinds;
    WideBvh bvh = build_wide_bvh(boxes, kinds, [&](uint8_t kind, std::span<const uint32_t> items) {
        leaves.emplace_back(items.begin(), items.end());
        leaf_kinds.push_back(kind);
        return static_cast<uint32_t>(leaves.size() - 1);
    });
    ASSERT_EQ(bvh.root.kind, wide_node);
    std::vector<std::pair<WideRef, std::vector<Aabb>>> found;
    collect_leaves(bvh, bvh.root, {}, found);
    EXPECT_EQ(found.size(), leaves.size());
    std::vector<int> seen(boxes.size(), 0);
    size_t full = 0;  // (random kinds side by side rarely fill a block)
    for (const auto& [ref, path] : found) {
        ASSERT_LT(ref.index, leaves.size());
        EXPECT_EQ(ref.kind, leaf_kinds[ref.index]);
        const std::vector<uint32_t>& items = leaves[ref.index];
        ASSERT_GE(items.size(), 1u);
        ASSERT_LE(items.size(), static_cast<size_t>(simd_width));
        full += items.size() == 4;
        for (uint32_t item : items) {
            ++seen[item];
            EXPECT_EQ(kinds[item], ref.kind) << "a leaf mixes kinds";
            for (const Aabb& box : path) {
                EXPECT_LE(box.lower.x, boxes[item].lower.x);
                EXPECT_LE(box.lower.y, boxes[item].lower.y);
                EXPECT_GE(box.upper.z, boxes[item].upper.z);
            }
        }
    }
    for (int s : seen) EXPECT_EQ(s, 1);
    (void)full;
}

TEST(WideBvh, ItemsOfOneKindFillMostBlocks) {
    Rng rng(10, 10);
    std::vector<Aabb> boxes;
    for (int i = 0; i < 4000; ++i) {
        Vec3 c = random_vec(rng, -100, 100);
        boxes.push_back(Aabb{c, c + random_vec(rng, 0, 3)});
    }
    std::vector<uint8_t> kinds(boxes.size(), wide_first_leaf_kind);
    size_t leaves = 0;
    WideBvh bvh = build_wide_bvh(boxes, kinds, [&](uint8_t, std::span<const uint32_t>) { return static_cast<uint32_t>(leaves++); });
    // The SAH counts blocks of simd_width, so leaves are mostly full.
    EXPECT_LT(leaves, 4000u * 10 / (33 * simd_width / 4));  // more than 3.3 (AVX2: 6.6) items per leaf
    // And nodes have more than three children on average: fewer nodes than half the leaves.
    EXPECT_LT(bvh.nodes.size(), leaves / 2);
}

TEST(WideBvh, KindsAskedOnePerLeafGetLeavesOfOneItemAndTheOthersStillShare) {
    // A huge box around everything (fog) and small ones of the same kind (a medium in a glass ball), beside
    // small items of another kind: the first kind's items each get a leaf, even a handful that would fit
    // one block, and the small ones keep boxes of their own that spare the big one's neighbours.
    Rng rng(12, 12);
    const uint8_t media = wide_first_leaf_kind + 2, spheres = wide_first_leaf_kind;
    for (int total : {3, 400}) {
        std::vector<Aabb> boxes{Aabb{Vec3(-5000.0f), Vec3(5000.0f)}};
        std::vector<uint8_t> kinds{media};
        for (int i = 1; i < total; ++i) {
            Vec3 c = random_vec(rng, -100, 100);
            boxes.push_back(Aabb{c, c + random_vec(rng, 0.5f, 3)});
            kinds.push_back(i % 3 == 1 ? media : spheres);
        }
        std::vector<int> seen(boxes.size(), 0);
        size_t shared = 0;
        WideBvh bvh = build_wide_bvh(boxes, kinds, [&](uint8_t kind, std::span<const uint32_t> items) {
            if (kind == media) {
                EXPECT_EQ(items.size(), 1u) << total << " items";
            } else {
                shared += items.size() > 1;
            }
            for (uint32_t item : items) {
                EXPECT_EQ(kinds[item], kind);
                ++seen[item];
            }
            return 0u;
        }, simd_width, 1u << media);
        for (int n : seen) EXPECT_EQ(n, 1);
        EXPECT_EQ(bvh.root.kind, wide_node);
        if (total == 400) {
            EXPECT_GT(shared, 0u) << "the other kind's leaves still hold several items";
        }
    }
    // Without the mask, the three items of one kind share the one leaf at the root.
    std::vector<Aabb> few{Aabb{Vec3(-5000.0f), Vec3(5000.0f)}, Aabb{Vec3(0), Vec3(1)}, Aabb{Vec3(5), Vec3(6)}};
    std::vector<uint8_t> few_kinds(3, media);
    int leaves = 0;
    WideBvh together = build_wide_bvh(few, few_kinds, [&](uint8_t, std::span<const uint32_t>) { return static_cast<uint32_t>(leaves++); });
    EXPECT_EQ(leaves, 1);
    EXPECT_EQ(together.root.kind, media);
}

TEST(WideBvh, AFewItemsMakeOneLeafAtTheRootAndNoneMakeAnEmptyTree) {
    std::vector<Aabb> boxes(3, Aabb{Vec3(0), Vec3(1)});
    std::vector<uint8_t> kinds(3, wide_first_leaf_kind);
    int calls = 0;
    WideBvh bvh = build_wide_bvh(boxes, kinds, [&](uint8_t, std::span<const uint32_t> items) {
        EXPECT_EQ(items.size(), 3u);
        return static_cast<uint32_t>(calls++);
    });
    EXPECT_EQ(bvh.root.kind, wide_first_leaf_kind);
    EXPECT_TRUE(bvh.nodes.empty());
    EXPECT_EQ(calls, 1);
    WideBvh none = build_wide_bvh({}, {}, [&](uint8_t, std::span<const uint32_t>) { return 0u; });
    EXPECT_TRUE(none.empty());
}

TEST(WideBvh, NodeTestMatchesTheScalarSlabTestAndKeepsRaysInAFacePlane) {
    Rng rng(9, 9);
    int entered = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        WideNode node{};
        Aabb boxes[wide_width];
        int used = 1 + trial % wide_width;  // the rest are empty slots, as the builder leaves them
        for (int i = 0; i < wide_width; ++i) {
            Vec3 c = random_vec(rng, -5, 5);
            boxes[i] = i < used ? Aabb{c, c + random_vec(rng, 0, 4)} : Aabb{};
            for (int a = 0; a < 3; ++a) node.bounds[a][i] = boxes[i].lower[a], node.bounds[3 + a][i] = boxes[i].upper[a];
            if (i < used) node.child[i] = pack_wide_ref({0, wide_first_leaf_kind}), node.occupied |= 1 << i;
        }
        Ray ray;
        ray.origin = random_vec(rng, -8, 8);
        ray.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        if (trial % 4 == 0) {
            // In the plane of a face, parallel to it: the closed slab holds the ray.
            int axis = static_cast<int>(rng.next_u32() % 3);
            ray.origin[axis] = boxes[0].lower[axis];
            ray.direction[axis] = (trial % 8 == 0) ? -0.0f : 0.0f;
        }
        WideFloats entry;
        int mask = intersect_wide_node(node, WideRay(ray), 0.0f, infinity, &entry);
        for (int i = 0; i < wide_width; ++i) {
            bool scalar = intersect_aabb(boxes[i], ray.origin, 1.0f / ray.direction, 0.0f, infinity) != infinity;
            EXPECT_EQ(bool(mask & (1 << i)), scalar) << "trial " << trial << " child " << i;
            entered += scalar;
        }
    }
    EXPECT_GT(entered, 500);  // about 2% of the ray-box pairs
}

TEST(WideBvh, RaysWithNaNsAreSafe) {
    CompiledScene c = compile_ok(random_scene(3));
    Ray ray;
    ray.origin = Vec3(0.0f);
    ray.direction = Vec3(std::numeric_limits<float>::quiet_NaN(), 0.0f, 1.0f);
    Hit hit;
    c.intersect(ray, 0.0f, infinity, &hit);  // must not read an empty slot (ASan and UBSan runs check)
    c.occluded(ray, infinity);
    ray.origin = Vec3(std::numeric_limits<float>::quiet_NaN());
    c.intersect(ray, 0.0f, infinity, &hit);
    SUCCEED();
}

TEST(Occlusion, AnyHitAgreesWithTheClosestHitWithinEveryDistance) {
    int occluded = 0, clear = 0;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        CompiledScene c = compile_ok(random_scene(seed));
        Rng rng(seed, 11);
        for (int i = 0; i < 3000; ++i) {
            Ray r;
            r.origin = random_vec(rng, -30, 30);
            r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            r.time = rng.next_float();
            r.key = rng.next_u32();
            // Distances just short of, at and beyond the nearest hit, and a random one.
            Hit nearest;
            bool any = c.intersect(r, 0.0f, infinity, &nearest);
            for (float t_max : {any ? nearest.t * 0.999f : 1.0f, any ? nearest.t : 2.0f, any ? nearest.t * 1.001f : 100.0f,
                                60.0f * rng.next_float(), infinity}) {
                Hit h;
                bool expected = c.intersect(r, 0.0f, t_max, &h);
                ASSERT_EQ(c.occluded(r, t_max), expected) << "seed " << seed << " ray " << i << " t_max " << t_max;
                (expected ? occluded : clear) += 1;
            }
        }
    }
    EXPECT_GT(occluded, 5000);
    EXPECT_GT(clear, 5000);
}

TEST(Bvh, ParallelBuildGivesTheSerialBuildsTreeNodeForNode) {
    Rng rng(12, 12);
    std::vector<Aabb> boxes;
    for (int i = 0; i < 300000; ++i) {
        Vec3 c = random_vec(rng, -1000, 1000);
        boxes.push_back(Aabb{c, c + random_vec(rng, 0, 3)});
    }
    Bvh serial = build_bvh(boxes, {}, 4, false), parallel = build_bvh(boxes, {}, 4, true);
    ASSERT_EQ(serial.nodes.size(), parallel.nodes.size());
    ASSERT_EQ(serial.items, parallel.items);
    for (size_t i = 0; i < serial.nodes.size(); ++i) {
        const BvhNode &a = serial.nodes[i], &b = parallel.nodes[i];
        ASSERT_TRUE(a.offset == b.offset && a.count == b.count && a.axis == b.axis && a.bounds.lower == b.bounds.lower &&
                    a.bounds.upper == b.bounds.upper)
            << "node " << i;
    }
}

namespace {

/// A room of quads with `boxes` rotated boxes in it, each its own group placed once by a rotation and a
/// translation, as the Cornell box's two are.
Scene room_with_rotated_boxes(uint64_t seed, int boxes, bool sphere = true) {
    Rng rng(seed, 5);
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.7f));
    Group& root = s.groups[0];
    root.objects.push_back({QuadShape{DVec3(-10, -10, -10), DVec3(20, 0, 0), DVec3(0, 20, 0)}, m});
    root.objects.push_back({QuadShape{DVec3(-10, -10, -10), DVec3(0, 0, 20), DVec3(20, 0, 0)}, m});
    root.objects.push_back({QuadShape{DVec3(-10, -10, -10), DVec3(0, 20, 0), DVec3(0, 0, 20)}, m});
    if (sphere) root.objects.push_back({SphereShape{DVec3(6, -7, 6), 2.0f, std::nullopt}, m});
    for (int k = 0; k < boxes; ++k) {
        uint32_t g = s.add_group("box" + std::to_string(k));
        DVec3 size(1.0 + 4.0 * rng.next_float(), 1.0 + 6.0 * rng.next_float(), 1.0 + 4.0 * rng.next_float());
        s.groups[g].objects.push_back({BoxShape{DVec3(0.0), size}, m});
        s.groups[0].instances.push_back({g,
                                         {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 360.0f * rng.next_float()},
                                          {TransformStep::Kind::translate, DVec3(random_vec(rng, -8, 4)), 0}}});
    }
    return s;
}

}  // namespace

// Scenes of one identity group and boxes placed each by its own transform skip the TLAS (the boxes are
// tested in one OrientedBoxBlock): the nearest hit, any-hit and transmittance queries must give exactly what
// the TLAS over the same instances gives, distance, instance, primitive and face alike.
TEST(OrientedBoxes, SameHitsAsTheTlasOverTheSameInstancesBitForBit) {
    EXPECT_EQ(compile_ok(*make_builtin_scene("cornell-box")).oriented_boxes.count, 2);
    EXPECT_EQ(compile_ok(*make_builtin_scene("cornell-smoke")).oriented_boxes.count, 0);  // media boxes
    EXPECT_EQ(compile_ok(random_scene(1)).oriented_boxes.count, 0);  // groups of many objects
    int box_hits = 0, blocked = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        CompiledScene fast = compile_ok(room_with_rotated_boxes(seed, 1 + static_cast<int>(seed) % simd_width));
        ASSERT_GT(fast.oriented_boxes.count, 0);
        CompiledScene tlas = fast;
        tlas.oriented_boxes.count = 0;  // the general path
        Rng rng(seed, 17);
        for (int i = 0; i < 4000; ++i) {
            Ray r;
            r.origin = random_vec(rng, -12, 12);
            if (i % 2 == 0) {
                r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            } else {  // at a box's corner or edge, where faces meet
                const InstancePrim& inst = fast.instances[fast.oriented_boxes.instance[i % fast.oriented_boxes.count]];
                const Aabb& box = fast.blases[inst.blas].boxes[0];
                Vec3 p(rng.next_float() < 0.5f ? box.lower.x : box.upper.x, rng.next_float() < 0.5f ? box.lower.y : box.upper.y,
                       rng.next_float() < 0.5f ? box.lower.z : box.upper.z);
                p[i % 3] = box.lower[i % 3] + (box.upper[i % 3] - box.lower[i % 3]) * rng.next_float();
                r.direction = inst.world_from_object.point(p) - r.origin;
            }
            r.key = rng.next_u32();
            Hit a, b;
            bool ha = fast.intersect(r, 0.0f, infinity, &a), hb = tlas.intersect(r, 0.0f, infinity, &b);
            ASSERT_EQ(ha, hb) << "seed " << seed << " ray " << i;
            if (ha) {
                ASSERT_EQ(a.t, b.t) << "seed " << seed << " ray " << i;
                ASSERT_EQ(a.instance, b.instance);
                ASSERT_EQ(a.prim, b.prim);
                ASSERT_EQ(a.face, b.face);
                ASSERT_EQ(a.uv, b.uv);
                box_hits += a.instance != fast.box_scene_root;
            }
            for (float t_max : {ha ? a.t : 10.0f, ha ? a.t * 1.001f : infinity, 20.0f * rng.next_float()}) {
                bool o = fast.occluded(r, t_max);
                ASSERT_EQ(o, tlas.occluded(r, t_max)) << "seed " << seed << " ray " << i;
                ASSERT_EQ(fast.transmittance(r, t_max), tlas.transmittance(r, t_max)) << "seed " << seed << " ray " << i;
                blocked += o;
            }
        }
    }
    EXPECT_GT(box_hits, 3000);  // the boxes are hit often: the comparison is not vacuous
    EXPECT_GT(blocked, 3000);
}

// A box scene whose room is one block of axis-aligned quads is traced a packet of rays at a time
// (intersect_packet): each lane must find exactly the hit the ray finds alone, distance, instance,
// primitive, face and quad coordinates alike, at the edges where the room's quads and the boxes' faces meet
// as elsewhere, and for directions with zero components.
// And occluded_packet() blocks exactly the shadow rays that transmittance_kernel() finds blocked alone.
TEST(RayPackets, SameHitsAsOneRayAtATimeBitForBit) {
    // The Cornell box's room is 6 quads: one leaf block where a register holds 8 (AVX2), a BVH of two in
    // SSE-only builds, which trace it one ray at a time.
    EXPECT_EQ(compile_ok(*make_builtin_scene("cornell-box")).packet_ready(), simd_width >= 6);
    EXPECT_FALSE(compile_ok(*make_builtin_scene("cornell-smoke")).packet_ready());  // media boxes
    EXPECT_FALSE(compile_ok(*make_builtin_scene("cover")).packet_ready());
    EXPECT_FALSE(compile_ok(room_with_rotated_boxes(1, 2)).packet_ready());  // a sphere in the room
    int quad_hits = 0, box_hits = 0, misses = 0, shadow_blocked = 0, shadow_clear = 0;
    for (uint64_t seed = 0; seed <= 4; ++seed) {
        CompiledScene c = seed == 0 ? compile_ok(*make_builtin_scene("cornell-box"))
                                    : compile_ok(room_with_rotated_boxes(seed, 1 + static_cast<int>(seed) % simd_width, false));
        if (seed == 0 && simd_width < 6) continue;
        ASSERT_TRUE(c.packet_ready()) << "seed " << seed;
        ASSERT_GT(c.packet_quad_count, 0);
        Aabb bounds = c.tlas.bounds;
        Vec3 size = bounds.upper - bounds.lower;
        Rng rng(seed, 23);
        for (int round = 0; round < 8000 / lane_width; ++round) {  // 8000 rays a scene, whatever the width
            RayPacket packet;
            Ray rays[lane_width];
            for (int lane = 0; lane < lane_width; ++lane) {
                Ray& r = rays[lane];
                Vec3 u(rng.next_float(), rng.next_float(), rng.next_float());
                r.origin = bounds.lower - 0.1f * size + 1.2f * size * u;
                int kind = (round * lane_width + lane) % 4;
                if (kind == 0) {
                    r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
                } else if (kind == 1) {  // at a box's corner or along its edge
                    uint32_t inst_index = c.oriented_boxes.instance[rng.next_u32() % c.oriented_boxes.count];
                    const InstancePrim& inst = c.instances[inst_index];
                    const Aabb& box = c.blases[inst.blas].boxes[0];
                    Vec3 p(rng.next_float() < 0.5f ? box.lower.x : box.upper.x, rng.next_float() < 0.5f ? box.lower.y : box.upper.y,
                           rng.next_float() < 0.5f ? box.lower.z : box.upper.z);
                    int axis = static_cast<int>(rng.next_u32() % 3);
                    p[axis] = box.lower[axis] + (box.upper[axis] - box.lower[axis]) * rng.next_float();
                    r.direction = inst.world_from_object.point(p) - r.origin;
                } else if (kind == 2) {  // at an edge or corner of the room's quads, where two or three meet
                    const PacketQuad& q = c.packet_quads[rng.next_u32() % static_cast<uint32_t>(c.packet_quad_count)];
                    const QuadPrim& quad = c.blases[c.instances[c.box_scene_root].blas].quads[q.prim];
                    float a = rng.next_float() < 0.5f ? 0.0f : 1.0f, b = rng.next_float();
                    if (rng.next_float() < 0.5f) std::swap(a, b);
                    if (rng.next_float() < 0.3f) b = std::round(b);
                    r.direction = (quad.q + a * quad.u + b * quad.v) - r.origin;
                } else {  // along the axes: zero components, some of them negative zeros
                    r.direction = Vec3(0.0f);
                    int axis = static_cast<int>(rng.next_u32() % 3);
                    r.direction[axis] = rng.next_float() < 0.5f ? -1.0f : 1.0f;
                    if (rng.next_float() < 0.5f) r.direction[(axis + 1) % 3] = -0.0f;
                    if (rng.next_float() < 0.3f) r.direction[(axis + 2) % 3] = 0.25f;
                }
                packet.set(lane, r);
            }
            Hit hits[lane_width];
            int found = c.intersect_packet(packet, hits);
            float nearest[lane_width];
            for (int lane = 0; lane < lane_width; ++lane) {
                Hit alone;
                bool hit = c.intersect_kernel<kernel_feature::emission | kernel_feature::transforms>(rays[lane], 0.0f, infinity, &alone);
                ASSERT_EQ(hit, ((found >> lane) & 1) != 0) << "seed " << seed << " round " << round << " lane " << lane;
                nearest[lane] = hit ? alone.t : 1e4f;
                if (!hit) {
                    ++misses;
                    continue;
                }
                const Hit& h = hits[lane];
                ASSERT_EQ(std::memcmp(&h.t, &alone.t, sizeof h.t), 0) << "seed " << seed << " round " << round << " lane " << lane;
                ASSERT_EQ(h.instance, alone.instance);
                ASSERT_EQ(h.prim, alone.prim);
                ASSERT_EQ(h.face, alone.face);
                ASSERT_EQ(std::memcmp(&h.uv, &alone.uv, sizeof h.uv), 0);
                ASSERT_EQ(h.kind, alone.kind);
                (h.instance == c.box_scene_root ? quad_hits : box_hits)++;
            }
            // Shadow rays: occluded_packet against the one-ray transmittance, for limits at the nearest hit
            // (which does not block: the interval is open), an ulp either side of it, short of it, beyond it.
            alignas(lane_align) float t_max[lane_width];
            for (int lane = 0; lane < lane_width; ++lane) {
                float t = nearest[lane];
                switch ((round + lane) % 5) {
                    case 0: t_max[lane] = t; break;
                    case 1: t_max[lane] = std::nextafter(t, infinity); break;
                    case 2: t_max[lane] = std::nextafter(t, 0.0f); break;
                    case 3: t_max[lane] = t * rng.next_float(); break;
                    default: t_max[lane] = t * (1.0f + 4.0f * rng.next_float()); break;
                }
            }
            int blocked = c.occluded_packet(packet, t_max);
            for (int lane = 0; lane < lane_width; ++lane) {
                float alone = c.transmittance_kernel<kernel_feature::emission | kernel_feature::transforms>(rays[lane], t_max[lane]);
                ASSERT_TRUE(alone == 0.0f || alone == 1.0f);
                ASSERT_EQ(alone == 0.0f, ((blocked >> lane) & 1) != 0)
                    << "seed " << seed << " round " << round << " lane " << lane << " t_max " << t_max[lane] << " hit " << nearest[lane];
                (alone == 0.0f ? shadow_blocked : shadow_clear)++;
            }
        }
    }
    EXPECT_GT(quad_hits, 10000);  // every kind of hit is met often: the comparison is not vacuous
    EXPECT_GT(box_hits, 5000);
    EXPECT_GT(misses, 1000);
    EXPECT_GT(shadow_blocked, 8000);
    EXPECT_GT(shadow_clear, 15000);
}

namespace {

/// intersect_pair_kernel<K> on `c` against intersect_kernel<K> for each ray alone, over `count` pairs of
/// random rays (origins in and around the scene, time and medium key random): the same hit bit for bit.
/// Returns how many of the rays hit something.
template <uint32_t K>
int check_pairs(const CompiledScene& c, uint64_t seed, int count) {
    Rng rng(seed, 43);
    Aabb bounds = c.tlas.empty() ? Aabb{Vec3(-22.0f), Vec3(22.0f)} : c.tlas.bounds;
    Vec3 size = bounds.upper - bounds.lower;
    int hits = 0;
    for (int i = 0; i < count; ++i) {
        Ray r[2];
        for (Ray& ray : r) {
            ray.origin = bounds.lower - 0.1f * size + 1.2f * size * Vec3(rng.next_float(), rng.next_float(), rng.next_float());
            ray.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float())) * (0.5f + rng.next_float());
            ray.time = rng.next_float();
            ray.key = rng.next_u32();
        }
        if (i % 7 == 0) r[1] = r[0];  // the same ray twice
        Hit pair[2], alone[2];
        const int found = c.intersect_pair_kernel<K>(r[0], &pair[0], r[1], &pair[1]);
        for (int k = 0; k < 2; ++k) {
            const bool hit = c.intersect_kernel<K>(r[k], 0.0f, infinity, &alone[k]);
            EXPECT_EQ(hit, ((found >> k) & 1) != 0) << "pair " << i << " ray " << k;
            if (!hit || ((found >> k) & 1) == 0) continue;
            ++hits;
            EXPECT_EQ(std::memcmp(&pair[k].t, &alone[k].t, sizeof(float)), 0) << "pair " << i << " ray " << k;
            EXPECT_EQ(pair[k].instance, alone[k].instance);
            EXPECT_EQ(pair[k].prim, alone[k].prim);
            EXPECT_EQ(pair[k].face, alone[k].face);
            EXPECT_EQ(std::memcmp(&pair[k].uv, &alone[k].uv, sizeof(Vec2)), 0);
            EXPECT_EQ(pair[k].kind, alone[k].kind);
        }
    }
    return hits;
}

}  // namespace

// The stream kernels trace two paths' segments in one query whose traversals interleave
// (CompiledScene::intersect_pair_kernel): each ray must find exactly what it finds alone, in a scene of one
// group (the interleaved traversal, media tested after the surfaces; in the cover, whose leaves are all
// spheres, the walk that never reads a leaf's kind) and in one with instances (the two rays one after the
// other).
TEST(RayPairs, EachFindsWhatItFindsAloneBitForBit) {
    constexpr uint32_t one_group = kernel_feature::motion | kernel_feature::media;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        CompiledScene c = compile_ok(random_scene(seed, 0, true));  // one group, placed as it is
        ASSERT_EQ(c.instances.size(), 1u);
        ASSERT_EQ(c.features.kernel_mask() & ~one_group, 0u);
        ASSERT_FALSE(c.planes.empty());
        EXPECT_FALSE(c.blases[c.instances[0].blas].spheres_only);  // the walk that reads each leaf's kind
        EXPECT_GT(check_pairs<one_group>(c, seed, 3000), 1000) << "seed " << seed;
        EXPECT_GT(check_pairs<kernel_feature::all>(c, seed, 500), 100) << "seed " << seed;
    }
    CompiledScene cover = compile_ok(*make_builtin_scene("cover"));
    EXPECT_EQ(cover.features.kernel_mask(), 0u);
    EXPECT_TRUE(cover.blases[cover.instances[0].blas].spheres_only);  // the walk that takes every leaf for spheres
    EXPECT_GT(check_pairs<0>(cover, 4, 3000), 1000);
    CompiledScene room = compile_ok(room_with_rotated_boxes(5, 3));
    EXPECT_NE(room.features.kernel_mask() & kernel_feature::transforms, 0u);
    EXPECT_GT(check_pairs<kernel_feature::transforms>(room, 5, 2000), 500);
}

namespace {

/// intersect_bundle_kernel<K> on `c` against intersect_kernel<K> for each lane's ray alone, over `count`
/// bundles of 1 to bundle_width rays: most from origins within `lens` of a point, aimed within `jitter` of one
/// direction towards `target` (± `target_size`), as a pixel's camera rays are; every fifth bundle of rays
/// in random directions. The same hit bit for bit. Returns how many lanes hit, and in `coherent` how many
/// bundles agree in every direction sign (those the bundle traversal takes).
template <uint32_t K>
int check_bundles(const CompiledScene& c, uint64_t seed, int count, Vec3 eye, float lens, Vec3 target, float target_size,
                  float jitter, int* coherent) {
    Rng rng(seed, 47);
    int hits = 0;
    *coherent = 0;
    for (int i = 0; i < count; ++i) {
        const int n = 1 + i % bundle_width;
        Ray r[bundle_width];
        Vec3 aim = normalize(target + target_size * random_vec(rng, -1, 1) - eye);
        for (int k = 0; k < n; ++k) {
            r[k].origin = eye + lens * random_vec(rng, -1, 1);
            r[k].direction = i % 5 == 4 ? sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()))
                                        : normalize(aim + jitter * random_vec(rng, -1, 1));
            if (i % 11 == 3 && k == n - 1) r[k].direction.x = 0.0f;  // a zero component: no interval
            r[k].key = rng.next_u32();
        }
        bool same_signs = true;
        for (int k = 0; k < n; ++k)
            for (int axis = 0; axis < 3; ++axis)
                same_signs = same_signs && r[k].direction[axis] != 0.0f &&
                             std::signbit(r[k].direction[axis]) == std::signbit(r[0].direction[axis]);
        *coherent += same_signs;
        Hit bundle[bundle_width];
        const int found = c.intersect_bundle_kernel<K>(r, n, bundle);
        EXPECT_EQ(found >> n, 0) << "bundle " << i << ": a lane past the count";
        for (int k = 0; k < n; ++k) {
            Hit alone;
            const bool hit = c.intersect_kernel<K>(r[k], 0.0f, infinity, &alone);
            EXPECT_EQ(hit, ((found >> k) & 1) != 0) << "bundle " << i << " lane " << k;
            if (!hit || ((found >> k) & 1) == 0) continue;
            ++hits;
            EXPECT_EQ(std::memcmp(&bundle[k].t, &alone.t, sizeof(float)), 0) << "bundle " << i << " lane " << k;
            EXPECT_EQ(bundle[k].instance, alone.instance);
            EXPECT_EQ(bundle[k].prim, alone.prim) << "bundle " << i << " lane " << k;
            EXPECT_EQ(bundle[k].face, alone.face);
            EXPECT_EQ(std::memcmp(&bundle[k].uv, &alone.uv, sizeof(Vec2)), 0);
            EXPECT_EQ(bundle[k].kind, alone.kind);
        }
    }
    return hits;
}

}  // namespace

// The stream kernels find a group of camera rays' first hits in one bundle query
// (CompiledScene::intersect_bundle_kernel): one traversal for all, its nodes tested with the bundle's
// interval. Each lane must find exactly what it finds alone: on the cover (spheres and the plane, camera-like
// bundles from its eye and bundles from points inside the field), in a scene of quads, boxes and spheres
// of one group, and where the kernel or the scene takes no bundle (the rays then go two at a time).
TEST(RayBundles, EachLaneFindsWhatItFindsAloneBitForBit) {
    CompiledScene cover = compile_ok(*make_builtin_scene("cover"));
    ASSERT_EQ(cover.features.kernel_mask(), 0u);
    EXPECT_TRUE(cover.bundle_ready_kernel<0>());
    int coherent = 0;
    // A pixel's camera rays: the lens is 0.05 across, a pixel about 0.0008 radians.
    EXPECT_GT(check_bundles<0>(cover, 1, 4000, Vec3(13, 2, 3), 0.05f, Vec3(0), 12.0f, 0.0008f, &coherent), 9000);
    EXPECT_GT(coherent, 2800);
    // Wider bundles from inside the field (every lane from nearly one point): more leaves, more plane hits.
    EXPECT_GT(check_bundles<0>(cover, 2, 4000, Vec3(1, 0.3f, 1), 0.01f, Vec3(0, -0.5f, 0), 8.0f, 0.05f, &coherent), 8000);
    EXPECT_GT(coherent, 2000);
    for (uint64_t seed = 1; seed <= 2; ++seed) {
        Scene s = random_scene(seed, 0, true, true);
        if (seed == 2)  // a plane along no axis too, tested lane by lane
            s.groups[0].objects.push_back({PlaneShape{DVec3(0, 0, -25), normalize(Vec3(0.2f, 0.3f, 1.0f))}, 0});
        CompiledScene c = compile_ok(s);
        ASSERT_EQ(c.features.kernel_mask(), 0u);
        ASSERT_EQ(c.planes.size(), seed);
        EXPECT_TRUE(c.bundle_ready_kernel<0>());
        EXPECT_GT(check_bundles<0>(c, seed, 3000, Vec3(0, 5, 30), 0.2f, Vec3(0), 20.0f, 0.01f, &coherent), 5000);
        EXPECT_GT(coherent, 1500);
    }
    // Kernels with motion or media, and scenes with instances, take no bundle: the same hits two at a time.
    constexpr uint32_t one_group = kernel_feature::motion | kernel_feature::media;
    CompiledScene moving = compile_ok(random_scene(3, 0, true));
    EXPECT_FALSE(moving.bundle_ready_kernel<one_group>());
    EXPECT_GT(check_bundles<one_group>(moving, 3, 1000, Vec3(0, 5, 30), 0.2f, Vec3(0), 20.0f, 0.01f, &coherent), 1000);
    CompiledScene room = compile_ok(room_with_rotated_boxes(5, 3));
    EXPECT_FALSE(room.bundle_ready_kernel<kernel_feature::transforms>());
    EXPECT_GT(check_bundles<kernel_feature::transforms>(room, 5, 1000, Vec3(0, 0, 30), 0.2f, Vec3(0), 10.0f, 0.01f, &coherent),
              2000);
}

// A medium whose bounds hold the rest of its group (final's fog) stays out of the group's BVH and is tested
// by every query after it (CompiledScene::filling_media): the group's box shrinks to its surfaces, and the
// nearest hit, any-hit and transmittance queries give what they give with the fog inside the BVH. The fog
// is a sphere or a box, around one group alone or beside transformed instances; the pair query too.
TEST(FillingMedia, SameHitsAsWithTheMediumInsideTheBvh) {
    int fog_hits = 0, pairs = 0, shadowed = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        const int groups = seed % 2 == 0 ? 0 : 2;
        Scene s = random_scene(seed, groups, seed == 2);
        uint32_t fog = add_isotropic(s, Color(0.9f));
        if (seed <= 2)
            s.groups[0].objects.push_back({SphereShape{DVec3(1, 2, 3), 60.0, std::nullopt}, fog, 0.02f});
        else
            s.groups[0].objects.push_back({BoxShape{DVec3(-40), DVec3(45)}, fog, 0.02f});
        const uint32_t fog_prim = static_cast<uint32_t>(s.groups[0].objects.size() - 1 - (seed == 2));  // planes hold no prim
        CompileOptions inside;
        inside.filling_media = false;
        CompiledScene fast = compile_ok(s);
        Result<CompiledScene> slow_or = compile_scene(s, inside);
        ASSERT_TRUE(slow_or.ok());
        const CompiledScene& slow = slow_or.value();
        ASSERT_EQ(fast.filling_media.size(), 1u) << "seed " << seed;
        ASSERT_EQ(fast.filling_media[0].prim, fog_prim);
        EXPECT_TRUE(slow.filling_media.empty());
        const Aabb& small = fast.blases[0].bvh.bounds;
        const Aabb& big = slow.blases[0].bvh.bounds;
        EXPECT_LT(small.area(), 0.5f * big.area()) << "the group's box should be its surfaces'";
        Rng rng(seed, 23);
        for (int i = 0; i < 3000; ++i) {
            Ray r;
            r.origin = random_vec(rng, -30, 30);
            r.direction = (0.5f + rng.next_float()) * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            r.time = rng.next_float();
            r.key = rng.next_u32();
            Hit a, b, brute;
            const bool ha = fast.intersect(r, 0.0f, infinity, &a), hb = slow.intersect(r, 0.0f, infinity, &b);
            ASSERT_EQ(ha, hb) << "seed " << seed << " ray " << i;
            ASSERT_EQ(ha, fast.intersect_brute_force(r, 0.0f, infinity, &brute));
            if (ha) {
                ASSERT_EQ(std::memcmp(&a.t, &b.t, sizeof(float)), 0) << "seed " << seed << " ray " << i;
                ASSERT_EQ(a.instance, b.instance);
                ASSERT_EQ(a.prim, b.prim);
                ASSERT_EQ(a.kind, b.kind);
                ASSERT_EQ(a.prim, brute.prim);
                fog_hits += a.instance == 0 && a.prim == fog_prim;
            }
            for (float t_max : {ha ? a.t : 10.0f, ha ? a.t * 1.001f : infinity, 80.0f * rng.next_float()}) {
                ASSERT_EQ(fast.occluded(r, t_max), slow.occluded(r, t_max)) << "seed " << seed << " ray " << i;
                // The fog's optical depth is summed last rather than where the traversal met it: the same
                // bits but where a third medium's order changes the rounding.
                const float ft = fast.transmittance(r, t_max), st = slow.transmittance(r, t_max);
                ASSERT_NEAR(ft, st, 1e-6f * st) << "seed " << seed << " ray " << i << " t_max " << t_max;
                shadowed += ft < 0.999f && ft > 0.0f;
            }
        }
        if (groups == 0) pairs += check_pairs<kernel_feature::motion | kernel_feature::media>(fast, seed, 1000);
    }
    EXPECT_GT(fog_hits, 1000);  // the fog is hit often: the comparison is not vacuous
    EXPECT_GT(shadowed, 3000);
    EXPECT_GT(pairs, 1000);
    // Final's fog is one; a group placed by a transform keeps its media in its BVH (cornell-smoke's).
    EXPECT_EQ(compile_ok(*make_builtin_scene("final")).filling_media.size(), 1u);
    EXPECT_TRUE(compile_ok(*make_builtin_scene("cornell-smoke")).filling_media.empty());
}

namespace {

/// How many leaves of each kind a wide BVH has (index: the kind).
std::array<int, 16> leaf_kinds(const WideBvh& bvh) {
    std::array<int, 16> count{};
    if (bvh.root.kind != wide_node) {
        count[bvh.root.kind] += bvh.root.kind != wide_empty;
        return count;
    }
    for (const WideNode& node : bvh.nodes)
        for (uint32_t child : node.child)
            if (uint32_t kind = child >> wide_index_bits; kind >= wide_first_leaf_kind) ++count[kind];
    return count;
}

}  // namespace

// A medium's free flight is decided on its whole part of the ray, and t_max only cuts the hit off: so the
// answer at any t_max is the answer at infinity kept when it lies before t_max, bit for bit, which lets a
// query test dense media as soon as it meets them and thin ones once its surfaces have shortened the ray.
TEST(Media, TheFlightsDecisionIsTheSameWhateverTheQuerysTMax) {
    Scene s;
    uint32_t fog = add_isotropic(s, Color(0.8f));
    s.groups[0].objects.push_back({SphereShape{DVec3(0, 0, 0), 3.0, std::nullopt}, fog, 0.4f});
    s.groups[0].objects.push_back({BoxShape{DVec3(4, -2, -2), DVec3(9, 2, 2)}, fog, 0.05f});
    CompiledScene c = compile_ok(s);
    const Blas& blas = c.blases[0];
    Rng rng(5, 6);
    int hits = 0, cut = 0;
    for (int i = 0; i < 20000; ++i) {
        Ray r;
        const uint32_t prim = i % 2;
        r.origin = random_vec(rng, -6, 11);
        const Vec3 target = prim == 0 ? random_vec(rng, -3, 3) : Vec3(6.5f, 0, 0) + random_vec(rng, -2, 2);  // (inside or not)
        r.direction = (0.5f + rng.next_float()) * normalize(target - r.origin);
        r.key = rng.next_u32();
        const float world_length = length(r.direction);
        float t_far = 0.0f;
        Vec2 uv;
        uint8_t face;
        const bool far = intersect_primitive(blas, prim, 0, r, world_length, 0.0f, infinity, &t_far, &uv, &face);
        hits += far;
        for (float t_max : {far ? t_far : 1.0f, far ? std::nextafter(t_far, infinity) : 5.0f, far ? 0.999f * t_far : 10.0f,
                            far ? 1.001f * t_far : 20.0f, 15.0f * rng.next_float()}) {
            float t = 0.0f;
            const bool near = intersect_primitive(blas, prim, 0, r, world_length, 0.0f, t_max, &t, &uv, &face);
            ASSERT_EQ(near, far && t_far < t_max) << "ray " << i << " prim " << prim << " t_max " << t_max;
            if (near) {
                ASSERT_EQ(std::memcmp(&t, &t_far, sizeof(float)), 0) << "ray " << i;
            }
            cut += far && !near;
        }
    }
    EXPECT_GT(hits, 3000);
    EXPECT_GT(cut, 3000);
}

// Media whose optical depth along their box's diagonal is 2 or more get leaves of their own kind, tested as
// soon as a walk meets them; thin ones are deferred. Both kinds in one random scene, against brute force.
TEST(Media, DenseAndThinMediaFindTheBruteForceHitsBitForBit) {
    Rng rng(8, 9);
    Scene s = random_scene(8, 0, false);
    uint32_t fog = add_isotropic(s, Color(0.7f));
    std::vector<Vec3> centres;
    for (int i = 0; i < 40; ++i) {
        centres.push_back(random_vec(rng, -20, 20));
        const float radius = 0.5f + 2.0f * rng.next_float();
        s.groups[0].objects.push_back({SphereShape{DVec3(centres.back()), radius, std::nullopt}, fog, i % 2 ? 2.0f : 0.05f});
    }
    CompiledScene c = compile_ok(s);
    const std::array<int, 16> kinds = leaf_kinds(c.blases[0].bvh);
    EXPECT_GE(kinds[leaf_dense_media], 20);
    EXPECT_GE(kinds[leaf_items], 20);
    int medium_hits = 0;
    for (int i = 0; i < 5000; ++i) {
        Ray r;
        r.origin = random_vec(rng, -25, 25);
        r.direction = i % 2 ? sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()))
                            : normalize(centres[i / 2 % centres.size()] + random_vec(rng, -1, 1) - r.origin);  // at a medium
        r.time = rng.next_float();
        r.key = rng.next_u32();
        Hit a, b;
        const bool ha = c.intersect(r, 0.0f, infinity, &a), hb = c.intersect_brute_force(r, 0.0f, infinity, &b);
        ASSERT_EQ(ha, hb) << "ray " << i;
        if (!ha) continue;
        ASSERT_EQ(std::memcmp(&a.t, &b.t, sizeof(float)), 0) << "ray " << i;
        ASSERT_EQ(a.prim, b.prim) << "ray " << i;
        medium_hits += a.kind == SurfaceKind::medium;
        ASSERT_EQ(c.occluded(r, a.t), false) << "ray " << i;  // nothing before the nearest hit
        ASSERT_EQ(c.occluded(r, std::nextafter(a.t, infinity)), true) << "ray " << i;
    }
    EXPECT_GT(medium_hits, 500);
}

// A ray that starts inside an isolated medium (a static one that nothing but a few spheres of its group
// comes near: final's subsurface in its glass ball) tests it and those spheres first, and skips the BVH
// when their nearest hit lies before the medium's exit. Told where it starts or not, a query finds the same
// hit bit for bit, the brute force's too; a medium something else reaches into is not isolated.
TEST(Media, AQueryFromInsideAnIsolatedMediumFindsWhatItFindsUntold) {
    Scene s = random_scene(12, 1, false, true);
    // random_scene's objects lie within 23 of the origin; these media lie beyond it.
    uint32_t fog = add_isotropic(s, Color(0.8f)), glass = add_dielectric(s, 1.5f), white = add_lambertian(s, Color(0.7f));
    std::vector<Object>& objects = s.groups[0].objects;
    objects.push_back({SphereShape{DVec3(40, 0, 0), 3.0f, std::nullopt}, glass});  // the ball's glass
    objects.push_back({SphereShape{DVec3(40, 0, 0), 3.0f, std::nullopt}, fog, 0.6f});  // and what it holds
    objects.push_back({SphereShape{DVec3(41, 0.5, 0), 0.7f, std::nullopt}, white});  // a pebble inside
    objects.push_back({BoxShape{DVec3(40, 10, -2), DVec3(44, 14, 2)}, fog, 1.0f});  // a thin box of smoke
    objects.push_back({SphereShape{DVec3(40, -10, 0), 2.0f, std::nullopt}, fog, 1.0f});  // a ball of smoke ...
    objects.push_back({BoxShape{DVec3(41.5, -10, -0.5), DVec3(43, -9, 0.5)}, white});  // ... a box reaches into
    objects.push_back({SphereShape{DVec3(0, 0, 0), 200.0f, std::nullopt}, fog, 0.001f});  // fog around it all
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.instances.size(), 2u);  // a transformed instance: the TLAS's walk
    const Blas& blas = c.blases[c.instances[0].blas];
    auto prim_at = [&](PrimType type, Vec3 centre) {
        for (uint32_t p = 0; p < blas.prims.size(); ++p) {
            const Primitive& prim = blas.prims[p];
            if (prim.type != type) continue;
            Vec3 at = type == PrimType::medium_box ? blas.boxes[prim.index].centroid() : blas.spheres[prim.index].center;
            if (length(at - centre) < 1e-3f) return p;
        }
        ADD_FAILURE() << "no such primitive";
        return 0u;
    };
    const uint32_t ball = prim_at(PrimType::medium_sphere, Vec3(40, 0, 0)), smoke = prim_at(PrimType::medium_box, Vec3(42, 12, 0));
    const uint32_t crossed = prim_at(PrimType::medium_sphere, Vec3(40, -10, 0));
    ASSERT_EQ(c.isolated_media.size(), 2u);
    const IsolatedMedium* in_ball = c.isolated_medium({0, ball});
    ASSERT_NE(in_ball, nullptr);
    EXPECT_NE(in_ball->shell, IsolatedMedium::no_shell);  // the glass,
    EXPECT_EQ(in_ball->count, 1u);  // and the pebble
    ASSERT_NE(c.isolated_medium({0, smoke}), nullptr);
    EXPECT_EQ(c.isolated_medium({0, smoke})->count, 0u);
    EXPECT_EQ(c.isolated_medium({0, smoke})->shell, IsolatedMedium::no_shell);
    EXPECT_EQ(c.isolated_medium({0, crossed}), nullptr);  // the box reaches into it
    EXPECT_EQ(c.filling_media.size(), 1u);
    Rng rng(12, 13);
    int medium_hits = 0, surface_hits = 0, attenuated = 0, blocked = 0;
    for (int i = 0; i < 6000; ++i) {
        const int which = i % 3;
        const uint32_t prim = which == 0 ? ball : which == 1 ? smoke : crossed;
        const Vec3 centre = which == 0 ? Vec3(40, 0, 0) : which == 1 ? Vec3(42, 12, 0) : Vec3(40, -10, 0);
        Ray r;
        r.origin = centre + (which == 1 ? random_vec(rng, -1.99f, 1.99f) : random_vec(rng, -1.15f, 1.15f));
        r.direction = (0.5f + rng.next_float()) * sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        r.key = rng.next_u32();
        for (int k = 0; k < 2; ++k) {
            Hit told, untold, brute;
            bool ht, hu;
            if (k == 0) {
                ht = c.intersect_kernel<kernel_feature::media | kernel_feature::transforms>(r, 0.0f, infinity, &told, {0, prim});
                hu = c.intersect_kernel<kernel_feature::media | kernel_feature::transforms>(r, 0.0f, infinity, &untold);
            } else {
                ht = c.intersect_kernel<kernel_feature::all>(r, 0.0f, infinity, &told, {0, prim});
                hu = c.intersect_kernel<kernel_feature::all>(r, 0.0f, infinity, &untold);
            }
            ASSERT_EQ(ht, hu) << "ray " << i;
            ASSERT_EQ(ht, c.intersect_brute_force(r, 0.0f, infinity, &brute)) << "ray " << i;
            if (!ht) continue;
            ASSERT_EQ(std::memcmp(&told.t, &untold.t, sizeof(float)), 0) << "ray " << i;
            ASSERT_EQ(std::memcmp(&told.t, &brute.t, sizeof(float)), 0) << "ray " << i;
            ASSERT_EQ(told.instance, untold.instance) << "ray " << i;
            ASSERT_EQ(told.prim, untold.prim) << "ray " << i;
            ASSERT_EQ(told.prim, brute.prim) << "ray " << i;
            ASSERT_EQ(told.kind, untold.kind) << "ray " << i;
            medium_hits += told.kind == SurfaceKind::medium;
            surface_hits += told.kind != SurfaceKind::medium;
        }
        // A shadow ray from there: the same transmittance told or untold, bit for bit.
        for (float t_max : {0.3f + 2.0f * rng.next_float(), 6.0f * rng.next_float(), 50.0f}) {
            constexpr uint32_t K = kernel_feature::media | kernel_feature::transforms;
            const float told = c.transmittance_kernel<K>(r, t_max, {0, prim}), untold = c.transmittance_kernel<K>(r, t_max);
            ASSERT_EQ(std::memcmp(&told, &untold, sizeof(float)), 0) << "ray " << i << " t_max " << t_max;
            ASSERT_EQ(c.transmittance_kernel<kernel_feature::all>(r, t_max, {0, prim}), untold) << "ray " << i;
            attenuated += told > 0.0f && told < 0.999f;
            blocked += told == 0.0f;
        }
    }
    EXPECT_GT(medium_hits, 4000);  // flights end inside mostly,
    EXPECT_GT(surface_hits, 1000);  // and rays reach the glass, the pebble and the box: not vacuous
    EXPECT_GT(attenuated, 3000);
    EXPECT_GT(blocked, 3000);
}

// Final's subsurface is isolated: only its glass ball comes near it.
TEST(Media, FinalsSubsurfaceIsAnIsolatedMedium) {
    CompiledScene c = compile_ok(*make_builtin_scene("final"));
    ASSERT_EQ(c.isolated_media.size(), 1u);
    const IsolatedMedium& m = c.isolated_media[0];
    ASSERT_EQ(m.count, 0u);
    ASSERT_NE(m.shell, IsolatedMedium::no_shell);
    const Blas& blas = c.blases[c.instances[m.instance].blas];
    const Primitive& medium = blas.prims[m.prim];
    const Primitive& ball = blas.prims[m.shell];
    ASSERT_EQ(medium.type, PrimType::medium_sphere);
    ASSERT_EQ(ball.type, PrimType::sphere);
    EXPECT_EQ(blas.spheres[medium.index].center, blas.spheres[ball.index].center);
    EXPECT_EQ(blas.spheres[medium.index].radius, blas.spheres[ball.index].radius);
    EXPECT_EQ(c.materials[ball.material].type, MaterialType::dielectric);
}
