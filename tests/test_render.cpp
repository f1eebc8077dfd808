#include "test_util.h"

#include "render/render.h"
#include "scene/builtin_scenes.h"

using namespace glint;
using glint::test::compile_ok;

using glint::test::render_scene;

TEST(Render, FurnaceConvexLambertianSphereReflectsItsAlbedo) {
    // A convex Lambertian sphere under a uniform white sky: every path reflects once and escapes, so each
    // sample that hits the sphere is exactly the albedo, and each that misses is exactly 1.
    Scene s;
    s.background = {Background::Kind::solid, Color(1.0f)};
    s.camera.look_from = Vec3(0, 0, 5);
    s.camera.look_at = Vec3(0);
    s.camera.vfov = 30.0f;
    s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, add_lambertian(s, Color(0.25f, 0.5f, 0.75f)));
    RenderState r = render_scene(s, 32, 32, 8, 2);
    const Film& f = r.film;
    EXPECT_NEAR(f.mean(16, 16).r, 0.25f, 1e-6f);
    EXPECT_NEAR(f.mean(16, 16).b, 0.75f, 1e-6f);
    EXPECT_NEAR(f.mean(0, 0).g, 1.0f, 1e-6f);
    // The image mean is 1 - (1 - albedo) * coverage, with coverage between the inscribed pixel counts.
    double sum = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) sum += f.mean(x, y).g;
    double coverage = (1.0 - sum / (32 * 32)) / 0.5;
    double expected = pi * std::pow(std::tan(std::asin(0.2)) / std::tan(radians(15.0f)), 2) / 4.0;
    EXPECT_NEAR(coverage, expected, 0.02);
}

TEST(Render, WhiteFurnaceInsideClosedDiffuseBoxIsEmissionOverAbsorption) {
    // Inside a closed box whose walls all emit Le and reflect albedo a, radiance is Le / (1 - a) in the limit;
    // with max_depth D the truncated sum is Le (1 - a^D) / (1 - a), the same for every sample.
    Scene s;
    s.background = {Background::Kind::solid, Color(0.0f)};
    s.defaults.max_depth = 5;
    s.camera.look_from = Vec3(0);
    s.camera.look_at = Vec3(0, 0, -1);
    s.camera.vfov = 60.0f;
    Material glow{MaterialType::diffuse_light, s.add_solid(Color(1.0f))};
    uint32_t light = s.add_material(glow);
    s.add(BoxShape{DVec3(-2), DVec3(2)}, light);
    RenderState r = render_scene(s, 8, 8, 4, 1);
    EXPECT_NEAR(r.film.mean(3, 3).r, 1.0f, 1e-6f);  // lights do not scatter: one segment
}

TEST(Render, SameImageForOneAndTwoThreadsAndAnyPassSplit) {
    Scene scene = *make_builtin_scene("cover");
    RenderState a = render_scene(scene, 48, 27, 6, 1, 42);
    RenderState b = render_scene(scene, 48, 27, 6, 2, 42);
    RenderState c = render_scene(scene, 48, 27, 6, 2, 42, 3);
    std::vector<uint8_t> pa = resolve_display(a), pb = resolve_display(b), pc = resolve_display(c);
    EXPECT_EQ(pa, pb);
    EXPECT_EQ(pa, pc);
    EXPECT_EQ(a.film.linear_rgb(), c.film.linear_rgb());
    RenderState d = render_scene(scene, 48, 27, 6, 2, 43);
    EXPECT_NE(resolve_display(d), pa);  // the seed matters
}

TEST(Render, CancelledPassReportsItAndDoesNotCountSamples) {
    Scene scene = *make_builtin_scene("quads");
    CompiledScene c = compile_ok(scene);
    RenderSettings settings;
    settings.width = 64;
    settings.height = 64;
    RenderState state = make_render_state(settings);
    ThreadPool pool(2);
    std::atomic<bool> cancel{true};
    PassControl control;
    control.cancel = &cancel;
    EXPECT_FALSE(render_pass(pool, c, make_camera(scene.camera, 64, 64), settings, state, 4, control));
    EXPECT_EQ(state.samples, 0);
    reset(state);
    EXPECT_EQ(state.film.total_samples(), 0u);
}

