#pragma once
// The books' integrator, L = Le + attenuation * L(scattered), unrolled into a loop.

#include "scene/compiled_scene.h"

namespace glint {

/// Closest hits nearer than this (in units of the ray's direction length) are ignored, so that a scattered
/// ray does not re-hit the surface it leaves (the books' 0.001).
inline constexpr float ray_epsilon = 1e-3f;

/// Radiance arriving along `ray` (unit direction) with at most `max_depth` path segments; the last segment's
/// emission counts but nothing beyond it (the books' `depth <= 0` cut-off). `rng` supplies every decision.
/// `segments`, when given, is increased by the number of rays traced.
Color trace_path(const CompiledScene& scene, Ray ray, int max_depth, Rng& rng, uint64_t* segments = nullptr);

}  // namespace glint
