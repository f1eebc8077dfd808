#include "cli.h"

#include "provenance.h"

#include "accel/embree_scene.h"
#include "film/image_io.h"
#include "render/bench.h"
#include "render/error_bench.h"
#include "render/render.h"
#include "render/stress.h"
#include "scene/builtin_scenes.h"
#include "sceneio/scene_json.h"
#include "sceneio/scene_source.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace glint::app {
namespace {

int usage_error(const std::string& message) {
    std::fprintf(stderr, "glint: error: %s\n", message.c_str());
    return exit_usage;
}

bool ends_with(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// Prints a progress bar on stderr when it is a terminal.
class ProgressBar {
public:
    ProgressBar() : m_enabled(::isatty(STDERR_FILENO) != 0) {}
    void update(double fraction) {
        if (!m_enabled) return;
        int percent = static_cast<int>(fraction * 100.0);
        if (percent == m_last) return;
        m_last = percent;
        int filled = percent * 40 / 100;
        std::fprintf(stderr, "\r[%.*s%*s] %3d%%", filled, "########################################", 40 - filled, "", percent);
        std::fflush(stderr);
    }
    void finish() {
        if (m_enabled && m_last >= 0) std::fprintf(stderr, "\r%*s\r", 48, "");
    }

private:
    bool m_enabled;
    int m_last = -1;
};

}  // namespace

int run_scenes() {
    for (const BuiltinScene& s : builtin_scenes())
        std::printf("%-18s %s\n", std::string(s.name).c_str(), std::string(s.description).c_str());
    return exit_ok;
}

int run_render(const RenderOptions& o) {
    Result<ImageFormat> format = image_format_of(o.out);
    if (!format) return usage_error(format.error());
    if (o.half && *format != ImageFormat::exr) return usage_error("--half: only for .exr output, not " + o.out);
    for (auto [name, value] : {std::pair{"--width", o.width}, {"--height", o.height}, {"--spp", o.spp},
                               {"--depth", o.depth}, {"--threads", o.threads}})
        if (value && *value <= 0) return usage_error(std::string(name) + " must be a positive integer, got " + std::to_string(*value));

    if (o.accel != "bvh" && o.accel != "embree") return usage_error("--accel: expected bvh or embree, got '" + o.accel + "'");
    if (o.accel == "embree" && !embree_available())
        return usage_error("--accel embree: this build has no Embree backend (install libembree-dev and configure with GLINT_EMBREE=ON)");
    Integrator integrator = Integrator::nee;
    if (o.integrator && !parse_integrator(*o.integrator, &integrator))
        return usage_error("--integrator: expected books or nee, got '" + *o.integrator + "'");
    SamplerKind sampler = SamplerKind::random;
    if (o.sampler && !parse_sampler(*o.sampler, &sampler))
        return usage_error("--sampler: expected random or sobol, got '" + *o.sampler + "'");
    if (o.noise_threshold && !(*o.noise_threshold > 0.0 && *o.noise_threshold < 1e3))
        return usage_error("--noise-threshold: expected a positive relative error such as 0.02, got " + std::to_string(*o.noise_threshold));
    if (o.time && !(*o.time > 0.0 && *o.time < 1e7)) return usage_error("--time: expected a positive number of seconds, got " + std::to_string(*o.time));
    Result<Scene> scene = load_scene_source(o.scene);
    if (!scene) return usage_error(scene.error());
    const RenderDefaults& d = scene->defaults;
    // What the scene file says (a scene saved from the viewer), unless the command line says otherwise.
    if (!o.integrator && !d.integrator.empty()) parse_integrator(d.integrator, &integrator);
    if (!o.sampler && !d.sampler.empty()) parse_sampler(d.sampler, &sampler);

    RenderSettings settings;
    double aspect = static_cast<double>(d.width) / d.height;
    settings.width = o.width.value_or(o.height ? std::max(1, static_cast<int>(*o.height * aspect)) : d.width);
    settings.height = o.height.value_or(o.width ? std::max(1, static_cast<int>(*o.width / aspect)) : d.height);
    // With a time budget and no sample count, the budget alone ends the render.
    settings.samples_per_pixel = o.spp.value_or(o.time ? (1 << 24) : d.samples_per_pixel);
    settings.max_depth = o.depth.value_or(d.max_depth);
    settings.seed = o.seed.value_or(d.seed);
    settings.generic_kernel = o.generic;
    settings.noise_threshold = static_cast<float>(o.noise_threshold.value_or(0.0));
    settings.integrator = integrator;
    settings.sampler = sampler;
    if (static_cast<int64_t>(settings.width) * settings.height > (int64_t{1} << 28))
        return usage_error("image of " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                           " pixels is too large (at most 2^28 pixels)");
    int threads = o.threads.value_or(ThreadPool::hardware_threads());

    CompileOptions compile_options;
    compile_options.limits = {o.max_instances, o.max_primitives, o.max_planes, o.max_texture_pixels};
    Result<CompiledScene> compiled = compile_scene(*scene, compile_options);
    if (!compiled) return usage_error((ends_with(o.scene, ".json") ? "" : "scene '" + o.scene + "': ") + compiled.error());
    for (const std::string& w : compiled->warnings) std::fprintf(stderr, "glint: warning: %s\n", w.c_str());
    if (Status s = check_writable(o.out); !s) return usage_error(s.error());
    if (o.verbose) {
        CompiledScene::Memory m = compiled->memory();
        size_t n = compiled->instances.size();
        std::fprintf(stderr,
                     "glint: scene memory %.1f MB: %zu instances %.1f MB (%zu bytes each, with the TLAS %.0f bytes each), TLAS %.1f MB, "
                     "BLAS %.1f MB for %zu primitives, textures %.1f MB, %zu lights %.1f KB\n",
                     m.total() * 1e-6, n, m.instances * 1e-6, sizeof(InstancePrim), n ? double(m.instances + m.tlas) / n : 0.0,
                     m.tlas * 1e-6, m.blas * 1e-6, compiled->primitive_count(), m.textures * 1e-6, compiled->lights.size(),
                     m.lights * 1e-3);
    }
#ifdef GLINT_HAVE_EMBREE
    if (o.accel == "embree") {
        Result<std::shared_ptr<const EmbreeScene>> embree = build_embree_scene(*compiled);
        if (!embree) {
            std::fprintf(stderr, "glint: error: %s\n", embree.error().c_str());
            return exit_failure;
        }
        compiled->embree = *embree;
        settings.embree = true;
    }
#endif

    Camera camera = make_camera(scene->camera, settings.width, settings.height, compiled->render_origin);
    RenderState state = make_render_state(settings);
    ThreadPool pool(threads);
    ProgressBar bar;
    PassControl control;
    control.progress = [&](double f) { bar.update(f); };
    auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    const size_t pixels = static_cast<size_t>(settings.width) * settings.height;
    if (!o.noise_threshold && !o.time) {
        render_pass(pool, *compiled, camera, settings, state, settings.samples_per_pixel, control);
    } else {
        // Passes of 16 samples and then as many as the pixels still sampled have (16, 32, 64, ... in all):
        // a schedule fixed in advance, so that which pixels stop, and when, depends on the film alone. A time
        // budget shortens the last pass to what the time left allows, at the rate measured so far.
        control.progress = nullptr;
        while (state.samples < settings.samples_per_pixel) {
            int count = std::min(std::max(state.samples, 16), settings.samples_per_pixel - state.samples);
            if (o.time) {
                double left = *o.time - elapsed();
                if (left <= 0) break;
                if (state.samples > 0) {
                    double per_sample = elapsed() / state.samples;  // per sample of every pixel still sampled
                    count = static_cast<int>(std::clamp(left / std::max(per_sample, 1e-12), 1.0, static_cast<double>(count)));
                }
            }
            render_pass(pool, *compiled, camera, settings, state, count, control);
            bar.update(o.time ? std::min(1.0, elapsed() / *o.time) : static_cast<double>(state.samples) / settings.samples_per_pixel);
            if (o.noise_threshold && update_converged(state, settings.noise_threshold) == 0) break;
        }
    }
    double seconds = elapsed();
    bar.finish();

    Status saved = *format == ImageFormat::png
                       ? save_png(o.out, settings.width, settings.height, resolve_display(state),
                                  image_provenance(o.scene, settings, state.samples))
                   : *format == ImageFormat::exr
                       ? save_exr(o.out, settings.width, settings.height, state.film.linear_rgb(),
                                  o.half ? ExrPixels::half : ExrPixels::float32)
                       : save_pfm(o.out, settings.width, settings.height, state.film.linear_rgb());
    if (!saved) {
        std::fprintf(stderr, "glint: error: %s\n", saved.error().c_str());
        return exit_failure;
    }
    uint64_t samples = state.film.total_samples() + state.film.dropped_samples();
    if (o.noise_threshold)
        std::fprintf(stderr, "glint: adaptive: %.1f spp on average; %zu of %zu pixels stopped below relative error %g; "
                             "mean relative error %.4f\n",
                     static_cast<double>(samples) / pixels, state.converged_count, pixels, *o.noise_threshold,
                     state.film.mean_relative_error());
    else if (o.time)
        std::fprintf(stderr, "glint: %d spp in the time given; mean relative error %.4f\n", state.samples, state.film.mean_relative_error());
    std::fprintf(stderr, "glint: %s %dx%d, %d spp, depth %d, %d threads, %s, %s, %s: %.3f s, %llu samples, %.0f samples/s",
                 o.out.c_str(), settings.width, settings.height, state.samples, settings.max_depth, threads,
                 o.accel == "embree" ? "Embree" : "built-in BVH", integrator_names[int(integrator)], sampler_names[int(sampler)],
                 seconds, static_cast<unsigned long long>(samples), samples / std::max(seconds, 1e-9));
    std::fprintf(stderr, "; dropped (non-finite) %llu, negative %llu, self-hits %llu\n",
                 static_cast<unsigned long long>(state.film.dropped_samples()),
                 static_cast<unsigned long long>(state.film.negative_samples()),
                 static_cast<unsigned long long>(state.self_hits));
    return exit_ok;
}

int run_export(const ExportOptions& o) {
    if (!ends_with(o.out, ".json")) return usage_error(o.out + ": the exported scene file must end in .json");
    Result<Scene> scene = load_scene_source(o.scene);
    if (!scene) return usage_error(scene.error());
    if (Status s = save_scene_json(*scene, o.out); !s) return usage_error(s.error());
    std::fprintf(stderr, "glint: wrote %s\n", o.out.c_str());
    return exit_ok;
}

int run_stress(const StressOptions& o) {
    for (double v : o.scales)
        if (!(v > 0.0 && std::isfinite(v))) return usage_error("--scales: every scale must be positive and finite, got " + std::to_string(v));
    for (double v : o.offsets)
        if (!std::isfinite(v)) return usage_error("--offsets: every offset must be finite");
    if (o.scales.empty() || o.offsets.empty()) return usage_error("--scales and --offsets need at least one value each");
    if (o.width <= 0) return usage_error("--width must be a positive integer, got " + std::to_string(o.width));
    if (o.spp < 2) return usage_error("--spp must be at least 2 (the comparison needs each pixel's variance), got " + std::to_string(o.spp));
    for (auto [name, value] : {std::pair{"--depth", o.depth}, {"--threads", o.threads}})
        if (value && *value <= 0) return usage_error(std::string(name) + " must be a positive integer, got " + std::to_string(*value));
    Result<Scene> scene = load_scene_source(o.scene);
    if (!scene) return usage_error(scene.error());
    if (!o.json.empty())
        if (Status s = check_writable(o.json); !s) return usage_error(s.error());

    StressSettings settings;
    if (!parse_integrator(o.integrator, &settings.integrator))
        return usage_error("--integrator: expected books or nee, got '" + o.integrator + "'");
    if (!parse_sampler(o.sampler, &settings.sampler)) return usage_error("--sampler: expected random or sobol, got '" + o.sampler + "'");
    settings.scales = o.scales;
    settings.offsets = o.offsets;
    settings.width = o.width;
    settings.samples_per_pixel = o.spp;
    settings.max_depth = o.depth.value_or(0);
    settings.threads = o.threads.value_or(0);
    settings.seed = o.seed;

    std::printf("%10s %10s | %9s %7s | %9s %7s %7s | %8s %6s %12s | %7s %8s %9s | %s\n", "scale", "offset", "mean", "sigma",
                "block", "sigma", "limit", "time s", "ratio", "rays", "dropped", "negative", "self-hits", "verdict");
    double reference_seconds = 0.0;
    auto print_row = [&](const StressRow& r) {
        if (!r.compiled) {
            std::printf("%10.3g %10.3g | does not compile: %s | FAIL\n", r.scale, r.offset, r.error.c_str());
            return;
        }
        bool reference = reference_seconds == 0.0;
        if (reference) reference_seconds = std::max(r.seconds, 1e-9);
        const FilmComparison& c = r.comparison;
        char limit[16] = "      -";
        if (!reference) std::snprintf(limit, sizeof limit, "%7.2f", r.block_threshold);
        std::printf("%10.3g %10.3g | %+8.3f%% %+7.2f | %+8.2f%% %+7.2f %s | %8.3f %6.3f %12llu | %7llu %8llu %9llu | %s\n",
                    r.scale, r.offset, 100.0 * c.mean_relative, c.mean_z, 100.0 * c.worst_block_relative, c.worst_block_z,
                    limit, r.seconds, r.seconds / reference_seconds, static_cast<unsigned long long>(r.rays),
                    static_cast<unsigned long long>(r.dropped), static_cast<unsigned long long>(r.negative),
                    static_cast<unsigned long long>(r.self_hits), reference ? "reference" : (r.pass ? "ok" : "FAIL"));
        std::fflush(stdout);
    };
    Result<StressReport> report = run_stress(*scene, settings, print_row);
    if (!report) return usage_error((ends_with(o.scene, ".json") ? "" : "scene '" + o.scene + "': ") + report.error());
    std::printf("%dx%d, %d spp, depth %d, blocks of %d px; mean within %.0f sigma, worst block within the limit "
                "(Sidak, 4-sigma rate): %s\n",
                report->width, report->height, report->samples_per_pixel, report->max_depth, report->block,
                settings.mean_sigmas, report->pass() ? "every variant matches the unit scene" : "SOME VARIANTS DIFFER");

    if (!o.json.empty()) {
        std::string out = "[\n";
        char line[1024];
        for (size_t i = 0; i < report->rows.size(); ++i) {
            const StressRow& r = report->rows[i];
            const FilmComparison& c = r.comparison;
            std::snprintf(line, sizeof line,
                          "  {\"scene\": \"%s\", \"scale\": %.17g, \"offset\": %.17g, \"compiled\": %s, \"width\": %d, "
                          "\"height\": %d, \"spp\": %d, \"mean_relative\": %.9g, \"mean_sigma\": %.6g, "
                          "\"worst_block_relative\": %.9g, \"worst_block_sigma\": %.6g, \"block_limit\": %.6g, "
                          "\"seconds\": %.6g, \"reference_seconds\": %.6g, \"rays\": %llu, \"reference_rays\": %llu, "
                          "\"dropped\": %llu, \"negative\": %llu, \"self_hits\": %llu, \"pass\": %s}%s\n",
                          scene->name.c_str(), r.scale, r.offset, r.compiled ? "true" : "false", report->width,
                          report->height, report->samples_per_pixel, c.mean_relative, c.mean_z, c.worst_block_relative,
                          c.worst_block_z, r.block_threshold, r.seconds, report->reference_seconds,
                          static_cast<unsigned long long>(r.rays), static_cast<unsigned long long>(report->reference_rays),
                          static_cast<unsigned long long>(r.dropped), static_cast<unsigned long long>(r.negative),
                          static_cast<unsigned long long>(r.self_hits), r.pass ? "true" : "false",
                          i + 1 < report->rows.size() ? "," : "");
            out += line;
        }
        out += "]\n";
        if (Status s = write_file_atomic(o.json, std::vector<uint8_t>(out.begin(), out.end())); !s) {
            std::fprintf(stderr, "glint: error: %s\n", s.error().c_str());
            return exit_failure;
        }
    }
    return report->pass() ? exit_ok : exit_failure;
}

int run_bench(const BenchOptions& o) {
    if (o.accel != "bvh" && o.accel != "embree" && o.accel != "both")
        return usage_error("--accel: expected bvh, embree or both, got '" + o.accel + "'");
    if (o.accel != "bvh" && !embree_available())
        return usage_error("--accel " + o.accel + ": this build has no Embree backend (install libembree-dev and configure with GLINT_EMBREE=ON)");
    Integrator integrator;
    if (!parse_integrator(o.integrator, &integrator)) return usage_error("--integrator: expected books or nee, got '" + o.integrator + "'");
    SamplerKind sampler;
    if (!parse_sampler(o.sampler, &sampler)) return usage_error("--sampler: expected random or sobol, got '" + o.sampler + "'");
    if (!o.json.empty())
        if (Status s = check_writable(o.json); !s) return usage_error(s.error());
    std::string rows = "[\n";
    char line[1024];
    if (o.build) {
        if (*o.build <= 0 || *o.build > 100000000) return usage_error("--build: expected a count in 1..100000000, got " + std::to_string(*o.build));
        BuildBenchResult b = run_build_bench(static_cast<size_t>(*o.build));
        std::printf("wide BVH over %zu random spheres: build %.3f s wall, %.3f s CPU; whole compile %.3f s; %.1f bytes per "
                    "primitive (nodes %zu + sphere blocks %zu bytes); primitive records beside it %.1f bytes per primitive\n",
                    b.primitives, b.bvh_seconds, b.bvh_cpu_seconds, b.compile_seconds, b.bytes_per_primitive(), b.bvh_bytes,
                    b.leaf_bytes, b.primitives ? static_cast<double>(b.record_bytes) / b.primitives : 0.0);
        std::snprintf(line, sizeof line,
                      "  {\"primitives\": %zu, \"build_s\": %.6g, \"build_cpu_s\": %.6g, \"compile_s\": %.6g, "
                      "\"bvh_bytes\": %zu, \"leaf_bytes\": %zu, \"record_bytes\": %zu, \"bytes_per_primitive\": %.4g}\n",
                      b.primitives, b.bvh_seconds, b.bvh_cpu_seconds, b.compile_seconds, b.bvh_bytes, b.leaf_bytes,
                      b.record_bytes, b.bytes_per_primitive());
        rows += line;
    } else {
        std::vector<BenchWorkload> chosen;
        for (const BenchWorkload& w : bench_workloads())
            if (o.scenes.empty() || std::find(o.scenes.begin(), o.scenes.end(), w.scene) != o.scenes.end()) chosen.push_back(w);
        for (const std::string& name : o.scenes)
            if (std::none_of(bench_workloads().begin(), bench_workloads().end(), [&](const BenchWorkload& w) { return name == w.scene; }))
                return usage_error("--scenes: no workload '" + name + "' (known: cover, cornell-box, final)");
        std::vector<int> threads = o.threads;
        if (threads.empty()) {
            threads.push_back(1);
            if (ThreadPool::hardware_threads() > 1) threads.push_back(ThreadPool::hardware_threads());
        }
        for (int t : threads)
            if (t <= 0 || t > 1024) return usage_error("--threads: expected counts in 1..1024, got " + std::to_string(t));
        if (o.repeat < 1 || o.repeat > 1000) return usage_error("--repeat: expected a count in 1..1000, got " + std::to_string(o.repeat));
        std::printf("estimator %s, sampler %s\n", o.integrator.c_str(), o.sampler.c_str());
        std::printf("%-12s %9s %4s %5s %7s %5s %-11s %8s %8s %8s %10s %11s %12s\n", "scene", "size", "spp", "depth",
                    "threads", "accel", "kernel", "build s", "wall s", "cpu s", "samples", "rays", "Mrays/cpu-s");
        bool first = true;
        std::vector<bool> backends;  // false: built-in BVH, true: Embree
        if (o.accel != "embree") backends.push_back(false);
        if (o.accel != "bvh") backends.push_back(true);
        // One row per workload, thread count and backend; with --repeat, every row once a round, so that a
        // change in the machine's load falls on all of them alike.
        struct Row {
            const BenchWorkload* workload;
            int threads;
            bool embree;
            std::vector<BenchResult> runs;
        };
        std::vector<Row> table;
        for (const BenchWorkload& w : chosen)
            for (int t : threads)
                for (bool embree : backends) table.push_back({&w, t, embree, {}});
        for (int round = 1; round <= o.repeat; ++round) {
            for (size_t i = 0; i < table.size(); ++i) {
                Row& row = table[i];
                const BenchWorkload& w = *row.workload;
                Result<BenchResult> r = glint::run_bench(w, row.threads, o.generic, row.embree, integrator, sampler);
                if (!r) {
                    std::fprintf(stderr, "glint: error: %s: %s\n", w.scene, r.error().c_str());
                    return exit_failure;
                }
                row.runs.push_back(*r);
                char size[32];
                std::snprintf(size, sizeof size, "%dx%d", w.width, w.height);
                std::printf("%-12s %9s %4d %5d %7d %5s %-11s %8.3f %8.3f %8.3f %10llu %11llu %12.2f\n", w.scene, size,
                            w.samples_per_pixel, w.max_depth, row.threads, r->accel.c_str(), r->kernel.c_str(), r->build_seconds,
                            r->wall_seconds, r->cpu_seconds, static_cast<unsigned long long>(r->samples),
                            static_cast<unsigned long long>(r->rays), r->mrays_per_cpu_second());
                std::fflush(stdout);
                std::snprintf(line, sizeof line,
                              "%s  {\"scene\": \"%s\", \"width\": %d, \"height\": %d, \"spp\": %d, \"depth\": %d, "
                              "\"threads\": %d, \"accel\": \"%s\", \"integrator\": \"%s\", \"sampler\": \"%s\", \"kernel\": \"%s\", "
                              "\"run\": %d, \"build_s\": %.6g, \"wall_s\": %.6g, \"cpu_s\": %.6g, \"samples\": %llu, \"rays\": %llu, "
                              "\"mrays_per_cpu_s\": %.6g}",
                              first ? "" : ",\n", w.scene, w.width, w.height, w.samples_per_pixel, w.max_depth, row.threads,
                              r->accel.c_str(), r->integrator.c_str(), r->sampler.c_str(), r->kernel.c_str(), round, r->build_seconds,
                              r->wall_seconds, r->cpu_seconds, static_cast<unsigned long long>(r->samples),
                              static_cast<unsigned long long>(r->rays), r->mrays_per_cpu_second());
                rows += line;
                first = false;
                // The ratio of this round's pair, when Embree's row follows the built-in one.
                if (o.repeat == 1 && row.embree && backends.size() == 2) {
                    double builtin_cpu = table[i - 1].runs.back().cpu_seconds;
                    std::printf("%-12s %d threads: built-in BVH at %.2fx Embree's speed (CPU s: Embree %.3f, built-in %.3f)\n",
                                w.scene, row.threads, r->cpu_seconds / std::max(builtin_cpu, 1e-9), r->cpu_seconds, builtin_cpu);
                }
            }
        }
        if (o.repeat > 1) {
            // Best and median CPU and wall seconds of each row's runs (the rays are the same in every run).
            auto best_and_median = [](const Row& row, double BenchResult::*seconds) {
                std::vector<double> v;
                for (const BenchResult& r : row.runs) v.push_back(r.*seconds);
                std::sort(v.begin(), v.end());
                size_t n = v.size();
                return std::pair{v[0], n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2])};
            };
            std::printf("\n%d runs each, best and median:\n%-12s %7s %6s %9s %9s %10s %10s %12s %12s\n", o.repeat, "scene",
                        "threads", "accel", "cpu s", "(median)", "wall s", "(median)", "Mrays/cpu-s", "(median)");
            for (size_t i = 0; i < table.size(); ++i) {
                const Row& row = table[i];
                auto [best, median] = best_and_median(row, &BenchResult::cpu_seconds);
                auto [wall_best, wall_median] = best_and_median(row, &BenchResult::wall_seconds);
                double rays = static_cast<double>(row.runs[0].rays) * 1e-6;
                std::printf("%-12s %7d %6s %9.3f %9.3f %10.3f %10.3f %12.2f %12.2f\n", row.workload->scene, row.threads,
                            row.embree ? "embree" : "bvh", best, median, wall_best, wall_median, rays / std::max(best, 1e-9),
                            rays / std::max(median, 1e-9));
                if (row.embree && backends.size() == 2) {
                    auto [builtin_best, builtin_median] = best_and_median(table[i - 1], &BenchResult::cpu_seconds);
                    std::printf("%-12s %d threads: built-in BVH at %.2fx Embree's speed by best, %.2fx by median\n",
                                row.workload->scene, row.threads, best / std::max(builtin_best, 1e-9),
                                median / std::max(builtin_median, 1e-9));
                }
            }
        }
        rows += "\n";
    }
    rows += "]\n";
    if (!o.json.empty())
        if (Status s = write_file_atomic(o.json, std::vector<uint8_t>(rows.begin(), rows.end())); !s) {
            std::fprintf(stderr, "glint: error: %s\n", s.error().c_str());
            return exit_failure;
        }
    return exit_ok;
}

