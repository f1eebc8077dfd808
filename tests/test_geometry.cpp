#include "test_util.h"

#include "geometry/quad.h"
#include "geometry/quad_block.h"
#include "geometry/sphere.h"
#include "geometry/sphere_block.h"
#include "math/sampling.h"

#include <bit>
#include <cmath>
#include <random>

using namespace glint;
using glint::test::compile_ok;
using glint::test::make_ray;

TEST(Sphere, HitFromOutsideAtAnalyticDistance) {
    Sphere s{Vec3(0, 0, -5), Vec3(0), 1.0f};
    float t;
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(0), Vec3(0, 0, -1)), 1e-3f, infinity, &t));
    EXPECT_FLOAT_EQ(t, 4.0f);
    // Off-centre: the ray at height h meets the sphere at 5 - sqrt(1 - h^2).
    float h = 0.6f;
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(0, h, 0), Vec3(0, 0, -1)), 1e-3f, infinity, &t));
    EXPECT_NEAR(t, 5.0f - std::sqrt(1.0f - h * h), 1e-5f);
    EXPECT_FALSE(intersect_sphere(s, make_ray(Vec3(0, 1.01f, 0), Vec3(0, 0, -1)), 1e-3f, infinity, &t));
    EXPECT_FALSE(intersect_sphere(s, make_ray(Vec3(0), Vec3(0, 0, 1)), 1e-3f, infinity, &t));  // behind
}

TEST(Sphere, HitFromInsideTakesTheFarRoot) {
    Sphere s{Vec3(1, 2, 3), Vec3(0), 2.0f};
    float t;
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(1, 2, 3), Vec3(1, 0, 0)), 1e-3f, infinity, &t));
    EXPECT_FLOAT_EQ(t, 2.0f);
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(1, 2, 3.5f), Vec3(0, 0, 1)), 1e-3f, infinity, &t));
    EXPECT_NEAR(t, 1.5f, 1e-6f);
}

TEST(Sphere, GrazingRayAndNonUnitDirection) {
    Sphere s{Vec3(0, 0, -10), Vec3(0), 1.0f};
    float t;
    // Tangent ray at height just under the radius still hits, near the tangent point.
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(0, 0.9999f, 0), Vec3(0, 0, -1)), 1e-3f, infinity, &t));
    EXPECT_NEAR(t, 10.0f, 0.02f);
    // A direction of length 4 measures t in units of that length.
    ASSERT_TRUE(intersect_sphere(s, make_ray(Vec3(0), Vec3(0, 0, -4)), 1e-3f, infinity, &t));
    EXPECT_FLOAT_EQ(t, 9.0f / 4.0f);
    // A small sphere far from the origin keeps a precise hit (Ray Tracing Gems ch. 7 form).
    Sphere far{Vec3(0, 0, -1e5f), Vec3(0), 0.01f};
    ASSERT_TRUE(intersect_sphere(far, make_ray(Vec3(0), Vec3(0, 0, -1)), 1e-3f, infinity, &t));
    EXPECT_NEAR(t, 1e5f - 0.01f, 0.02f);
}

