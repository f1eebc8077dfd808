#pragma once
// The books' integrator, L = Le + attenuation * L(scattered), unrolled into a loop.

#include "scene/compiled_scene.h"

namespace glint {

/// Counters a path adds to, for statistics and the numerical-stability checks.
struct PathStats {
    uint64_t rays = 0;  ///< path segments traced
    /// Rays that hit the primitive they had just left from its outer side (or left at all, for a planar one):
    /// a self-intersection, which robust spawning should make impossible.
    uint64_t self_hits = 0;
};

/// Radiance arriving along `ray` (unit direction) with at most `max_depth` path segments; the last segment's
/// emission counts but nothing beyond it (the books' `depth <= 0` cut-off). `rng` supplies every decision.
/// Each scattered ray leaves from offset_ray_origin() of the point it scatters at, with no t_min.
/// `stats`, when given, is added to.
Color trace_path(const CompiledScene& scene, Ray ray, int max_depth, Rng& rng, PathStats* stats = nullptr);

/// trace_path() compiled for a set of kernel_feature bits: exact for scenes whose kernel_mask() lies within
/// them, and bit for bit what the generic kernel (kernel_feature::all) computes for those scenes.
using PathKernel = Color (*)(const CompiledScene& scene, Ray ray, int max_depth, Rng& rng, PathStats* stats);
/// The kernel for exactly the features `mask` (kernel_feature bits).
PathKernel select_path_kernel(uint32_t mask);

}  // namespace glint