namespace {

/// FNV-1a of a file's bytes, for names that change when a scene file does.
uint64_t file_hash(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    uint64_t h = 0xcbf29ce484222325ull;
    char c;
    while (in.get(c)) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
    return h;
}

std::string default_cache_dir() {
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/glint";
    if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.cache/glint";
    return "/tmp/glint-cache";
}

std::string seconds_text(double s) {
    if (!std::isfinite(s)) return "not reached";
    char b[32];
    std::snprintf(b, sizeof b, "%.3g s", s);
    return b;
}

}  // namespace

namespace {
/// "nee sobol", or "nee sobol adaptive 0.02".
std::string config_name(const ErrorConfig& c) {
    std::string name = std::string(integrator_names[int(c.integrator)]) + " " + sampler_names[int(c.sampler)];
    if (c.noise_threshold > 0.0f) {
        char b[32];
        std::snprintf(b, sizeof b, " adaptive %g", c.noise_threshold);
        name += b;
    }
    return name;
}
}  // namespace

int run_bench_error(const ErrorBenchCliOptions& o) {
    std::vector<ErrorConfig> configs;
    for (const std::string& i : o.integrators) {
        Integrator integrator;
        if (!parse_integrator(i, &integrator)) return usage_error("--integrator: expected books or nee, got '" + i + "'");
        for (const std::string& sm : o.samplers) {
            SamplerKind sampler;
            if (!parse_sampler(sm, &sampler)) return usage_error("--sampler: expected random or sobol, got '" + sm + "'");
            configs.push_back({integrator, sampler});
            if (o.noise_threshold) configs.push_back({integrator, sampler, static_cast<float>(*o.noise_threshold)});
        }
    }
    if (o.noise_threshold && !(*o.noise_threshold > 0.0 && *o.noise_threshold < 1e3))
        return usage_error("--noise-threshold: expected a positive relative error such as 0.02");
    if (configs.empty()) return usage_error("--integrator and --sampler: nothing to measure");
    if (o.max_spp && o.seconds) return usage_error("--max-spp and --seconds: give one or the other");
    if (o.max_spp && (*o.max_spp < 1 || *o.max_spp > (1 << 20))) return usage_error("--max-spp: expected 1..1048576, got " + std::to_string(*o.max_spp));
    if (o.seconds && !(*o.seconds > 0 && *o.seconds < 1e6)) return usage_error("--seconds: expected a positive number of seconds");
    if (o.seeds < 1 || o.seeds > 1000) return usage_error("--seeds: expected 1..1000, got " + std::to_string(o.seeds));
    if (o.width < 1 || o.width > 8192) return usage_error("--width: expected 1..8192, got " + std::to_string(o.width));
    if (o.depth && *o.depth <= 0) return usage_error("--depth must be a positive integer, got " + std::to_string(*o.depth));
    if (o.threads && *o.threads <= 0) return usage_error("--threads must be a positive integer, got " + std::to_string(*o.threads));
    if (o.reference_spp && (*o.reference_spp < 1 || *o.reference_spp > (1 << 24)))
        return usage_error("--reference-spp: expected 1..16777216, got " + std::to_string(*o.reference_spp));
    if (!o.plot.empty() && !ends_with(o.plot, ".png")) return usage_error("--plot " + o.plot + ": the plot is written as .png");
    for (const std::string* out : {&o.csv, &o.plot})
        if (!out->empty())
            if (Status st = check_writable(*out); !st) return usage_error(st.error());

    Result<Scene> scene = load_scene_source(o.scene);
    if (!scene) return usage_error(scene.error());
    Result<CompiledScene> compiled = compile_scene(*scene);
    if (!compiled) return usage_error((ends_with(o.scene, ".json") ? "" : "scene '" + o.scene + "': ") + compiled.error());
    RenderSettings base;
    base.width = o.width;
    base.height = std::max(1, static_cast<int>(o.width * static_cast<double>(scene->defaults.height) / scene->defaults.width));
    base.max_depth = o.depth.value_or(scene->defaults.max_depth);
    Camera camera = make_camera(scene->camera, base.width, base.height, compiled->render_origin);
    ThreadPool pool(o.threads.value_or(ThreadPool::hardware_threads()));
    int max_spp = 1;
    while (max_spp * 2 <= o.max_spp.value_or(256)) max_spp *= 2;

    // The reference: given, or rendered once by nee with Sobol samples under seeds none of the levels use.
    std::vector<float> reference;
    if (!o.reference.empty()) {
        Result<FloatImage> ref = load_float_image(o.reference);
        if (!ref) return usage_error(ref.error());
        if (ref->width != base.width || ref->height != base.height)
            return usage_error(o.reference + ": the reference is " + std::to_string(ref->width) + "x" + std::to_string(ref->height) +
                               ", the renders " + std::to_string(base.width) + "x" + std::to_string(base.height));
        reference = ref->rgb;
    } else {
        int ref_spp = o.reference_spp.value_or(std::max(4096, 16 * max_spp));
        constexpr uint64_t reference_seed = 1000003;
        std::string tag = ends_with(o.scene, ".json")
                              ? std::filesystem::path(o.scene).stem().string() + "-" + [&] {
                                    char b[20];
                                    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(file_hash(o.scene)));
                                    return std::string(b);
                                }()
                              : o.scene;
        std::string dir = o.cache_dir.empty() ? default_cache_dir() : o.cache_dir;
        std::string path = dir + "/reference-" + tag + "-" + std::to_string(base.width) + "x" + std::to_string(base.height) + "-depth" +
                           std::to_string(base.max_depth) + "-" + std::to_string(ref_spp) + "spp-nee-sobol-seed" +
                           std::to_string(reference_seed) + ".pfm";
        if (Result<FloatImage> cached = load_pfm(path); cached && cached->width == base.width && cached->height == base.height) {
            std::printf("reference: %s (cached)\n", path.c_str());
            reference = cached->rgb;
        } else {
            std::error_code ec;
            std::filesystem::create_directories(dir, ec);
            if (ec) return usage_error("--cache-dir " + dir + ": " + ec.message());
            std::printf("reference: rendering %dx%d at %d spp (nee, sobol, seed %llu) into %s\n", base.width, base.height, ref_spp,
                        static_cast<unsigned long long>(reference_seed), path.c_str());
            std::fflush(stdout);
            RenderSettings rs = base;
            rs.samples_per_pixel = ref_spp;
            rs.seed = reference_seed;
            rs.integrator = Integrator::nee;
            rs.sampler = SamplerKind::sobol;
            RenderState state = make_render_state(rs);
            ProgressBar bar;
            PassControl control;
            control.progress = [&](double f) { bar.update(f); };
            render_pass(pool, *compiled, camera, rs, state, ref_spp, control);
            bar.finish();
            reference = state.film.linear_rgb();
            if (Status st = save_pfm(path, base.width, base.height, reference); !st) {
                std::fprintf(stderr, "glint: error: %s\n", st.error().c_str());
                return exit_failure;
            }
        }
    }

    ErrorBenchOptions options;
    options.configs = configs;
    options.max_spp = max_spp;
    options.max_seconds = o.seconds.value_or(0.0);
    options.seeds = o.seeds;
    std::printf("%s %dx%d, depth %d, %d threads, %d seeds a level; seconds are CPU seconds (all threads)\n", o.scene.c_str(),
                base.width, base.height, base.max_depth, pool.thread_count(), o.seeds);
    std::printf("%-30s %7s %9s %10s %12s %12s %12s\n", "configuration", "spp", "mean spp", "seconds", "mse", "rmse", "relmse");
    std::vector<ErrorRow> rows = run_error_bench(pool, *compiled, camera, base, reference, options, [](const ErrorRow& r) {
        std::printf("%-30s %7d %9.1f %10.4f %12.5g %12.5g %12.5g\n", config_name(r.config).c_str(), r.spp, r.mean_spp, r.seconds,
                    r.mse, r.rmse, r.relmse);
        std::fflush(stdout);
    });

    // Per configuration: slopes, and the time and samples to reach relMSE 0.01.
    std::printf("\n%-30s %14s %14s %20s %18s\n", "configuration", "slope mse/spp", "slope mse/s", "time to relmse 0.01",
                "spp to relmse 0.01");
    double books_time = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::pair<std::string, double>> times;
    for (const ErrorConfig& c : configs) {
        std::vector<double> spp, sec, mse, rel;
        for (const ErrorRow& r : rows)
            if (r.config.integrator == c.integrator && r.config.sampler == c.sampler && r.config.noise_threshold == c.noise_threshold)
                spp.push_back(r.mean_spp), sec.push_back(r.seconds), mse.push_back(r.mse), rel.push_back(r.relmse);
        double t = log_log_crossing(sec, rel, 0.01), n = log_log_crossing(spp, rel, 0.01);
        std::string name = config_name(c);
        std::printf("%-30s %14.3f %14.3f %20s %18s\n", name.c_str(), log_log_slope(spp, mse), log_log_slope(sec, mse),
                    seconds_text(t).c_str(), std::isfinite(n) ? std::to_string(static_cast<long long>(std::lround(n))).c_str() : "not reached");
        if (c.integrator == Integrator::books && c.sampler == SamplerKind::random && c.noise_threshold == 0.0f) books_time = t;
        times.push_back({name, t});
    }
    if (std::isfinite(books_time))
        for (const auto& [name, t] : times)
            if (std::isfinite(t) && name != "books random") std::printf("%s reaches relmse 0.01 in %.3gx less CPU time than books random\n", name.c_str(), books_time / t);

    std::string csv = o.csv.empty() && !o.plot.empty() ? o.plot.substr(0, o.plot.size() - 4) + ".csv" : o.csv;
    if (!csv.empty()) {
        std::string text = "integrator,sampler,noise_threshold,spp,mean_spp,seconds,wall_seconds,mse,rmse,relmse,seeds\n";
        char line[256];
        for (const ErrorRow& r : rows) {
            std::snprintf(line, sizeof line, "%s,%s,%g,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", integrator_names[int(r.config.integrator)],
                          sampler_names[int(r.config.sampler)], r.config.noise_threshold, r.spp, r.mean_spp, r.seconds, r.wall_seconds,
                          r.mse, r.rmse, r.relmse, r.seeds);
            text += line;
        }
        if (Status st = write_file_atomic(csv, std::vector<uint8_t>(text.begin(), text.end())); !st) {
            std::fprintf(stderr, "glint: error: %s\n", st.error().c_str());
            return exit_failure;
        }
        std::printf("rows: %s\n", csv.c_str());
    }
    if (!o.plot.empty()) {
        std::string title = o.scene + " " + std::to_string(base.width) + "x" + std::to_string(base.height) + ", depth " +
                            std::to_string(base.max_depth) + ", " + std::to_string(pool.thread_count()) + " threads";
        std::string script = std::string(GLINT_SCRIPTS_DIR) + "/plot_error.py";
        pid_t pid = fork();
        if (pid == 0) {
            // Debian's interpreter, which python3-matplotlib installs into, before any other python3 on PATH.
            const char* python = ::access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
            execlp(python, python, script.c_str(), csv.c_str(), o.plot.c_str(), "--title", title.c_str(), static_cast<char*>(nullptr));
            _exit(127);
        }
        int status = 0;
        if (pid < 0 || waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            std::fprintf(stderr, "glint: error: the plot script %s failed (is python3-matplotlib installed? bash scripts/setup)\n", script.c_str());
            return exit_failure;
        }
        std::printf("plot: %s\n", o.plot.c_str());
    }
    return exit_ok;
}

}  // namespace glint::app