TEST(Sphere, FarSmallSpheresKeepTheirDistanceAgainstADoubleReferenceAndTheBlockAgreesBitForBit) {
    // Rays from near the origin aimed within 1.2 radii of a sphere's centre, with directions of random
    // length, against the exact answer for the same float inputs (in double). Here the form b^2 - a c
    // measured worst errors of 7.2 and 6.9 radii and got hit or miss wrong for 45% of the rays;
    // sphere_line_interval's measured 0.021 and 0.014 radii, and 2 and 1 rays of 20,000 (an error any form
    // shares: the offset of the origin from a centre 10^4 away rounds by about 10^-3).
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    struct Case {
        float distance, radius, max_error;
    };
    for (Case c : {Case{1e2f, 1e-2f, 0.1f}, Case{1e4f, 1.0f, 0.1f}}) {
        int rays = 0, hits = 0, wrong = 0;
        double worst = 0.0;
        for (int k = 0; k < 20000; ++k) {
            Sphere s{Vec3(c.distance * u(rng), c.distance * u(rng), c.distance * u(rng)), Vec3(0), c.radius};
            Vec3 o(u(rng), u(rng), u(rng));
            Vec3 aim = s.center + 1.2f * c.radius * Vec3(u(rng), u(rng), u(rng));
            Vec3 d = (1.0f + 0.5f * u(rng)) * normalize(aim - o);
            Ray ray = make_ray(o, d);
            // The exact nearest root for these float inputs.
            double f[3] = {double(o.x) - s.center.x, double(o.y) - s.center.y, double(o.z) - s.center.z};
            double dd[3] = {d.x, d.y, d.z}, a = 0, b = 0;
            for (int i = 0; i < 3; ++i) a += dd[i] * dd[i], b += f[i] * dd[i];
            double l2 = 0;
            for (int i = 0; i < 3; ++i) l2 += (f[i] - b / a * dd[i]) * (f[i] - b / a * dd[i]);
            double disc = a * (double(c.radius) * c.radius - l2);
            float t = 0.0f;
            bool hit = intersect_sphere(s, ray, 1e-3f, infinity, &t);
            ++rays;
            if (disc < 0.0) {
                wrong += hit;
                continue;
            }
            if (!hit) {
                ++wrong;
                continue;
            }
            ++hits;
            double exact = (-b - std::sqrt(disc)) / a;
            worst = std::max(worst, std::fabs(t - exact) * std::sqrt(a) / c.radius);
            // The SIMD block finds the same distance, bit for bit, in whichever lane holds the sphere.
            SphereBlock block = SphereBlock::make_empty();
            int lane = k % simd_width;
            block.set(lane, s, 42);
            float block_t = 0.0f;
            ASSERT_EQ(intersect_sphere_block<false>(block, ray, 1e-3f, infinity, &block_t), lane);
            ASSERT_EQ(std::bit_cast<uint32_t>(block_t), std::bit_cast<uint32_t>(t));
        }
        SCOPED_TRACE(testing::Message() << "sphere of radius " << c.radius << " at " << c.distance);
        EXPECT_GT(hits, rays / 2);
        EXPECT_LT(worst, c.max_error);
        EXPECT_LT(wrong, rays / 500) << "rays whose hit or miss differs from the exact answer";
    }
}

TEST(SphereBlock, FullBlocksGiveTheScalarLoopsNearestLaneWithTiesToTheLowerLane) {
    // Blocks of up to simd_width spheres, some lanes exact copies of others (a tie at every hit on them),
    // some nested, against intersect_sphere() lane by lane in order, the nearest winning and the lower lane
    // keeping a tie: the same lane and the same distance bit for bit, or no hit for both.
    Rng rng(17, 5);
    auto coord = [&](float extent) { return extent * (2.0f * rng.next_float() - 1.0f); };
    int hits = 0, tied = 0, several = 0;
    for (int trial = 0; trial < 400; ++trial) {
        SphereBlock block = SphereBlock::make_empty();
        std::vector<Sphere> spheres;
        const int lanes = 1 + static_cast<int>(rng.next_u32() % simd_width);
        for (int lane = 0; lane < lanes; ++lane) {
            Sphere s{Vec3(coord(4.0f), coord(4.0f), coord(4.0f)), Vec3(0), 0.3f + 2.0f * rng.next_float()};
            if (lane > 0 && rng.next_u32() % 3 == 0) s = spheres[rng.next_u32() % lane];  // a copy: ties
            if (lane > 0 && rng.next_u32() % 5 == 0) s.center = spheres[0].center, s.radius *= 0.5f;  // nested
            spheres.push_back(s);
            block.set(lane, s, static_cast<uint32_t>(100 + lane));
        }
        for (int i = 0; i < 200; ++i) {
            Vec3 o(coord(12.0f), coord(12.0f), coord(12.0f));
            if (i % 3 == 0) o = spheres[0].center;  // from inside the first sphere
            Vec3 aim = spheres[rng.next_u32() % lanes].center + Vec3(coord(1.0f), coord(1.0f), coord(1.0f));
            Ray ray = make_ray(o, aim - o);
            int lane_scalar = -1, found = 0;
            float t_scalar = infinity;
            bool tie = false;
            for (int lane = 0; lane < lanes; ++lane) {
                float t;
                if (!intersect_sphere(spheres[lane], ray, 1e-3f, infinity, &t)) continue;
                ++found;
                if (t == t_scalar) tie = true;
                if (t < t_scalar) lane_scalar = lane, t_scalar = t, tie = false;
            }
            float t_block = -1.0f;
            const int lane_block = intersect_sphere_block<false>(block, ray, 1e-3f, infinity, &t_block);
            ASSERT_EQ(lane_block, lane_scalar) << "trial " << trial << " ray " << i;
            if (lane_block < 0) continue;
            ASSERT_EQ(std::bit_cast<uint32_t>(t_block), std::bit_cast<uint32_t>(t_scalar)) << "trial " << trial << " ray " << i;
            ++hits;
            tied += tie;
            several += found > 1;
        }
    }
    EXPECT_GT(hits, 50000);
    EXPECT_GT(several, 20000) << "rays that meet more than one lane";
    EXPECT_GT(tied, 5000) << "rays whose nearest distance two lanes share";
}

