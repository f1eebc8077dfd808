// Scale and offset invariance: whole-scene transforms, the film comparison behind `glint stress`, the
// stress run itself, and zero-variance furnaces that must come out exactly 1 at every scale and distance.
#include "test_util.h"

#include "film/film_compare.h"
#include "render/stress.h"
#include "scene/builtin_scenes.h"
#include "scene/scene_transform.h"

using namespace glint;
using glint::test::compile_ok;

TEST(SceneTransform, ScalesEveryLengthAndMovesTheRootOnly) {
    Scene s = *make_builtin_scene("cornell-smoke");
    Scene t = scale_and_move(s, 1e-3, DVec3(1e6, -2e6, 3e6));
    EXPECT_EQ(t.camera.look_from, 1e-3 * s.camera.look_from + DVec3(1e6, -2e6, 3e6));
    EXPECT_FLOAT_EQ(t.camera.focus_distance, 1e-3f * s.camera.focus_distance);
    EXPECT_EQ(t.camera.vfov, s.camera.vfov);
    const auto& q0 = std::get<QuadShape>(s.groups[0].objects[0].shape);
    const auto& q1 = std::get<QuadShape>(t.groups[0].objects[0].shape);
    EXPECT_EQ(q1.q, 1e-3 * q0.q + DVec3(1e6, -2e6, 3e6));
    EXPECT_FLOAT_EQ(q1.u.y, 1e-3f * q0.u.y);
    // A placed group keeps its own coordinates scaled, its translation scaled, and gains the offset once.
    const Instance& i0 = s.groups[0].instances[0];
    const Instance& i1 = t.groups[0].instances[0];
    ASSERT_EQ(i1.transform.size(), i0.transform.size() + 1);
    EXPECT_EQ(i1.transform[1].vector, 1e-3 * i0.transform[1].vector);
    EXPECT_EQ(i1.transform.back().vector, DVec3(1e6, -2e6, 3e6));
    const Object& smoke0 = s.groups[i0.group].objects[0];
    const Object& smoke1 = t.groups[i1.group].objects[0];
    EXPECT_FLOAT_EQ(smoke1.density, smoke0.density * 1e3f);
    EXPECT_EQ(std::get<BoxShape>(smoke1.shape).max, 1e-3 * std::get<BoxShape>(smoke0.shape).max);
    // The world position of a placed corner is the scaled, moved one.
    DVec3 corner = std::get<BoxShape>(smoke0.shape).max;
    DVec3 a = make_transform(i0.transform).point(corner), b = make_transform(i1.transform).point(1e-3 * corner);
    EXPECT_LT(length(b - (1e-3 * a + DVec3(1e6, -2e6, 3e6))), 1e-9);
}

TEST(SceneTransform, FarAwayScenesCompileToTheSameRenderSpaceGeometry) {
    // Moved a million units (by a multiple of its power-of-two step), the Cornell box compiles to exactly
    // the float coordinates it has at home, in render space: that is what the render origin is for.
    Scene s = *make_builtin_scene("cornell-box");
    CompiledScene home = compile_ok(s);
    CompiledScene away = compile_ok(scale_and_move(s, 1.0, DVec3(1 << 20, -(1 << 21), 3 << 20)));
    EXPECT_EQ(home.render_origin, DVec3(0.0));
    EXPECT_NE(away.render_origin, DVec3(0.0));
    ASSERT_EQ(home.blases.size(), away.blases.size());
    for (size_t b = 0; b < home.blases.size(); ++b)
        for (size_t i = 0; i < home.blases[b].quads.size(); ++i) EXPECT_EQ(home.blases[b].quads[i].q, away.blases[b].quads[i].q);
    Camera ch = make_camera(s.camera, 64, 64, home.render_origin);
    Camera ca = make_camera(scale_and_move(s, 1.0, DVec3(1 << 20, -(1 << 21), 3 << 20)).camera, 64, 64, away.render_origin);
    EXPECT_LT(length(ch.origin - ca.origin), 1e-3f);
}

namespace {

/// A film whose every pixel got `n` samples of value mean +- spread (alternating), shifted by `bias`.
Film synthetic_film(int w, int h, int n, float mean, float spread, float bias, int phase) {
    Film f(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int i = 0; i < n; ++i) f.add_sample(x, y, Color(mean + bias + ((i + phase + x) % 2 ? spread : -spread)));
    return f;
}

}  // namespace

TEST(FilmCompare, NoiseIsNotADifferenceButABiasIs) {
    Film a = synthetic_film(40, 40, 16, 1.0f, 0.5f, 0.0f, 0);
    Film b = synthetic_film(40, 40, 16, 1.0f, 0.5f, 0.0f, 1);
    FilmComparison same = compare_films(a, b, 8);
    EXPECT_EQ(same.blocks, 25);
    EXPECT_NEAR(same.mean_z, 0.0, 1e-9);
    // 2% brighter with per-sample noise of 50%: the mean's standard error is 0.5 / sqrt(40 * 40 * 16 * 2).
    Film c = synthetic_film(40, 40, 16, 1.0f, 0.5f, 0.02f, 1);
    FilmComparison biased = compare_films(a, c, 8);
    EXPECT_NEAR(biased.mean_relative, 0.02, 1e-6);
    EXPECT_NEAR(biased.mean_z, 0.02 / (0.5 * std::sqrt(16.0 / 15.0) / std::sqrt(40.0 * 40 * 16 / 2)), 0.05);
    // A block of 64 pixels cannot see 2% through that noise, but sees 20%.
    EXPECT_LT(std::fabs(biased.worst_block_z), 3.0);
    Film d = synthetic_film(40, 40, 16, 1.0f, 0.5f, 0.2f, 1);
    EXPECT_GT(compare_films(a, d, 8).worst_block_z, 8.0);
}

