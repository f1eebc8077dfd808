#include "math/glibc_random.h"
#include "math/math.h"
#include "math/rng.h"
#include "math/sampling.h"
#include "math/transform.h"
#include "geometry/spawn.h"
#include "math/wide_sampling.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

using namespace glint;

TEST(Math, ReflectionLawKeepsAngleAndPlane) {
    Vec3 n(0, 1, 0);
    Vec3 d = normalize(Vec3(1, -2, 0.5f));
    Vec3 r = reflect(d, n);
    EXPECT_NEAR(dot(r, n), -dot(d, n), 1e-6f);  // angle of reflection equals angle of incidence
    EXPECT_NEAR(length(r), 1.0f, 1e-6f);
    EXPECT_NEAR(dot(cross(d, n), r), 0.0f, 1e-6f);  // r lies in the plane of d and n
}

TEST(Math, RefractionObeysSnellsLaw) {
    Vec3 n(0, 0, 1);
    for (float deg : {0.0f, 10.0f, 30.0f, 45.0f, 60.0f, 80.0f}) {
        float ti = radians(deg);
        Vec3 d(std::sin(ti), 0.0f, -std::cos(ti));
        Vec3 t;
        float eta = 1.0f / 1.5f;
        ASSERT_TRUE(refract(d, n, eta, &t));
        float sin_t = std::sqrt(t.x * t.x + t.y * t.y) / length(t);
        EXPECT_NEAR(1.0f * std::sin(ti), 1.5f * sin_t, 1e-5f) << deg;
        EXPECT_LT(t.z, 0.0f);
        EXPECT_NEAR(length(t), 1.0f, 1e-5f);
    }
}

TEST(Math, TotalInternalReflectionThreshold) {
    Vec3 n(0, 0, 1);
    float eta = 1.5f;  // leaving glass into air
    float critical = std::asin(1.0f / eta);
    Vec3 t;
    float below = critical - 1e-3f, above = critical + 1e-3f;
    EXPECT_TRUE(refract(Vec3(std::sin(below), 0, -std::cos(below)), n, eta, &t));
    EXPECT_FALSE(refract(Vec3(std::sin(above), 0, -std::cos(above)), n, eta, &t));
}

TEST(Math, SchlickAtNormalAndGrazingIncidence) {
    EXPECT_NEAR(schlick_reflectance(1.0f, 1.0f / 1.5f), 0.04f, 1e-6f);  // ((1 - 1.5) / (1 + 1.5))^2
    EXPECT_NEAR(schlick_reflectance(1.0f, 1.5f), 0.04f, 1e-6f);
    EXPECT_NEAR(schlick_reflectance(0.0f, 1.5f), 1.0f, 1e-6f);
}

TEST(Math, FrameIsOrthonormal) {
    Rng rng(7, 1);
    for (int i = 0; i < 1000; ++i) {
        Vec3 n = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        Frame f = Frame::from_normal(n);
        EXPECT_NEAR(dot(f.s, f.t), 0.0f, 1e-5f);
        EXPECT_NEAR(dot(f.s, f.n), 0.0f, 1e-5f);
        EXPECT_NEAR(length(f.s), 1.0f, 1e-5f);
        EXPECT_NEAR(length(f.t), 1.0f, 1e-5f);
        Vec3 v(0.3f, -0.2f, 0.9f);
        Vec3 back = f.from_local(f.to_local(v));
        EXPECT_NEAR(length(back - v), 0.0f, 1e-5f);
    }
}

TEST(Math, TransformInverseAndComposition) {
    DTransform a = then(DTransform::rotate(DVec3(0, 1, 0), 15.0), DTransform::translate(DVec3(265, 0, 295)));
    DVec3 p(10, 20, 30);
    DVec3 q = a.point(p);
    EXPECT_NEAR(length(a.inverse().point(q) - p), 0.0, 1e-12);
    // The float form agrees to float precision.
    EXPECT_NEAR(length(a.to_float().point(Vec3(p)) - to_float(q)), 0.0f, 1e-4f);
    // Rotation about +y by 90 degrees takes +x to -z (right-handed).
    DVec3 r = DTransform::rotate(DVec3(0, 1, 0), 90.0).vector(DVec3(1, 0, 0));
    EXPECT_NEAR(r.x, 0.0, 1e-15);
    EXPECT_NEAR(r.z, -1.0, 1e-15);
    // Rotate first, then translate.
    EXPECT_NEAR(q.x, 265 + std::cos(15 * pi / 180.0) * 10 + std::sin(15 * pi / 180.0) * 30, 1e-4);
}

