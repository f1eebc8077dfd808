#pragma once
// Run time against error (`glint bench error`): a scene rendered by each configuration (estimator and
// sampler) at 1, 2, 4, ... samples per pixel with several seeds, each level's image compared with a
// reference, with the CPU time spent to reach it. A measurement for people: nothing here asserts a time.

#include "render/render.h"

#include <functional>
#include <string>
#include <vector>

namespace glint {

/// Errors of an image against a reference of the same size (3 floats a pixel), over pixels and channels:
/// the mean squared error, and the relative one with epsilon 0.01 as tev defines it,
/// mean of (x - r)^2 / (r^2 + 0.01).
struct ImageError {
    double mse = 0, relmse = 0;
};
ImageError image_error(const std::vector<float>& image, const std::vector<float>& reference);

struct ErrorConfig {
    Integrator integrator = Integrator::nee;
    SamplerKind sampler = SamplerKind::random;
    /// Above 0: adaptive sampling at this threshold (update_converged after each level from 16 spp on, the
    /// schedule glint render uses); a level's spp is then the cap.
    float noise_threshold = 0.0f;
};

/// One configuration at one sample count, averaged over seeds.
struct ErrorRow {
    ErrorConfig config;
    int spp = 0;
    double seconds = 0;  ///< CPU seconds (all threads) to render the image at this spp, mean over seeds
    double wall_seconds = 0;
    double mse = 0, rmse = 0, relmse = 0;  ///< means over seeds (rmse: root of the mean mse)
    int seeds = 0;
    double mean_spp = 0;  ///< samples taken per pixel on average (below spp when adaptive)
};

struct ErrorBenchOptions {
    std::vector<ErrorConfig> configs;
    int max_spp = 256;  ///< the last level, when max_seconds is 0 (rounded down to a power of two)
    double max_seconds = 0;  ///< else: double the samples while a seed's render has taken less CPU time
    int seeds = 4;
    uint64_t first_seed = 0;  ///< seeds first_seed .. first_seed + seeds - 1
};

/// Renders the levels of every configuration (`base` gives size, depth, backend) and reports each row as
/// it is done through `row` (for progress), returning them all.
std::vector<ErrorRow> run_error_bench(ThreadPool& pool, const CompiledScene& scene, const Camera& camera,
                                      const RenderSettings& base, const std::vector<float>& reference,
                                      const ErrorBenchOptions& options, const std::function<void(const ErrorRow&)>& row = {});

/// Least-squares slope of log(y) against log(x) over the points with x, y > 0 (NaN with fewer than two).
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y);

/// The x at which y first falls to `target`, interpolated in log-log between the levels around it
/// (NaN when it never does).
double log_log_crossing(const std::vector<double>& x, const std::vector<double>& y, double target);

}  // namespace glint
