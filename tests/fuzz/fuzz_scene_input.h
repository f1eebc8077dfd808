#pragma once
// The whole path from bytes to pixels that a scene file takes: JSON parsing, validation, compile (BVH
// builds), a one-sample render of a small image with each estimator. Shared by the libFuzzer target
// (fuzz_scene.cpp) and the regression test that replays the corpus and every crash found.

#include <cstddef>
#include <cstdint>

namespace glint::fuzz {

/// Runs the input through the path; returns normally for any input (a crash, a sanitizer report or a hang
/// is the finding).
void run_scene_input(const uint8_t* data, size_t size);

}  // namespace glint::fuzz