TEST(Math, GlibcStreamMatchesKnownValues) {
    GlibcRandom r(1);
    EXPECT_EQ(r.next(), 1804289383);
    EXPECT_EQ(r.next(), 846930886);
    EXPECT_EQ(r.next(), 1681692777);
}

TEST(Math, SampleRngDependsOnlyOnItsKey) {
    Rng a = make_sample_rng(1, 2, 3), b = make_sample_rng(1, 2, 3), c = make_sample_rng(1, 2, 4);
    uint32_t va = a.next_u32();
    EXPECT_EQ(va, b.next_u32());
    EXPECT_NE(va, c.next_u32());
    Rng d = make_sample_rng(2, 2, 3);
    EXPECT_NE(va, d.next_u32());
}

TEST(Math, UniformSphereAndDiskStayInDomain) {
    Rng rng(3, 5);
    Vec3 mean(0.0f);
    for (int i = 0; i < 20000; ++i) {
        Vec2 u(rng.next_float(), rng.next_float());
        Vec3 s = sample_uniform_sphere(u);
        EXPECT_NEAR(length(s), 1.0f, 1e-5f);
        mean += s;
        Vec2 d = sample_uniform_disk(u);
        EXPECT_LE(length(d), 1.0f + 1e-6f);
    }
    mean /= 20000.0f;
    EXPECT_LT(length(mean), 0.03f);  // no preferred direction
}

// The warps' cosine and sine against double precision: every float u of [0, 1] near the quarter and eighth
// turns (where the reduction changes quadrant or the polynomial meets its range's end) and a million spread
// over the turn, within 1.5e-7 (about one ulp near 1) in each component. A wrong quadrant's sign, a swapped
// pair or a coefficient off in its fourth digit fails.
TEST(Math, CosSinOfATurnFractionIsWithinAnUlpOfDouble) {
    auto check = [](float u) {
        Vec2 cs = cos_sin_turn(u);
        double a = 2.0 * 3.14159265358979323846 * static_cast<double>(u);
        double e = std::max(std::fabs(cs.x - std::cos(a)), std::fabs(cs.y - std::sin(a)));
        if (e > 1.5e-7) ADD_FAILURE() << "u = " << u << ": (" << cs.x << ", " << cs.y << ") off by " << e;
    };
    for (int i = 0; i <= 8; ++i) {
        float u = static_cast<float>(i) / 8.0f;
        check(u);
        float below = u, above = u;
        for (int n = 0; n < 200; ++n) {
            below = std::nextafter(below, 0.0f), above = std::nextafter(above, 1.0f);
            check(below), check(above);
        }
    }
    for (int i = 0; i < 1000000; ++i) check((static_cast<float>(i) + 0.5f) / 1e6f);
    // The small-angle pair over its whole range, ends included.
    for (int i = -100000; i <= 100000; ++i) {
        float x = static_cast<float>(i) / 100000.0f * (pi / 4.0f);
        Vec2 cs = cos_sin_small(x);
        ASSERT_NEAR(cs.x, std::cos(static_cast<double>(x)), 1.2e-7) << x;
        ASSERT_NEAR(cs.y, std::sin(static_cast<double>(x)), 1.2e-7) << x;
    }
}