TEST(Sphere, MovingSphereFollowsTime) {
    Sphere s{Vec3(0, 0, -5), Vec3(2, 0, 0), 0.5f};
    float t;
    EXPECT_TRUE(intersect_sphere(s, make_ray(Vec3(0), Vec3(0, 0, -1), 0.0f), 1e-3f, infinity, &t));
    EXPECT_FALSE(intersect_sphere(s, make_ray(Vec3(0), Vec3(0, 0, -1), 1.0f), 1e-3f, infinity, &t));
    EXPECT_TRUE(intersect_sphere(s, make_ray(Vec3(2, 0, 0), Vec3(0, 0, -1), 1.0f), 1e-3f, infinity, &t));
    EXPECT_TRUE(intersect_sphere(s, make_ray(Vec3(1, 0, 0), Vec3(0, 0, -1), 0.5f), 1e-3f, infinity, &t));
    Aabb b = sphere_bounds(s, 0.0f, 1.0f);
    EXPECT_FLOAT_EQ(b.lower.x, -0.5f);
    EXPECT_FLOAT_EQ(b.upper.x, 2.5f);
}

TEST(Quad, HitInsideMissOutsideAndParallel) {
    QuadPrim q = QuadPrim::make(Quad{Vec3(-1, -1, -3), Vec3(2, 0, 0), Vec3(0, 2, 0)});
    float t;
    Vec2 uv;
    ASSERT_TRUE(intersect_quad(q, make_ray(Vec3(0.5f, 0, 0), Vec3(0, 0, -1)), 1e-3f, infinity, &t, &uv));
    EXPECT_FLOAT_EQ(t, 3.0f);
    EXPECT_NEAR(uv.x, 0.75f, 1e-6f);
    EXPECT_NEAR(uv.y, 0.5f, 1e-6f);
    EXPECT_FALSE(intersect_quad(q, make_ray(Vec3(1.01f, 0, 0), Vec3(0, 0, -1)), 1e-3f, infinity, &t, &uv));
    EXPECT_FALSE(intersect_quad(q, make_ray(Vec3(0, 0, 0), Vec3(1, 0, 0)), 1e-3f, infinity, &t, &uv));  // parallel
    EXPECT_FALSE(intersect_quad(q, make_ray(Vec3(0, 0, 0), Vec3(0, 0, -1)), 1e-3f, 2.9f, &t, &uv));  // beyond t_max
    // Grazing but not parallel: a ray at a shallow angle still meets the plane at the analytic distance.
    Vec3 d = normalize(Vec3(1, 0, -1e-3f));
    ASSERT_TRUE(intersect_quad(q, make_ray(Vec3(-0.999f, 0, -3 + 1e-3f * 0.5f), d), 1e-3f, infinity, &t, &uv));
    EXPECT_NEAR(t * d.z, -0.5e-3f, 1e-6f);
}

TEST(Plane, HitFromBothSides) {
    Plane p{Vec3(0, -0.5f, 0), Vec3(0, 1, 0)};
    float t;
    ASSERT_TRUE(intersect_plane(p, make_ray(Vec3(3, 1.5f, 7), Vec3(0, -1, 0)), 1e-3f, infinity, &t));
    EXPECT_FLOAT_EQ(t, 2.0f);
    ASSERT_TRUE(intersect_plane(p, make_ray(Vec3(0, -2.5f, 0), Vec3(0, 1, 0)), 1e-3f, infinity, &t));
    EXPECT_FLOAT_EQ(t, 2.0f);
    EXPECT_FALSE(intersect_plane(p, make_ray(Vec3(0, 1, 0), Vec3(1, 0, 0)), 1e-3f, infinity, &t));
    // Very far along a grazing direction, as a floor seen at the horizon.
    Vec3 d = normalize(Vec3(1, -1e-4f, 0));
    ASSERT_TRUE(intersect_plane(p, make_ray(Vec3(0, 0.5f, 0), d), 1e-3f, infinity, &t));
    EXPECT_NEAR(t, 1e4f, 1.0f);
}

