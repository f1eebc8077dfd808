#pragma once
// The path tracers: the books' estimator, L = Le + attenuation * L(scattered), unrolled into a loop, and
// next-event estimation, which at every diffuse vertex also samples a light and weighs both ways of finding
// it by multiple importance sampling.

#include "camera/camera.h"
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
///   converge to the same image; without lights nee is the books' estimator, with no roulette. That keeps
///   the books' images exact and is also the faster to a given noise: in the cover, whose paths end in a
///   bright sky, the same roulette measured 1.57x the variance in 1/1.22 of the time, while with light
///   sampling in the Cornell box it measured 1.95x the efficiency (docs/bench/README.md, twenty-fourth
///   session).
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

/// Pixel samples to trace as one stream: item j is sample first + j % count of pixel pixels[j / count], the
/// order in which a film adds them.
struct SampleStream {
    struct Pixel {
        uint64_t index;  ///< row-major in the image
        int x, y;
    };
    const Camera* camera = nullptr;
    SamplerKind sampler = SamplerKind::random;
    uint64_t seed = 0;
    const Pixel* pixels = nullptr;
    uint64_t first = 0;  ///< the first sample index of every pixel
    int count = 0;  ///< samples per pixel
};

/// The camera ray of a pixel sample, from the sampler's film, lens and time dimensions.
[[gnu::always_inline]] inline Ray camera_ray(const Camera& camera, int x, int y, PathSampler& sampler) {
    sampler.start_dimension(sample_dimension::film);
    Vec2 film_pos = Vec2(static_cast<float>(x), static_cast<float>(y)) + sampler.get2d();
    Vec2 lens = sampler.get2d();
    float time = sampler.get1d();
    return generate_ray(camera, film_pos, lens, time);
}

/// How many independent paths a stream kernel steps together: two overlap best (measured with 2, 3 and 4).
inline constexpr int interleaved_paths = 2;

/// The estimator for the items [begin, end) of a stream, out[j - begin] for item j: bit for bit what
/// PathKernel gives for each sample's camera ray and sampler, and stats added to the same. It steps
/// interleaved_paths paths together, so that one core overlaps their work.
using PathStreamKernel = void (*)(const CompiledScene& scene, const SampleStream& stream, int64_t begin, int64_t end,
                                  int max_depth, PathStats* stats, Color* out);
PathStreamKernel select_path_stream_kernel(uint32_t mask, Integrator integrator = Integrator::books);

}  // namespace glint
