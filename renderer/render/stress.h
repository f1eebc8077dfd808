#pragma once
// The numerical-stability stress test behind `glint stress`: one scene rendered at many scales and
// distances from the origin, each variant compared with the unit one within the two renders' own noise.

#include "film/film_compare.h"
#include "integrator/path_tracer.h"
#include "scene/compiled_scene.h"
#include "scene/scene.h"
#include "util/result.h"

#include <functional>
#include <string>
#include <vector>

namespace glint {

struct StressSettings {
    std::vector<double> scales{1e-4, 1e-2, 1.0, 1e2, 1e4};
    /// Each offset v moves the scene by v * offset_direction.
    std::vector<double> offsets{0.0, 1e3, 1e6};
    DVec3 offset_direction{1.0, -2.0, 3.0};
    int width = 200, height = 0;  ///< height 0: from the scene's aspect
    int samples_per_pixel = 64;
    int max_depth = 0;  ///< 0: the scene's own
    int block = 0;  ///< comparison block size in pixels; 0: a fifth of the smaller image side
    uint64_t seed = 0;  ///< the unit reference's; variant k uses seed + 1 + k, so their noise is independent
    int threads = 0;  ///< 0: all hardware threads
    Integrator integrator = Integrator::nee;
    SamplerKind sampler = SamplerKind::random;
    double mean_sigmas = 4.0;  ///< the image means may differ by this many standard errors
    /// Family-wise false-alarm rate of the block test: the largest of a variant's block differences is held
    /// to the Sidak threshold for the block count at this rate (4 sigma's two-sided rate by default).
    double block_false_alarm = 6.334e-5;
    /// Passed to compile_scene for every variant; recentre = false shows what render space buys.
    CompileOptions compile;
};

struct StressRow {
    double scale = 1.0, offset = 0.0;
    bool compiled = true;
    std::string error;  ///< why the variant could not be compiled, when it could not
    FilmComparison comparison;  ///< against the unit reference
    double block_threshold = 0.0;  ///< |z| allowed for the worst block
    double seconds = 0.0;  ///< wall time of the render
    uint64_t rays = 0;  ///< path segments traced
    uint64_t dropped = 0, negative = 0, self_hits = 0;
    bool pass = false;
};

struct StressReport {
    int width = 0, height = 0, samples_per_pixel = 0, max_depth = 0, block = 0;
    double reference_seconds = 0.0;
    uint64_t reference_rays = 0;
    std::vector<StressRow> rows;
    bool pass() const;
};

/// Renders the unit reference (scale 1, offset 0) and every (scale, offset) variant of `scene`
/// (scale_and_move), each with its own seed, and compares each with the reference. A variant passes when it
/// compiles, has no dropped, negative or self-hit sample, its image mean is within `mean_sigmas` standard
/// errors of the reference's and no block differs beyond the block threshold. `progress`, when given, is
/// called after each render with the row just finished (the reference first, as a row of scale 1, offset 0
/// compared with itself). Fails only when the unit scene itself does not compile.
Result<StressReport> run_stress(const Scene& scene, const StressSettings& settings,
                                const std::function<void(const StressRow&)>& progress = {});

}  // namespace glint
