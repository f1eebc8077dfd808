#pragma once
// The progressive rendering API that the command line, the viewer, tests and benchmarks share: settings, a
// state that accumulates samples, a pass that adds samples, a reset, and a resolve to display pixels.
// A change in the UI means: cancel the pass, change, reset, start again.

#include "camera/camera.h"
#include "film/film.h"
#include "integrator/path_tracer.h"
#include "render/thread_pool.h"
#include "scene/compiled_scene.h"

#include <atomic>
#include <functional>

namespace glint {

struct RenderSettings {
    int width = 400;
    int height = 225;
    int samples_per_pixel = 100;  ///< target for a whole render
    int max_depth = 50;  ///< path segments per sample
    uint64_t seed = 0;  ///< every random decision derives from (seed, pixel, sample index)
    /// Trace with the generic kernel, which runs every feature's code, instead of the one compiled for the
    /// scene's features (CompiledScene::features). The image is the same; only the speed differs.
    bool generic_kernel = false;
    /// Trace through the scene's Embree form (CompiledScene::embree, which must then be set) instead of the
    /// built-in BVH. Only in builds with the Embree backend (embree_available()).
    bool embree = false;
    /// The estimator (integrator/path_tracer.h) and where its random numbers come from.
    Integrator integrator = Integrator::nee;
    SamplerKind sampler = SamplerKind::random;
    /// Adaptive sampling: when above 0, update_converged() stops pixels whose relative standard error (and
    /// that of each neighbour) has fallen below it; render_pass() then leaves them as they are.
    float noise_threshold = 0.0f;

    bool operator==(const RenderSettings&) const = default;
};

/// Accumulated samples of one image: `samples` per pixel so far, all pixels alike after a completed pass.
struct RenderState {
    Film film;
    int samples = 0;  ///< samples of every pixel still sampled (all of them without adaptive sampling)
    uint64_t self_hits = 0;  ///< rays that re-hit the surface they left (PathStats::self_hits), over all passes
    /// Adaptive sampling: 1 for each pixel that stopped (update_converged), row-major; empty while none has.
    std::vector<uint8_t> converged;
    size_t converged_count = 0;
};

RenderState make_render_state(const RenderSettings& settings);
/// Discards every sample.
void reset(RenderState& state);

/// Controls for one pass. `cancel` is polled between tiles; `progress` receives the fraction of the pass
/// done, from whichever thread finished a tile, one call at a time.
struct PassControl {
    const std::atomic<bool>* cancel = nullptr;
    std::function<void(double fraction)> progress;
    std::atomic<uint64_t>* rays = nullptr;  ///< when given, increased by the number of rays traced
};

/// Adds samples [state.samples, state.samples + count) to every pixel, in tiles over the pool's threads.
/// Each pixel's samples are added in index order by one thread, so the result is the same for any thread
/// count or pass split. Returns false when cancelled, in which case the state is part-updated: reset it.
bool render_pass(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, const RenderSettings& settings,
                 RenderState& state, int count, const PassControl& control = {});

/// Adaptive sampling, at a pass boundary: marks converged every pixel with at least `min_samples` samples
/// whose relative standard error, and that of each of its eight neighbours, is below `threshold` (the
/// neighbours guard against a dark pixel whose few samples all missed the light). Later passes skip
/// them. Deterministic: it depends only on the film. Returns the number of pixels still sampled.
size_t update_converged(RenderState& state, float threshold, int min_samples = 16);

/// A quick look for interactive display only, never accumulated: one sample per `block` x `block` square
/// of pixels (sample index 0 of the square's centre pixel), written to `rgb` as a reduced image of
/// ceil(width / block) x ceil(height / block) linear pixels, row-major from the top, for the display to
/// enlarge. Returns false when cancelled.
bool render_preview(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, const RenderSettings& settings,
                    int block, std::vector<float>& rgb, const PassControl& control = {});

/// The description object under each pixel's centre (primary ray, time 0, pinhole), row-major from the top;
/// `instance` is `no_object` where the ray escapes. For selection highlights.
inline constexpr uint32_t no_object = ~0u - 1;
/// Empty when cancelled through `control`.
std::vector<ObjectRef> render_object_ids(ThreadPool& pool, const CompiledScene& scene, const Camera& camera, int width,
                                         int height, const PassControl& control = {});

/// Display pixels (8-bit RGB, the books' gamma-2 tone map) of the state's current means.
std::vector<uint8_t> resolve_display(const RenderState& state, float exposure = 1.0f);

}  // namespace glint
