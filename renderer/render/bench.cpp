#include "render/bench.h"

#include "accel/embree_scene.h"
#include "math/rng.h"
#include "render/render.h"
#include "scene/builtin_scenes.h"
#include "scene/compiled_scene.h"

#include <chrono>
#include <cmath>
#include <ctime>

namespace glint {
namespace {

constexpr BenchWorkload workloads[] = {
    {"cover", 400, 225, 16, 50},
    {"cornell-box", 300, 300, 64, 50},
    {"final", 400, 400, 16, 40},
};

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::span<const BenchWorkload> bench_workloads() { return workloads; }

double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

TimedRender render_timed(ThreadPool& pool, const CameraDesc& camera_desc, const CompiledScene& scene,
                         const RenderSettings& settings) {
    Camera camera = make_camera(camera_desc, settings.width, settings.height, scene.render_origin);
    TimedRender r{make_render_state(settings)};
    std::atomic<uint64_t> rays{0};
    PassControl control;
    control.rays = &rays;
    double cpu0 = process_cpu_seconds();
    auto start = std::chrono::steady_clock::now();
    render_pass(pool, scene, camera, settings, r.state, settings.samples_per_pixel, control);
    r.wall_seconds = seconds_since(start);
    r.cpu_seconds = process_cpu_seconds() - cpu0;
    r.rays = rays.load();
    return r;
}

Result<BenchResult> run_bench(const BenchWorkload& w, int threads, bool generic_kernel, bool embree, Integrator integrator,
                              SamplerKind sampler) {
    std::optional<Scene> scene = make_builtin_scene(w.scene);
    if (!scene) return Error{std::string("unknown scene '") + w.scene + "'"};
    BenchResult r;
    r.workload = w;
    r.threads = threads;
    auto start = std::chrono::steady_clock::now();
    Result<CompiledScene> compiled = compile_scene(*scene);
    if (!compiled) return Error{compiled.error()};
    if (embree) {
#ifdef GLINT_HAVE_EMBREE
        Result<std::shared_ptr<const EmbreeScene>> e = build_embree_scene(*compiled);
        if (!e) return Error{e.error()};
        compiled->embree = *e;
        r.accel = "embree";
#else
        return Error{"this build has no Embree backend"};
#endif
    }
    r.build_seconds = seconds_since(start);

    RenderSettings settings;
    settings.width = w.width;
    settings.height = w.height;
    settings.samples_per_pixel = w.samples_per_pixel;
    settings.max_depth = w.max_depth;
    settings.seed = 0;
    settings.generic_kernel = generic_kernel;
    settings.embree = embree;
    settings.integrator = integrator;
    settings.sampler = sampler;
    r.integrator = integrator_names[static_cast<int>(integrator)];
    r.sampler = sampler_names[static_cast<int>(sampler)];
    r.kernel = generic_kernel ? "generic" : "specialised";
    ThreadPool pool(threads);
    TimedRender timed = render_timed(pool, scene->camera, *compiled, settings);
    r.wall_seconds = timed.wall_seconds;
    r.cpu_seconds = timed.cpu_seconds;
    r.samples = timed.state.film.total_samples() + timed.state.film.dropped_samples();
    r.rays = timed.rays;
    return r;
}

BuildBenchResult run_build_bench(size_t count, uint64_t seed) {
    BuildBenchResult r;
    r.primitives = count;
    Rng rng(seed, 7);
    // Spheres uniform in a cube whose side grows with the cube root of the count, radius a fifth of the
    // mean spacing: the density of the books' cover grid.
    double side = 10.0 * std::cbrt(static_cast<double>(count));
    Scene scene;
    uint32_t m = add_lambertian(scene, Color(0.5f));
    scene.groups[0].objects.reserve(count);
    std::vector<Aabb> bounds;
    bounds.reserve(count);
    for (size_t i = 0; i < count; ++i) {
        DVec3 c(side * rng.next_float(), side * rng.next_float(), side * rng.next_float());
        float radius = 2.0f;
        scene.groups[0].objects.push_back({SphereShape{c, radius, std::nullopt}, m});
        Vec3 cf = to_float(c);
        bounds.push_back(Aabb{cf - Vec3(radius), cf + Vec3(radius)});
    }
    scene.camera.look_from = DVec3(-side, side / 2, -side);
    scene.camera.look_at = DVec3(side / 2);
    double cpu0 = process_cpu_seconds();
    auto start = std::chrono::steady_clock::now();
    std::vector<uint8_t> kinds(count, leaf_spheres);
    HugePageVector<SphereBlock> blocks;
    WideBvh bvh = build_wide_bvh(bounds, kinds, [&](uint8_t, std::span<const uint32_t> items) {
        SphereBlock block = SphereBlock::make_empty();
        for (size_t i = 0; i < items.size(); ++i) {
            const Aabb& b = bounds[items[i]];
            block.set(static_cast<int>(i), Sphere{b.centroid(), Vec3(0.0f), 0.5f * b.extent().x}, items[i]);
        }
        blocks.push_back(block);
        return static_cast<uint32_t>(blocks.size() - 1);
    });
    r.bvh_seconds = seconds_since(start);
    r.bvh_cpu_seconds = process_cpu_seconds() - cpu0;
    start = std::chrono::steady_clock::now();
    Result<CompiledScene> compiled = compile_scene(scene);
    r.compile_seconds = seconds_since(start);
    if (compiled && !compiled->blases.empty()) {
        const Blas& b = compiled->blases[0];
        r.bvh_bytes = b.bvh.nodes.size() * sizeof(WideNode);
        r.leaf_bytes = b.bvh_bytes() - r.bvh_bytes;
        r.record_bytes = b.prims.size() * sizeof(Primitive) + b.spheres.size() * sizeof(Sphere) +
                         b.prim_object.size() * sizeof(uint32_t);
    }
    return r;
}

}  // namespace glint
