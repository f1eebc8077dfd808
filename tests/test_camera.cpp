#include "test_util.h"

#include "chi_square.h"

#include "camera/camera.h"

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
