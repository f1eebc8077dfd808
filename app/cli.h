#pragma once
// The headless command line: `glint scenes`, `glint render`, `glint export`, `glint stress`. Each returns the process exit
// status: 0 on success, 2 on bad input (one clear line on stderr), 1 on a failure while working.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace glint::app {

inline constexpr int exit_ok = 0;
inline constexpr int exit_failure = 1;
inline constexpr int exit_usage = 2;

struct RenderOptions {
    std::string scene;
    std::string out;
    std::optional<int> width, height, spp, depth, threads;
    std::optional<uint64_t> seed;  ///< default: the scene's (0 unless its file says)
    bool generic = false;  ///< --generic: the unspecialised kernel
    std::string accel = "bvh";  ///< bvh or embree
    std::optional<std::string> integrator;  ///< books or nee; default: the scene's, else nee
    std::optional<std::string> sampler;  ///< random or sobol; default: the scene's, else random
    std::optional<double> noise_threshold;  ///< adaptive sampling: stop pixels below this relative error
    std::optional<double> time;  ///< render until this many seconds have passed (the spp then a cap)
    uint64_t max_instances = uint64_t{1} << 22, max_primitives = uint64_t{1} << 26, max_planes = 4096,
             max_texture_pixels = uint64_t{1} << 26;  ///< ResourceLimits
    bool half = false;  ///< --half: EXR in 16-bit floats
    bool verbose = false;  ///< --verbose: the scene's memory by part
};

struct ExportOptions {
    std::string scene;
    std::string out;
};

struct StressOptions {
    std::string scene;
    std::vector<double> scales{1e-4, 1e-2, 1.0, 1e2, 1e4};
    std::vector<double> offsets{0.0, 1e3, 1e6};
    int width = 200;
    int spp = 64;
    std::optional<int> depth, threads;
    uint64_t seed = 0;
    std::string json;  ///< when not empty, also write the rows here
    std::string integrator = "nee", sampler = "random";
};

struct BenchOptions {
    std::vector<std::string> scenes;  ///< empty: every workload
    std::vector<int> threads;  ///< empty: 1 and all hardware threads
    std::string accel = "bvh";
    std::string json;
    std::optional<long long> build;  ///< --build N: the BVH build benchmark instead
    bool generic = false;  ///< --generic: the unspecialised kernel
    std::string integrator = "books";  ///< the books' estimator by default: the workloads compare with their code
    std::string sampler = "random";
    int repeat = 1;  ///< --repeat N: every row N times, in rounds, summarised by best and median CPU seconds
};

struct ErrorBenchCliOptions {
    std::string scene;
    std::string reference;  ///< a PFM; empty: rendered once and cached
    std::optional<int> max_spp;
    std::optional<double> seconds;
    int seeds = 4;
    std::vector<std::string> integrators{"books", "nee"};
    std::vector<std::string> samplers{"random", "sobol"};
    int width = 200;
    std::optional<int> depth, threads, reference_spp;
    std::string csv, plot;
    std::string cache_dir;  ///< empty: $XDG_CACHE_HOME/glint, else ~/.cache/glint
    std::optional<double> noise_threshold;  ///< also each configuration with adaptive sampling at this threshold
};

int run_scenes();
int run_render(const RenderOptions& options);
int run_export(const ExportOptions& options);
/// Exit status 1 when any variant differs from the unit scene beyond its noise.
int run_stress(const StressOptions& options);
int run_bench(const BenchOptions& options);
int run_bench_error(const ErrorBenchCliOptions& options);

}  // namespace glint::app
