#pragma once
// Helpers shared by the tests.

#include "render/render.h"
#include "scene/compiled_scene.h"

#include <gtest/gtest.h>

#include <string>

namespace glint::test {

inline CompiledScene compile_ok(const Scene& scene) {
    Result<CompiledScene> c = compile_scene(scene);
    EXPECT_TRUE(c.ok()) << c.error();
    return c.ok() ? std::move(c).value() : CompiledScene{};
}

inline Ray make_ray(Vec3 o, Vec3 d, float time = 0.0f) {
    Ray r;
    r.origin = o;
    r.direction = d;
    r.time = time;
    return r;
}

/// Renders `scene` at its depth with `spp` samples, in `passes` equal passes (the last takes the rest).
inline RenderState render_scene(const Scene& scene, int width, int height, int spp, int threads = 2, uint64_t seed = 0,
                                int passes = 1) {
    CompiledScene c = compile_ok(scene);
    RenderSettings settings;
    settings.width = width;
    settings.height = height;
    settings.samples_per_pixel = spp;
    settings.max_depth = scene.defaults.max_depth;
    settings.seed = seed;
    Camera cam = make_camera(scene.camera, width, height, c.render_origin);
    RenderState state = make_render_state(settings);
    ThreadPool pool(threads);
    for (int p = 0, done = 0; p < passes; ++p) {
        int count = p + 1 == passes ? spp - done : spp / passes;
        EXPECT_TRUE(render_pass(pool, c, cam, settings, state, count));
        done += count;
    }
    return state;
}

/// A folder for files the tests write, inside the build tree.
inline std::string temp_path(const std::string& name) { return std::string(GLINT_TEST_TMPDIR) + "/" + name; }

}  // namespace glint::test
