#include "test_util.h"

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