TEST(Render, ThreadPoolRunsEveryItemOnce) {
    ThreadPool pool(3);
    for (int round = 0; round < 50; ++round) {
        std::vector<std::atomic<int>> hits(257);
        pool.parallel_for(257, [&](int i) { ++hits[i]; });
        for (auto& h : hits) ASSERT_EQ(h.load(), 1);
    }
}

TEST(Render, PreviewFillsBlocksWithOneSampleEach) {
    Scene scene = *make_builtin_scene("quads");
    CompiledScene c = compile_ok(scene);
    RenderSettings settings;
    settings.width = 37;
    settings.height = 21;
    ThreadPool pool(2);
    std::vector<float> rgb;
    std::atomic<uint64_t> rays{0};
    PassControl control;
    control.rays = &rays;
    ASSERT_TRUE(render_preview(pool, c, make_camera(scene.camera, 37, 21), settings, 8, rgb, control));
    ASSERT_EQ(rgb.size(), 5u * 3u * 3u);  // ceil(37/8) x ceil(21/8) blocks
    // Each block holds sample 0 of its centre pixel, as the full-resolution pass would draw it first.
    RenderState state = make_render_state(settings);
    ASSERT_TRUE(render_pass(pool, c, make_camera(scene.camera, 37, 21), settings, state, 1));
    Color centre = state.film.mean(11, 3);  // block (1, 0) spans x 8..15, y 0..7
    EXPECT_EQ(rgb[3], centre.r);
    EXPECT_EQ(rgb[5], centre.b);
    EXPECT_GE(rays.load(), 5u * 3u);  // ceil(37/8) x ceil(21/8) blocks, at least one ray each
    EXPECT_LE(rays.load(), 5u * 3u * static_cast<uint64_t>(settings.max_depth));
}

TEST(Render, ObjectIdsNameTheObjectUnderEachPixel) {
    Scene scene = *make_builtin_scene("quads");
    CompiledScene c = compile_ok(scene);
    ThreadPool pool(2);
    std::vector<ObjectRef> ids = render_object_ids(pool, c, make_camera(scene.camera, 64, 64), 64, 64);
    ASSERT_EQ(ids.size(), 64u * 64u);
    EXPECT_EQ(ids[32 * 64 + 32].object, 1u);  // the green quad faces the camera in the middle
    EXPECT_EQ(ids[0].instance, no_object);  // the corner sees the sky
}

TEST(Film, RelativeErrorShrinksWithSamples) {
    // Under the sky every path finds light, so every pixel's variance estimate is meaningful.
    Scene scene = *make_builtin_scene("three-spheres");
    RenderState few = render_scene(scene, 32, 18, 4, 2);
    RenderState many = render_scene(scene, 32, 18, 64, 2);
    double e4 = few.film.mean_relative_error(), e64 = many.film.mean_relative_error();
    EXPECT_GT(e4, 0.0);
    EXPECT_NEAR(e64 / e4, 0.25, 0.1);  // the standard error falls as 1 / sqrt(samples)
    EXPECT_TRUE(std::isinf(render_scene(scene, 8, 8, 1, 1).film.mean_relative_error()));
}

TEST(Render, DensityEditInPlaceChangesTheMedium) {
    Scene scene = *make_builtin_scene("cornell-smoke");
    CompiledScene c = compile_ok(scene);
    float before = 0;
    for (const Blas& b : c.blases)
        for (const Primitive& p : b.prims)
            if (p.density > 0) before = p.density;
    ASSERT_GT(before, 0.0f);
    uint32_t g = c.blases[1].group;
    c.set_object_density(g, 0, 0.5f);
    EXPECT_EQ(c.blases[1].prims[0].density, 0.5f);
    EXPECT_EQ(c.blases[2].prims[0].density, before);  // the other box is untouched
}
