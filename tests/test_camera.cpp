#include "test_util.h"

#include "chi_square.h"

#include "camera/camera.h"
#include "integrator/camera_lanes.h"

#include <cstring>
#include <vector>

using namespace glint;

TEST(Camera, CentralRayHitsLookAt) {
    CameraDesc d;
    d.look_from = Vec3(13, 2, 3);
    d.look_at = Vec3(0, 0, 0);
    d.vfov = 20.0f;
    Camera cam = make_camera(d, 400, 225);
    Ray r = generate_ray(cam, Vec2(200.0f, 112.5f), Vec2(0.5f), 0.0f);
    Vec3 to_target = normalize(to_float(d.look_at - d.look_from));
    EXPECT_NEAR(length(r.direction - to_target), 0.0f, 1e-5f);
    EXPECT_NEAR(length(r.origin - to_float(d.look_from)), 0.0f, 1e-5f);
}

TEST(Camera, FieldOfViewAndOrientation) {
    CameraDesc d;
    d.look_from = Vec3(0);
    d.look_at = Vec3(0, 0, -1);
    d.vfov = 90.0f;
    Camera cam = make_camera(d, 200, 100);
    // The top edge's centre is 45 degrees up; the left edge's centre is atan(2) to the left.
    Ray top = generate_ray(cam, Vec2(100, 0), Vec2(0.5f), 0.0f);
    EXPECT_NEAR(top.direction.y, std::sqrt(0.5f), 1e-5f);
    Ray left = generate_ray(cam, Vec2(0, 50), Vec2(0.5f), 0.0f);
    EXPECT_LT(left.direction.x, 0.0f);
    EXPECT_NEAR(std::atan2(-left.direction.x, -left.direction.z), std::atan(2.0f), 1e-5f);
}

TEST(Camera, DefocusRaysMeetAtTheFocusPlane) {
    CameraDesc d;
    d.look_from = Vec3(0);
    d.look_at = Vec3(0, 0, -1);
    d.vfov = 40.0f;
    d.defocus_angle = 10.0f;
    d.focus_distance = 3.4f;
    Camera cam = make_camera(d, 64, 64);
    Vec2 film(20.3f, 40.7f);
    Ray a = generate_ray(cam, film, Vec2(0.1f, 0.9f), 0.0f);
    Ray b = generate_ray(cam, film, Vec2(0.8f, 0.3f), 0.0f);
    EXPECT_GT(length(a.origin - b.origin), 0.01f);  // different points on the lens
    // Both pass through the same point on the plane z = -3.4.
    Vec3 pa = a.at((-3.4f - a.origin.z) / a.direction.z), pb = b.at((-3.4f - b.origin.z) / b.direction.z);
    EXPECT_NEAR(length(pa - pb), 0.0f, 1e-4f);
    float lens_radius = 3.4f * std::tan(radians(5.0f));
    EXPECT_LE(length(a.origin), lens_radius + 1e-5f);
}

TEST(Camera, ShutterMapsTimeSamples) {
    CameraDesc d;
    d.shutter_open = 0.25f;
    d.shutter_close = 0.75f;
    Camera cam = make_camera(d, 8, 8);
    EXPECT_FLOAT_EQ(generate_ray(cam, Vec2(4), Vec2(0.5f), 0.0f).time, 0.25f);
    EXPECT_FLOAT_EQ(generate_ray(cam, Vec2(4), Vec2(0.5f), 0.5f).time, 0.5f);
}