TEST(Plane, AxisTestGivesTheGeneralTestsAnswerAndDistanceBitForBit) {
    // Every axis, both normal signs, planes near and far from the origin, rays from just off the plane (where
    // the certainty test decides), from on it, parallel to it and along it, with zero and negative-zero
    // components.
    Rng rng(21, 21);
    int hits = 0, refused = 0;
    for (int axis = 0; axis < 3; ++axis)
        for (float sign : {1.0f, -1.0f})
            for (float at : {0.0f, -0.5f, 3.0f, 1e6f}) {
                Plane p;
                p.normal = Vec3(0.0f);
                p.normal[axis] = sign;
                p.point = Vec3(7.0f * rng.next_float(), -4.0f * rng.next_float(), 2.0f);
                p.point[axis] = at;
                ASSERT_EQ(plane_axis(p), axis);
                for (int i = 0; i < 4000; ++i) {
                    Vec3 o(100.0f * rng.next_float() - 50.0f, 100.0f * rng.next_float() - 50.0f, 100.0f * rng.next_float() - 50.0f);
                    int style = i % 5;
                    if (style == 1) o[axis] = at + (rng.next_float() - 0.5f) * 1e-3f * std::max(1.0f, std::fabs(at));
                    if (style == 2) o[axis] = at;
                    Vec3 d = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
                    if (style == 3) d[axis] = (i & 8) ? -0.0f : 0.0f;
                    if (style == 4) d[(axis + 1) % 3] = -0.0f;
                    Ray ray = make_ray(o, d);
                    float t_general = -1.0f, t_axis = -2.0f;
                    bool general = plane_candidate(p, ray, 0.0f, infinity, &t_general);
                    bool by_axis = axis_plane_candidate(p, axis, ray, 0.0f, infinity, &t_axis);
                    ASSERT_EQ(general, by_axis) << "axis " << axis << " ray " << i;
                    if (general) {
                        ASSERT_EQ(std::bit_cast<uint32_t>(t_general), std::bit_cast<uint32_t>(t_axis));
                        ++hits;
                    } else {
                        ++refused;
                    }
                }
            }
    EXPECT_GT(hits, 10000);
    EXPECT_GT(refused, 10000);
}

