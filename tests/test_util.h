#pragma once
// Helpers shared by the tests.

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

/// A folder for files the tests write, inside the build tree.
inline std::string temp_path(const std::string& name) { return std::string(GLINT_TEST_TMPDIR) + "/" + name; }

}  // namespace glint::test