namespace {
bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(Vec3 a, Vec3 b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

// The wide forms of next_float_up / next_float_down step every value as the scalar ones do: zeros of both
// signs, infinities, NaNs, subnormals and the largest floats.
TEST(WideSampling, NextFloatStepsAsTheScalarOnes) {
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    const float big = std::numeric_limits<float>::max(), tiny = std::numeric_limits<float>::denorm_min();
    std::vector<float> values = {0.0f, -0.0f, inf, -inf, nan, -nan, big, -big, tiny, -tiny, 1.0f, -1.0f, 0x1p-126f, 3.5e7f};
    Rng rng(3, 4);
    while (values.size() % simd_width != 0 || values.size() < 64) values.push_back((rng.next_float() - 0.5f) * 1e6f);
    for (size_t first = 0; first < values.size(); first += simd_width) {
        // a vector's storage is only 16-byte aligned; F8::load needs 32
        alignas(32) float in[simd_width], up[simd_width], down[simd_width];
        std::copy_n(&values[first], simd_width, in);
        WideF v = WideF::load(in);
        next_float_up_wide(v).store(up);
        next_float_down_wide(v).store(down);
        for (int i = 0; i < simd_width; ++i) {
            EXPECT_TRUE(same_bits(up[i], next_float_up(values[first + i]))) << values[first + i];
            EXPECT_TRUE(same_bits(down[i], next_float_down(values[first + i]))) << values[first + i];
        }
    }
}

// offset_ray_origin() rounds each axis away from the point in one register; the reference here is the
// plain loop it replaced, one axis at a time: the same bits for offsets of either sign and of zero (an
// error bound of zero or a normal along an axis), at huge and tiny coordinates.
TEST(Spawn, OffsetRayOriginRoundsEachAxisAsAPlainLoop) {
    auto reference = [](Vec3 p, Vec3 error, Vec3 n, Vec3 dir) {
        Vec3 offset = dot(abs(n), error) * n;
        if (dot(dir, n) < 0.0f) offset = -offset;
        Vec3 po = p + offset;
        for (int i = 0; i < 3; ++i) {
            if (offset[i] > 0.0f) po[i] = next_float_up(po[i]);
            else if (offset[i] < 0.0f) po[i] = next_float_down(po[i]);
        }
        return po;
    };
    Rng rng(5, 9);
    auto r = [&](float scale) { return (rng.next_float() - 0.5f) * scale; };
    int rounded_up = 0, rounded_down = 0, kept = 0;
    for (int i = 0; i < 20000; ++i) {
        float scale = i % 3 == 0 ? 1e-30f : i % 3 == 1 ? 1.0f : 1e30f;
        Vec3 p(r(scale), r(scale), r(scale));
        Vec3 error = i % 5 == 0 ? Vec3(0.0f) : abs(Vec3(r(scale), r(scale), r(scale))) * 1e-6f;
        Vec3 n = i % 7 == 0 ? Vec3(0.0f, i % 2 ? 1.0f : -1.0f, 0.0f) : Vec3(r(2.0f), r(2.0f), r(2.0f));
        Vec3 dir(r(2.0f), r(2.0f), r(2.0f));
        Vec3 got = offset_ray_origin(p, error, n, dir), want = reference(p, error, n, dir);
        ASSERT_TRUE(same_bits(got, want)) << i;
        for (int k = 0; k < 3; ++k) {
            float moved = want[k] - (p + dot(abs(n), error) * n)[k];
            rounded_up += moved > 0.0f, rounded_down += moved < 0.0f, kept += want[k] == p[k];
        }
    }
    EXPECT_GT(rounded_up, 1000);  // every branch of the reference taken
    EXPECT_GT(rounded_down, 1000);
    EXPECT_GT(kept, 1000);
}

TEST(Math, NegateUnlessFlipsEverySignBitOrNone) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (Vec3 v : {Vec3(1.0f, -2.0f, 0.0f), Vec3(-0.0f, inf, -inf), Vec3(nan, -nan, 3e-45f)}) {
        EXPECT_TRUE(same_bits(negate_unless(true, v), v));
        EXPECT_TRUE(same_bits(negate_unless(false, v), -v));
        EXPECT_FALSE(same_bits(negate_unless(false, v), v));
    }
}

TEST(Math, SelectBitsTakesEveryBitOfTheChosenValue) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const float values[] = {1.5f, -0.0f, 0.0f, inf, -nan, 3e-45f};
    for (float a : values)
        for (float b : values) {
            EXPECT_EQ(std::bit_cast<uint32_t>(select_bits(true, a, b)), std::bit_cast<uint32_t>(a));
            EXPECT_EQ(std::bit_cast<uint32_t>(select_bits(false, a, b)), std::bit_cast<uint32_t>(b));
        }
    EXPECT_EQ(select_bits(true, 7u, 0xffffffffu), 7u);
    EXPECT_EQ(select_bits(false, 7u, 0xffffffffu), 0xffffffffu);
}

