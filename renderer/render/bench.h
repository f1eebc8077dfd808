#pragma once
// The workloads behind `glint bench`: fixed scenes, sizes, samples and seeds, timed in wall and CPU seconds
// with every ray counted, so that speed is compared as rays per CPU-second in one run. A benchmark is a
// measurement for people, never a test: nothing here asserts a duration.

#include "render/render.h"
#include "scene/scene.h"
#include "util/result.h"

#include <cstdint>
#include <span>
#include <string>

namespace glint {

/// One benchmark workload: a built-in scene at a fixed size, sample count and depth.
struct BenchWorkload {
    const char* scene;
    int width, height, samples_per_pixel, max_depth;
};

/// The workloads: cover 400x225 16 spp depth 50; cornell-box 300x300 64 spp depth 50; final 400x400
/// 16 spp depth 40.
std::span<const BenchWorkload> bench_workloads();

struct BenchResult {
    BenchWorkload workload{};
    int threads = 1;
    std::string accel = "bvh";
    std::string integrator = "books";
    std::string sampler = "random";
    std::string kernel = "specialised";  ///< or "generic" (RenderSettings::generic_kernel)
    double build_seconds = 0;  ///< compile_scene: validation, BLAS and TLAS builds
    double wall_seconds = 0, cpu_seconds = 0;  ///< of the render alone
    uint64_t samples = 0;
    uint64_t rays = 0;  ///< every ray traced: camera, bounce and shadow rays (each a query of the scene)
    double mrays_per_cpu_second() const { return cpu_seconds > 0 ? rays / cpu_seconds * 1e-6 : 0.0; }
};

/// A whole render of `settings.samples_per_pixel` samples, timed, with every ray counted.
struct TimedRender {
    RenderState state;
    double wall_seconds = 0, cpu_seconds = 0;
    uint64_t rays = 0;
};
TimedRender render_timed(ThreadPool& pool, const CameraDesc& camera, const CompiledScene& scene,
                         const RenderSettings& settings);

/// Compiles and renders a workload with seed 0 on `threads` threads, with the generic kernel if asked and
/// through Embree if asked (then build_seconds includes Embree's build), by the estimator and sampler given.
Result<BenchResult> run_bench(const BenchWorkload& workload, int threads, bool generic_kernel = false, bool embree = false,
                              Integrator integrator = Integrator::books, SamplerKind sampler = SamplerKind::random);

struct BuildBenchResult {
    size_t primitives = 0;
    double bvh_seconds = 0, bvh_cpu_seconds = 0;  ///< build_wide_bvh with sphere blocks over the spheres alone
    double compile_seconds = 0;  ///< the whole compile_scene of a scene of those spheres
    size_t bvh_bytes = 0;  ///< wide nodes
    size_t leaf_bytes = 0;  ///< the leaves' sphere blocks
    size_t record_bytes = 0;  ///< beside the BVH: primitive records (material, kind), sphere descriptions, object map
    double bytes_per_primitive() const { return primitives ? static_cast<double>(bvh_bytes + leaf_bytes) / primitives : 0.0; }
};

/// Builds a BVH over `count` random spheres (uniform in a cube, radii scaled so they rarely overlap).
BuildBenchResult run_build_bench(size_t count, uint64_t seed = 1);

/// CPU seconds used by this process so far (every thread).
double process_cpu_seconds();

}  // namespace glint