TEST(QuadBlock, AxisAlignedBlocksGiveTheGeneralTestsHitsBitForBit) {
    // Blocks of axis-aligned quads in every orientation (u and v on either of the other axes, either sign,
    // mixed within a block, as the walls of a room), against the general block test on a copy marked not
    // axis-aligned and against intersect_quad() lane by lane: the same lane, the same distance bit for bit,
    // the same (a, b) up to the sign of a zero.
    Rng rng(31, 31);
    auto edge = [&](int axis) {
        Vec3 e(0.0f);
        e[axis] = (rng.next_float() < 0.5f ? -1.0f : 1.0f) * (0.5f + 20.0f * rng.next_float());
        return e;
    };
    int hits = 0, misses = 0;
    for (int trial = 0; trial < 300; ++trial) {
        QuadBlock block = QuadBlock::make_empty();
        std::vector<QuadPrim> quads;
        int lanes = 1 + static_cast<int>(rng.next_u32() % simd_width);
        for (int lane = 0; lane < lanes; ++lane) {
            int normal_axis = static_cast<int>(rng.next_u32() % 3);
            int ua = (normal_axis + 1 + static_cast<int>(rng.next_u32() % 2)) % 3, va = 3 - normal_axis - ua;
            Vec3 q(40.0f * rng.next_float() - 20.0f, 40.0f * rng.next_float() - 20.0f, 40.0f * rng.next_float() - 20.0f);
            QuadPrim prim = QuadPrim::make(Quad{q, edge(ua), edge(va)});
            ASSERT_TRUE(prim.axis_aligned);
            quads.push_back(prim);
            block.set(lane, prim, static_cast<uint32_t>(lane));
        }
        ASSERT_TRUE(block.axis_aligned);
        QuadBlock general = block;
        general.axis_aligned = false;
        for (int i = 0; i < 300; ++i) {
            Vec3 o(60.0f * rng.next_float() - 30.0f, 60.0f * rng.next_float() - 30.0f, 60.0f * rng.next_float() - 30.0f);
            if (i % 4 == 1) o = quads[0].q + rng.next_float() * quads[0].u + rng.next_float() * quads[0].v;  // leaving a quad
            Vec3 d = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            if (i % 7 == 3) d[static_cast<int>(rng.next_u32() % 3)] = 0.0f;
            Ray ray = make_ray(o, d);
            float t_axis = -1.0f, t_general = -2.0f;
            Vec2 uv_axis(-1.0f), uv_general(-2.0f);
            int lane_axis = intersect_quad_block(block, ray, 0.0f, infinity, &t_axis, &uv_axis);
            int lane_general = intersect_quad_block(general, ray, 0.0f, infinity, &t_general, &uv_general);
            ASSERT_EQ(lane_axis, lane_general) << "trial " << trial << " ray " << i;
            // The scalar test of each quad in lane order, the nearest winning, lower lane on a tie.
            int lane_scalar = -1;
            float t_scalar = infinity;
            Vec2 uv_scalar(0.0f);
            for (int lane = 0; lane < lanes; ++lane) {
                float t;
                Vec2 uv;
                if (intersect_quad(quads[lane], ray, 0.0f, t_scalar, &t, &uv)) lane_scalar = lane, t_scalar = t, uv_scalar = uv;
            }
            ASSERT_EQ(lane_axis, lane_scalar);
            if (lane_axis < 0) {
                ++misses;
                continue;
            }
            ++hits;
            ASSERT_EQ(std::bit_cast<uint32_t>(t_axis), std::bit_cast<uint32_t>(t_general));
            ASSERT_EQ(std::bit_cast<uint32_t>(t_axis), std::bit_cast<uint32_t>(t_scalar));
            EXPECT_TRUE(uv_axis.x == uv_general.x && uv_axis.y == uv_general.y) << uv_axis.x << " " << uv_general.x;
            EXPECT_TRUE(uv_axis.x == uv_scalar.x && uv_axis.y == uv_scalar.y);
        }
    }
    EXPECT_GT(hits, 2000);
    EXPECT_GT(misses, 2000);
}

TEST(Scene, BoxFacesPointOutwardAndPlaneIsUnbounded) {
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.5f));
    s.add(BoxShape{DVec3(-1), DVec3(1)}, m);
    s.add(PlaneShape{DVec3(0, -5, 0), Vec3(0, 1, 0)}, m);
    CompiledScene c = compile_ok(s);
    ASSERT_EQ(c.planes.size(), 1u);
    ASSERT_EQ(c.blases.at(0).prims.size(), 1u);  // one watertight slab primitive, not six quads
    EXPECT_EQ(c.blases.at(0).prims[0].type, PrimType::box);
    const Vec3 axes[] = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
    for (Vec3 a : axes) {
        Ray r = make_ray(5.0f * a, -a);
        Hit h;
        ASSERT_TRUE(c.intersect(r, 1e-3f, infinity, &h));
        EXPECT_FLOAT_EQ(h.t, 4.0f);
        uint32_t mat;
        ShadingPoint sp = c.shading_point(r, h, &mat);
        EXPECT_TRUE(sp.front_face);
        EXPECT_NEAR(length(sp.n - a), 0.0f, 1e-6f);
        // From inside, the same face is hit on its back.
        Ray in = make_ray(Vec3(0), a);
        ASSERT_TRUE(c.intersect(in, 1e-3f, infinity, &h));
        EXPECT_FLOAT_EQ(h.t, 1.0f);
        sp = c.shading_point(in, h, &mat);
        EXPECT_FALSE(sp.front_face);
        EXPECT_NEAR(length(sp.n + a), 0.0f, 1e-6f);
    }
    // The plane is hit far outside any BVH bounds.
    Hit h;
    ASSERT_TRUE(c.intersect(make_ray(Vec3(1000, 0, 1000), Vec3(0, -1, 0)), 1e-3f, infinity, &h));
    EXPECT_EQ(h.instance, plane_hit);
    EXPECT_FLOAT_EQ(h.t, 5.0f);
}