// LambertianLanes computes, per lane, the Lambertian direction safe_normalize(n + sample_uniform_sphere(u), n)
// and offset_ray_origin() bit for bit, with the quarter turns of u.y, the poles of u.x (where n + the sample
// can vanish and the normal stands in), normals along the axes and error bounds of zero.
TEST(WideSampling, LambertianLanesScatterAndSpawnAsTheScalarCode) {
    Rng rng(11, 2);
    int fallbacks = 0;
    for (int round = 0; round < 2000; ++round) {
        LambertianLanes lanes{};
        Vec3 n[lane_width], p[lane_width], e[lane_width];
        Vec2 u[lane_width];
        for (int lane = 0; lane < lane_width; ++lane) {
            int kind = (round * lane_width + lane) % 5;
            n[lane] = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
            if (kind == 1 || kind == 2) {  // an axis, with signed zeros elsewhere
                n[lane] = Vec3(0.0f);
                n[lane][rng.next_u32() % 3] = rng.next_float() < 0.5f ? -1.0f : 1.0f;
                if (kind == 2) n[lane] = -n[lane];
            }
            u[lane] = Vec2(rng.next_float(), rng.next_float());
            if (kind == 3) u[lane].y = static_cast<float>(rng.next_u32() % 9) / 8.0f;  // quarter and eighth turns
            if (kind == 4) {  // the sample opposite the normal: n + s vanishes
                n[lane] = Vec3(0.0f, 0.0f, 1.0f);
                u[lane].x = rng.next_float() < 0.5f ? 1.0f : 1.0f - 0x1p-24f;
            }
            p[lane] = Vec3((rng.next_float() - 0.5f) * 1e4f, (rng.next_float() - 0.5f) * 1e-3f, round % 7 == 0 ? -0.0f : 3.0f);
            e[lane] = round % 3 == 0 ? Vec3(0.0f) : Vec3(rng.next_float(), rng.next_float(), rng.next_float()) * 1e-4f;
            lanes.set(lane, n[lane], p[lane], e[lane], u[lane]);
        }
        lanes.scatter_and_spawn();
        for (int lane = 0; lane < lane_width; ++lane) {
            Vec3 d = n[lane] + sample_uniform_sphere(u[lane]);
            Vec3 direction = safe_normalize(d, n[lane]);
            fallbacks += length_squared(d) <= 1e-30f;
            ASSERT_TRUE(same_bits(lanes.direction(lane), direction)) << "round " << round << " lane " << lane;
            ASSERT_TRUE(same_bits(lanes.origin(lane), offset_ray_origin(p[lane], e[lane], n[lane], direction)))
                << "round " << round << " lane " << lane;
        }
    }
    EXPECT_GT(fallbacks, 10);  // the fallback was met
}

// Mask::from_bits() is bits() inverted, for every pattern of every register width the build has.
template <class F>
void check_mask_from_bits() {
    for (int b = 0; b < (1 << F::width); ++b) ASSERT_EQ(F::Mask::from_bits(b).bits(), b) << "width " << F::width;
}
TEST(Math, MaskFromBitsIsBitsInverted) {
    check_mask_from_bits<F4>();
    check_mask_from_bits<WideF>();
    check_mask_from_bits<LaneF>();
}

// lookup() reads a register-sized table per lane by each lane's int32 index, its low bits only (the room's
// quads are read this way, by the hit's item), the same for four lanes and for the widest register.
template <class F>
void check_lookup() {
    constexpr int w = F::width;
    alignas(64) float table[w], index[w], out[w];
    for (int i = 0; i < w; ++i) table[i] = 1.5f * static_cast<float>(i) - 2.0f;
    for (int round = 0; round < 3; ++round) {
        for (int i = 0; i < w; ++i) index[i] = std::bit_cast<float>(static_cast<int32_t>((i * 5 + round * 3) % w + round * w * 4));
        lookup(F::load(table), F::load(index)).store(out);
        for (int i = 0; i < w; ++i) EXPECT_EQ(out[i], table[std::bit_cast<int32_t>(index[i]) % w]) << "lane " << i << " round " << round;
    }
    index[0] = std::bit_cast<float>(int32_t{-1});  // the item of no hit: the last entry
    lookup(F::load(table), F::load(index)).store(out);
    EXPECT_EQ(out[0], table[w - 1]);
}
TEST(Math, LookupReadsATableByEachLanesIndex) {
    check_lookup<F4>();
    check_lookup<WideF>();
    check_lookup<LaneF>();
}
