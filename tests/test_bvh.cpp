#include "test_util.h"

#include "math/sampling.h"

using namespace glint;
using glint::test::compile_ok;

namespace {

Vec3 random_vec(Rng& rng, float lo, float hi) {
    return Vec3(lo + (hi - lo) * rng.next_float(), lo + (hi - lo) * rng.next_float(), lo + (hi - lo) * rng.next_float());
}

/// A random scene of every bounded primitive kind, some in rotated, translated and scaled instances.
Scene random_scene(uint64_t seed) {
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
                if (rng.next_float() < 0.3f) sp.center1 = DVec3(c + random_vec(rng, -2, 2));
                g.objects.push_back({sp, m});
            } else if (kind < 0.75f) {
                g.objects.push_back({QuadShape{DVec3(c), random_vec(rng, -3, 3), random_vec(rng, -3, 3)}, m});
            } else if (kind < 0.95f) {
                g.objects.push_back({BoxShape{DVec3(c), DVec3(c + random_vec(rng, 0.1f, 3))}, m});
            } else {
                g.objects.push_back({SphereShape{c, 1.0f + rng.next_float(), std::nullopt}, fog, 0.3f});
            }
        }
    };
    fill(s.groups[0], 800);
    for (int k = 0; k < 3; ++k) {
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

TEST(Bvh, IdenticalCentroidsStillBuild) {
    std::vector<Aabb> boxes(10000, Aabb{Vec3(0), Vec3(1)});
    Bvh bvh = build_bvh(boxes);
    EXPECT_EQ(bvh.items.size(), boxes.size());
}