namespace {

/// Chi-square of lens samples against the uniform disk: in (r^2, phi) every one of 10 x 16 cells has
/// equal area, so equal probability.
test::ChiSquare lens_chi_square(Vec2 (*sample_disk)(Vec2), uint64_t seed) {
    Rng rng(seed, 5);
    auto cell = [&] {
        Vec2 d = sample_disk(Vec2(rng.next_float(), rng.next_float()));
        return std::pair{static_cast<double>(dot(d, d)), (std::atan2(d.y, d.x) + pi) / (2.0 * pi)};
    };
    return test::chi_square_grid(cell, [](int, int) { return 1.0 / 160.0; }, 10, 16, 200000);
}

/// A wrong lens: radius uniform instead of its square, which crowds the centre.
Vec2 crowded_disk(Vec2 u) {
    float phi = 2.0f * pi * u.y;
    return u.x * Vec2(std::cos(phi), std::sin(phi));
}

}  // namespace

TEST(Camera, LensSamplesPassChiSquareAgainstTheUniformDisk) {
    test::ChiSquare c = lens_chi_square(sample_uniform_disk, 31);
    EXPECT_LT(c.statistic, test::chi_square_critical(c.dof)) << "dof " << c.dof;
}

TEST(Camera, LensChiSquareCatchesACrowdedCentre) {
    test::ChiSquare c = lens_chi_square(crowded_disk, 32);
    EXPECT_GT(c.statistic, test::chi_square_critical(c.dof));
}

namespace {

bool same_ray_bits(const Ray& a, const Ray& b) {
    return std::memcmp(&a.origin, &b.origin, sizeof a.origin) == 0 &&
           std::memcmp(&a.direction, &b.direction, sizeof a.direction) == 0 &&
           std::memcmp(&a.time, &b.time, sizeof a.time) == 0 && a.key == b.key;
}

std::vector<Camera> lane_test_cameras() {
    std::vector<Camera> cameras;
    CameraDesc pinhole;  // the default: a pinhole at the origin
    cameras.push_back(make_camera(pinhole, 64, 48));
    CameraDesc cover;  // the books' cover: a thin lens, a wide image
    cover.look_from = DVec3(13, 2, 3);
    cover.look_at = DVec3(0, 0, 0);
    cover.vfov = 20.0f;
    cover.defocus_angle = 0.6f;
    cover.focus_distance = 10.0f;
    cameras.push_back(make_camera(cover, 400, 225));
    CameraDesc far = cover;  // far from the render origin, a big lens, a shutter that is not [0, 1]
    far.look_from = DVec3(1e5, -3e4, 2e5);
    far.look_at = DVec3(1e5 + 1.0, -3e4, 2e5 - 7.0);
    far.defocus_angle = 15.0f;
    far.shutter_open = 0.25f;
    far.shutter_close = 0.875f;
    cameras.push_back(make_camera(far, 33, 17, DVec3(1e5, -3e4, 2e5 - 3.0)));
    return cameras;
}

}  // namespace

// generate_rays_wide() computes generate_ray() per lane, bit for bit: random samples, and the lens's
// special points: its centre (where the disk's warp divides 0 by 0 and returns the centre), its corners
// and edges, the diagonals (|x| = |y|: the tie goes to y, as in sample_uniform_disk), the largest sample
// below 1.
TEST(CameraLanes, GenerateRaysWideAsGenerateRay) {
    Rng rng(5, 7);
    const float below_one = 1.0f - 0x1p-24f;
    const Vec2 special[] = {{0.5f, 0.5f}, {0.0f, 0.0f}, {below_one, below_one}, {0.0f, 0.5f}, {0.5f, below_one},
                            {0.25f, 0.25f}, {0.25f, 0.75f}, {0.75f, 0.25f}, {below_one, 0.0f}, {0.5f, 0.25f}};
    int checked = 0;
    for (const Camera& cam : lane_test_cameras()) {
        for (int round = 0; round < 4000 / simd_width; ++round) {  // 4000 rays a camera whatever the width
            alignas(32) float fx[simd_width], fy[simd_width], lx[simd_width], ly[simd_width], t[simd_width];
            for (int i = 0; i < simd_width; ++i) {
                fx[i] = static_cast<float>(rng.next_u32() % 400) + rng.next_float();
                fy[i] = static_cast<float>(rng.next_u32() % 225) + rng.next_float();
                Vec2 lens(rng.next_float(), rng.next_float());
                int k = (round * simd_width + i) % 20;
                if (k < 10) lens = special[k];
                lx[i] = lens.x, ly[i] = lens.y;
                t[i] = round % 5 == 0 ? 0.0f : rng.next_float();
            }
            const int count = round % 7 == 0 ? 1 + round % simd_width : simd_width;
            Ray out[simd_width];
            generate_rays_wide(cam, WideF::load(fx), WideF::load(fy), WideF::load(lx), WideF::load(ly), WideF::load(t), count, out);
            for (int i = 0; i < count; ++i, ++checked) {
                Ray expected = generate_ray(cam, Vec2(fx[i], fy[i]), Vec2(lx[i], ly[i]), t[i]);
                ASSERT_TRUE(same_ray_bits(out[i], expected)) << "round " << round << " lane " << i << " lens " << lx[i] << ", " << ly[i];
            }
        }
    }
    EXPECT_GT(checked, 10000);
}

