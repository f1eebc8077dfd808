// Google Benchmark programs for the core: whole-sample throughput per built-in scene, and closest-hit
// queries. Build with -DGLINT_BUILD_BENCHMARKS=ON and run build/tests/bench/glint_bench; the figures it prints
// (samples or rays per second) are the numbers to compare side by side in one run.
#include "math/sampling.h"
#include "render/render.h"
#include "scene/builtin_scenes.h"

#include <benchmark/benchmark.h>

namespace {

using namespace glint;

const char* const bench_scenes[] = {"cover", "cornell-box", "cornell-smoke", "final", "perlin-spheres"};

/// One pass of one sample per pixel at 96x54, one thread, the scene's depth.
void BM_RenderPass(benchmark::State& bench) {
    Scene scene = *make_builtin_scene(bench_scenes[bench.range(0)]);
    bench.SetLabel(scene.name);
    CompiledScene compiled = std::move(compile_scene(scene)).value();
    RenderSettings settings;
    settings.width = 96;
    settings.height = 54;
    settings.max_depth = scene.defaults.max_depth;
    Camera camera = make_camera(scene.camera, settings.width, settings.height, compiled.render_origin);
    RenderState state = make_render_state(settings);
    ThreadPool pool(1);
    for (auto _ : bench) {
        render_pass(pool, compiled, camera, settings, state, 1);
        benchmark::ClobberMemory();
    }
    bench.SetItemsProcessed(bench.iterations() * settings.width * settings.height);  // samples per second
}
BENCHMARK(BM_RenderPass)->DenseRange(0, std::size(bench_scenes) - 1)->Unit(benchmark::kMillisecond);

/// Closest-hit queries from random points in the scene's bounds in random directions.
void BM_ClosestHit(benchmark::State& bench) {
    Scene scene = *make_builtin_scene(bench_scenes[bench.range(0)]);
    bench.SetLabel(scene.name);
    CompiledScene compiled = std::move(compile_scene(scene)).value();
    Aabb bounds = compiled.tlas.bounds;
    Rng rng(1, 2);
    std::vector<Ray> rays(4096);
    for (Ray& r : rays) {
        Vec3 u(rng.next_float(), rng.next_float(), rng.next_float());
        r.origin = bounds.lower + u * bounds.extent();
        r.direction = sample_uniform_sphere(Vec2(rng.next_float(), rng.next_float()));
        r.key = rng.next_u32();
    }
    size_t i = 0, hits = 0;
    for (auto _ : bench) {
        Hit hit;
        hits += compiled.intersect(rays[i++ & 4095], 1e-3f, infinity, &hit);
    }
    benchmark::DoNotOptimize(hits);
    bench.SetItemsProcessed(bench.iterations());  // rays per second
}
BENCHMARK(BM_ClosestHit)->DenseRange(0, std::size(bench_scenes) - 1);

}  // namespace

BENCHMARK_MAIN();