TEST(Scene, RaysThroughRotatedAndTranslatedInstance) {
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.5f));
    uint32_t g = s.add_group("box");
    s.groups[g].objects.push_back({BoxShape{DVec3(-1), DVec3(1)}, m});
    s.groups[0].instances.push_back(
        {g, {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 45.0f}, {TransformStep::Kind::translate, DVec3(10, 0, 0), 0.0f}}});
    CompiledScene c = compile_ok(s);
    // Rotated 45 degrees about y, the box's corner faces +x: it lies at x = 10 + sqrt(2).
    Ray r = make_ray(Vec3(20, 0, 0), Vec3(-1, 0, 0));
    Hit h;
    ASSERT_TRUE(c.intersect(r, 1e-3f, infinity, &h));
    EXPECT_NEAR(h.t, 10.0f - std::sqrt(2.0f), 1e-4f);
    // Slightly off the corner, the normal is a face normal rotated by 45 degrees.
    r = make_ray(Vec3(20, 0, 0.1f), Vec3(-1, 0, 0));
    ASSERT_TRUE(c.intersect(r, 1e-3f, infinity, &h));
    uint32_t mat;
    ShadingPoint sp = c.shading_point(r, h, &mat);
    EXPECT_NEAR(std::fabs(sp.n.x), std::sqrt(0.5f), 1e-5f);
    EXPECT_NEAR(std::fabs(sp.n.z), std::sqrt(0.5f), 1e-5f);
    EXPECT_NEAR(sp.p.x, r.at(h.t).x, 1e-5f);
    // The untransformed place of the box is empty.
    EXPECT_FALSE(c.intersect(make_ray(Vec3(0, 0, 20), Vec3(0, 0, -1)), 1e-3f, infinity, &h));
}

TEST(Scene, ScaledInstanceOfSphere) {
    Scene s;
    uint32_t m = add_lambertian(s, Color(0.5f));
    uint32_t g = s.add_group("ball");
    s.groups[g].objects.push_back({SphereShape{DVec3(0), 1.0f, std::nullopt}, m});
    s.groups[0].instances.push_back({g, {{TransformStep::Kind::scale, DVec3(3, 1, 1), 0.0f}}});
    CompiledScene c = compile_ok(s);
    Hit h;
    Ray r = make_ray(Vec3(10, 0, 0), Vec3(-1, 0, 0));
    ASSERT_TRUE(c.intersect(r, 1e-3f, infinity, &h));
    EXPECT_NEAR(h.t, 7.0f, 1e-5f);  // the ellipsoid's x semi-axis is 3
    uint32_t mat;
    EXPECT_NEAR(c.shading_point(r, h, &mat).n.x, 1.0f, 1e-5f);
}

TEST(Scene, ConstantMediumScattersInsideItsBoundaryOnly) {
    Scene s;
    uint32_t fog = add_isotropic(s, Color(1.0f));
    s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, fog, 1.0f);
    s.add(BoxShape{DVec3(4, -1, -1), DVec3(6, 1, 1)}, fog, 1.0f);
    CompiledScene c = compile_ok(s);
    int hits_sphere = 0, hits_box = 0;
    double mean_depth = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
        Ray r = make_ray(Vec3(0, 0, -5), Vec3(0, 0, 1));
        r.key = static_cast<uint32_t>(i * 2654435761u);
        Hit h;
        if (c.intersect(r, 1e-3f, infinity, &h)) {
            ASSERT_TRUE(c.is_medium_hit(h));
            EXPECT_GE(h.t, 4.0f);
            EXPECT_LE(h.t, 6.0f);
            mean_depth += h.t - 4.0;
            ++hits_sphere;
        }
        Ray rb = make_ray(Vec3(5, 0, -5), Vec3(0, 0, 1));
        rb.key = r.key;
        if (c.intersect(rb, 1e-3f, infinity, &h)) ++hits_box;
    }
    // Through 2 units at density 1, a ray scatters with probability 1 - e^-2.
    double expected = 1.0 - std::exp(-2.0);
    EXPECT_NEAR(hits_sphere / double(n), expected, 0.015);
    EXPECT_NEAR(hits_box / double(n), expected, 0.015);
    // Mean depth of the truncated exponential on [0, 2].
    double mean_expected = (1.0 - 3.0 * std::exp(-2.0)) / expected;
    EXPECT_NEAR(mean_depth / hits_sphere, mean_expected, 0.02);
    // A ray starting inside scatters from its origin on.
    Ray inside = make_ray(Vec3(0), Vec3(1, 0, 0));
    inside.key = 12345;
    Hit h;
    if (c.intersect(inside, 1e-3f, infinity, &h)) {
        EXPECT_LE(h.t, 1.0f);
    }
}