// CameraRayQueue hands out each stream item's camera ray and sampler exactly as PathSampler's constructor
// and camera_ray() give them, for both samplers, streams that start inside a pixel's samples and end
// short of a register's worth, and any seed: the ray's bits, and the sampler's next numbers and keys.
TEST(CameraLanes, QueueGivesEachItemsCameraRayAndSampler) {
    Rng rng(17, 3);
    int checked = 0;
    for (const Camera& cam : lane_test_cameras()) {
        for (SamplerKind kind : {SamplerKind::random, SamplerKind::sobol}) {
            for (int round = 0; round < 12; ++round) {
                std::vector<SampleStream::Pixel> pixels;
                for (int i = 0; i < 40; ++i) {
                    int x = static_cast<int>(rng.next_u32() % 400), y = static_cast<int>(rng.next_u32() % 225);
                    uint64_t index = round == 1 ? (~0ull - static_cast<uint64_t>(i)) : static_cast<uint64_t>(y) * 400 + x;
                    pixels.push_back({index, x, y});
                }
                SampleStream stream;
                stream.camera = &cam;
                stream.sampler = kind;
                stream.seed = round == 2 ? ~0ull : rng.next_u32() * 0x100000001ull;
                stream.pixels = pixels.data();
                stream.first = round == 3 ? (1ull << 40) : rng.next_u32() % 1000;
                stream.count = 1 + static_cast<int>(rng.next_u32() % 5);
                const int64_t items = static_cast<int64_t>(pixels.size()) * stream.count;
                const int64_t begin = rng.next_u32() % (items / 2), end = begin + 1 + rng.next_u32() % (items - begin);
                CameraRayQueue queue(stream, begin, end);
                for (int64_t j = begin; j < end; ++j, ++checked) {
                    const SampleStream::Pixel& pixel = pixels[static_cast<size_t>(j / stream.count)];
                    PathSampler expected_sampler(kind, stream.seed, pixel.index, stream.first + static_cast<uint64_t>(j % stream.count));
                    Ray expected = camera_ray(cam, pixel.x, pixel.y, expected_sampler);
                    Ray ray;
                    PathSampler sampler;
                    queue.next(&ray, &sampler);
                    ASSERT_TRUE(same_ray_bits(ray, expected)) << "item " << j << " of [" << begin << ", " << end << ")";
                    for (int k = 0; k < 3; ++k) {
                        sampler.start_dimension(sample_dimension::at(k, sample_dimension::scatter));
                        expected_sampler.start_dimension(sample_dimension::at(k, sample_dimension::scatter));
                        Vec2 a = sampler.get2d(), b = expected_sampler.get2d();
                        float c = sampler.get1d(), d = expected_sampler.get1d();
                        ASSERT_TRUE(a == b && c == d && sampler.next_key() == expected_sampler.next_key()) << "item " << j;
                    }
                }
            }
        }
    }
    EXPECT_GT(checked, 1000);
}
