#pragma once
// The path tracers: the books' estimator, L = Le + attenuation * L(scattered), unrolled into a loop, and
// next-event estimation, which at every diffuse vertex also samples a light and weighs both ways of finding
// it by multiple importance sampling.

#include "math/sampler.h"
#include "scene/compiled_scene.h"

#include <string_view>

namespace glint {

/// Counters a path adds to, for statistics and the numerical-stability checks.
struct PathStats {
    uint64_t rays = 0;  ///< rays traced: path segments and shadow rays
    /// Rays that hit the primitive they had just left from its outer side (or left at all, for a planar one):
    /// a self-intersection, which robust spawning should make impossible.
    uint64_t self_hits = 0;
};

/// The estimators.
/// - `books`: the books' own: follow the sampled scattering and count emission where a path happens to hit a
///   light. Reproduces the books' images and their noise.
/// - `nee`: next-event estimation. At each vertex on a diffuse surface or in a medium, a light chosen by
///   power is sampled (LightSet) and a shadow ray carries its emission with the analytic transmittance of
///   the media it crosses; the emission a scattered ray then finds is weighed against that by the power
///   heuristic. Paths longer than three segments continue by Russian roulette on their throughput. Both
///   converge to the same image; without lights nee is the books' estimator.
enum class Integrator : uint8_t { books, nee };
inline constexpr const char* integrator_names[] = {"books", "nee"};
inline bool parse_integrator(std::string_view name, Integrator* out) {
    if (name == "books") *out = Integrator::books;
    else if (name == "nee") *out = Integrator::nee;
    else return false;
    return true;
}

/// Radiance arriving along `ray` (unit direction) with at most `max_depth` path segments; the last segment's
/// emission counts but nothing beyond it (the books' `depth <= 0` cut-off). `sampler` supplies every
/// decision. Each scattered ray leaves from offset_ray_origin() of the point it scatters at, with no t_min.
/// `stats`, when given, is added to.
Color trace_path(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats = nullptr,
                 Integrator integrator = Integrator::books);

/// trace_path() compiled for a set of kernel_feature bits: exact for scenes whose kernel_mask() lies within
/// them, and bit for bit what the generic kernel (kernel_feature::all) computes for those scenes.
using PathKernel = Color (*)(const CompiledScene& scene, Ray ray, int max_depth, PathSampler& sampler, PathStats* stats);
/// The kernel for exactly the features `mask` (kernel_feature bits) and the estimator.
PathKernel select_path_kernel(uint32_t mask, Integrator integrator = Integrator::books);

}  // namespace glint