TEST(Scene, InvalidDescriptionsAreRejectedWithAReason) {
    auto error_of = [](Scene s) {
        Result<CompiledScene> c = compile_scene(s);
        return c.ok() ? std::string() : c.error();
    };
    Scene base;
    uint32_t m = add_lambertian(base, Color(0.5f));
    Scene s = base;
    s.add(SphereShape{DVec3(0), -1.0f, std::nullopt}, m);
    EXPECT_NE(error_of(s).find("radius"), std::string::npos);
    s = base;
    s.add(SphereShape{DVec3(NAN), 1.0f, std::nullopt}, m);
    EXPECT_NE(error_of(s).find("finite"), std::string::npos);
    s = base;
    s.add(QuadShape{DVec3(0), Vec3(1, 0, 0), Vec3(2, 0, 0)}, m);
    EXPECT_NE(error_of(s).find("degenerate"), std::string::npos);
    s = base;
    s.add(QuadShape{DVec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, m, 0.5f);
    EXPECT_NE(error_of(s).find("convex"), std::string::npos);
    s = base;
    s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, 7);
    EXPECT_NE(error_of(s).find("material index"), std::string::npos);
    s = base;
    s.groups[0].instances.push_back({0, {}});
    EXPECT_NE(error_of(s).find("instances itself"), std::string::npos);
    s = base;
    s.camera.vfov = -3.0f;
    EXPECT_NE(error_of(s).find("vfov"), std::string::npos);
}

TEST(Aabb, SlabTestsAreNaNFreeForZeroDirectionComponentsAndOriginsOnAFace) {
    Aabb box{Vec3(-1), Vec3(1)};
    // Along +x in the plane y = 1 of the top face: (1 - 1) * inf is NaN for the y slab, which is dropped.
    Vec3 d(1, 0, 0), inv = 1.0f / d;
    EXPECT_FLOAT_EQ(intersect_aabb(box, Vec3(-5, 1, 0), inv, 0.0f, infinity), 4.0f);
    EXPECT_EQ(intersect_aabb(box, Vec3(-5, 1.5f, 0), inv, 0.0f, infinity), infinity);  // above, parallel: miss
    EXPECT_EQ(intersect_aabb(box, Vec3(-5, 0, 0), 1.0f / Vec3(-1, 0, 0), 0.0f, infinity), infinity);  // behind
    // The primitive test gives the face and stays finite for the same rays.
    Ray r = glint::test::make_ray(Vec3(-5, 1, 0), d);
    float t = 0;
    int face = -1;
    ASSERT_TRUE(intersect_box(box, r, 0.0f, infinity, &t, &face));
    EXPECT_FLOAT_EQ(t, 4.0f);
    EXPECT_EQ(face, 0);  // entering through -x
    // From exactly on a face, leaving outward: no hit; going inward: the far face.
    r = glint::test::make_ray(Vec3(0.3f, 1, 0.2f), Vec3(0, 1, 0));
    EXPECT_FALSE(intersect_box(box, r, 0.0f, infinity, &t, &face));
    r = glint::test::make_ray(Vec3(0.3f, 1, 0.2f), Vec3(0, -1, 0));
    ASSERT_TRUE(intersect_box(box, r, 0.0f, infinity, &t, &face));
    EXPECT_FLOAT_EQ(t, 2.0f);
    EXPECT_EQ(face, 2);
    // Every point of a box face is exactly on it, with texture coordinates of the books' quads.
    Vec3 p = box_surface_point(box, glint::test::make_ray(Vec3(0.25f, 5, -0.5f), Vec3(0, -1, 0)), 4.0f, 3);
    EXPECT_EQ(p.y, 1.0f);
    Vec2 uv = box_face_uv(box, p, 3);
    EXPECT_FLOAT_EQ(uv.x, 0.625f);
    EXPECT_FLOAT_EQ(uv.y, 0.75f);
}