TEST(FilmCompare, SidakThresholdGrowsWithTheNumberOfBlocks) {
    EXPECT_NEAR(normal_two_sided_quantile(0.0026998), 3.0, 1e-3);
    EXPECT_NEAR(max_of_normals_threshold(1, 0.0026998), 3.0, 1e-3);
    EXPECT_GT(max_of_normals_threshold(25, 0.0026998), 3.8);
    EXPECT_LT(max_of_normals_threshold(25, 0.0026998), 3.95);
}

// The stress run on the Cornell box, small: every scale and offset matches the unit render within noise,
// with no dropped, negative or self-hit samples.
TEST(Stress, CornellBoxMatchesAtEveryScaleAndOffset) {
    StressSettings settings;
    settings.scales = {1e-4, 1.0, 1e4};
    settings.offsets = {0.0, 1e6};
    settings.width = 48;
    settings.samples_per_pixel = 16;
    settings.threads = 2;
    Result<StressReport> report = run_stress(*make_builtin_scene("cornell-box"), settings);
    ASSERT_TRUE(report.ok()) << report.error();
    ASSERT_EQ(report->rows.size(), 6u);
    for (const StressRow& r : report->rows) {
        EXPECT_TRUE(r.pass) << "scale " << r.scale << " offset " << r.offset << ": mean " << r.comparison.mean_z
                            << " sigma, worst block " << r.comparison.worst_block_z << " sigma";
        EXPECT_EQ(r.self_hits, 0u);
    }
}

// The same run can fail: without recentring, a centimetre-sized box a million units away is drawn from
// float coordinates 1/16 apart, and the stress run says so.
TEST(Stress, WithoutRecentringFarAwaySmallScenesFail) {
    StressSettings settings;
    settings.scales = {1e-2};
    settings.offsets = {1e6};
    settings.width = 48;
    settings.samples_per_pixel = 16;
    settings.threads = 2;
    settings.compile.recentre = false;
    Result<StressReport> report = run_stress(*make_builtin_scene("cornell-box"), settings);
    ASSERT_TRUE(report.ok()) << report.error();
    EXPECT_FALSE(report->pass());
}

namespace {

/// A convex object of the given material alone under a uniform white sky: every path ends in the sky with
/// throughput exactly 1, so every pixel is exactly 1 unless a path is lost (a self-hit spends the last
/// allowed segment, a leak traps the path inside) or turns non-finite.
Scene furnace(const char* kind) {
    Scene s;
    s.background.kind = Background::Kind::solid;
    s.background.color = Color(1.0f);
    s.camera.look_from = DVec3(0, 0.5, 4);
    s.camera.look_at = DVec3(0, 0, 0);
    s.camera.vfov = 40.0f;
    std::string k = kind;
    if (k == "lambertian") {
        s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, add_lambertian(s, Color(1.0f)));
        s.defaults.max_depth = 2;  // camera ray, then the bounce that must escape
    } else if (k == "metal") {
        s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, add_metal(s, Color(1.0f), 0.0f));
        s.defaults.max_depth = 2;
    } else if (k == "lambertian box") {
        uint32_t g = s.add_group("box");
        s.groups[g].objects.push_back({BoxShape{DVec3(-0.7), DVec3(0.7)}, add_lambertian(s, Color(1.0f))});
        s.groups[0].instances.push_back({g, {{TransformStep::Kind::rotate, DVec3(1, 1, 0), 30.0}}});
        s.defaults.max_depth = 2;
    } else if (k == "glass") {
        s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, add_dielectric(s, 1.5f));
        s.defaults.max_depth = 12;  // internal reflections take a few more segments
    } else if (k == "medium") {  // a white isotropic medium of optical radius 0.5
        s.add(SphereShape{DVec3(0), 1.0f, std::nullopt}, add_isotropic(s, Color(1.0f)), 0.5f);
        s.defaults.max_depth = 40;
    } else {  // the camera inside a white medium box: every path starts in the medium
        uint32_t g = s.add_group("fog");
        s.groups[g].objects.push_back({BoxShape{DVec3(-1), DVec3(1)}, add_isotropic(s, Color(1.0f)), 0.3f});
        s.groups[0].instances.push_back({g, {{TransformStep::Kind::rotate, DVec3(0, 1, 0), 20.0},
                                             {TransformStep::Kind::translate, DVec3(0, 0.5, 3.5), 0.0}}});
        s.defaults.max_depth = 40;
    }
    return s;
}

}  // namespace

TEST(Furnace, ConvexObjectsUnderAWhiteSkyAreExactlyOneAtEveryScaleAndOffset) {
    for (const char* kind : {"lambertian", "metal", "lambertian box", "glass", "medium", "camera in a medium"})
        for (double scale : {1e-4, 1e-2, 1.0, 1e2, 1e4})
            for (double offset : {0.0, 1e3, 1e6}) {
                Scene s = scale_and_move(furnace(kind), scale, offset * DVec3(1, -2, 3));
                RenderState state = test::render_scene(s, 24, 24, 16);
                double worst = 0.0;
                for (int y = 0; y < 24; ++y)
                    for (int x = 0; x < 24; ++x) worst = std::max(worst, std::fabs(static_cast<double>(state.film.mean(x, y).g) - 1.0));
                EXPECT_LE(worst, 1e-4) << kind << " at scale " << scale << ", offset " << offset;
                EXPECT_EQ(state.self_hits, 0u) << kind << " at scale " << scale << ", offset " << offset;
            }
}
