#include "cli.h"

#include "accel/embree_scene.h"
#include "film/image_io.h"
#include "render/bench.h"
#include "render/render.h"
#include "render/stress.h"
#include "scene/builtin_scenes.h"
#include "sceneio/scene_json.h"
#include "sceneio/scene_source.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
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
    for (auto [name, value] : {std::pair{"--width", o.width}, {"--height", o.height}, {"--spp", o.spp},
                               {"--depth", o.depth}, {"--threads", o.threads}})
        if (value && *value <= 0) return usage_error(std::string(name) + " must be a positive integer, got " + std::to_string(*value));

    if (o.accel != "bvh" && o.accel != "embree") return usage_error("--accel: expected bvh or embree, got '" + o.accel + "'");
    if (o.accel == "embree" && !embree_available())
        return usage_error("--accel embree: this build has no Embree backend (install libembree-dev and configure with GLINT_EMBREE=ON)");
    Integrator integrator;
    if (!parse_integrator(o.integrator, &integrator)) return usage_error("--integrator: expected books or nee, got '" + o.integrator + "'");
    SamplerKind sampler;
    if (!parse_sampler(o.sampler, &sampler)) return usage_error("--sampler: expected random or sobol, got '" + o.sampler + "'");
    Result<Scene> scene = load_scene_source(o.scene);
    if (!scene) return usage_error(scene.error());
    const RenderDefaults& d = scene->defaults;

    RenderSettings settings;
    double aspect = static_cast<double>(d.width) / d.height;
    settings.width = o.width.value_or(o.height ? std::max(1, static_cast<int>(*o.height * aspect)) : d.width);
    settings.height = o.height.value_or(o.width ? std::max(1, static_cast<int>(*o.width / aspect)) : d.height);
    settings.samples_per_pixel = o.spp.value_or(d.samples_per_pixel);
    settings.max_depth = o.depth.value_or(d.max_depth);
    settings.seed = o.seed;
    settings.generic_kernel = o.generic;
    settings.integrator = integrator;
    settings.sampler = sampler;
    if (static_cast<int64_t>(settings.width) * settings.height > (int64_t{1} << 28))
        return usage_error("image of " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                           " pixels is too large (at most 2^28 pixels)");
    int threads = o.threads.value_or(ThreadPool::hardware_threads());

    Result<CompiledScene> compiled = compile_scene(*scene);
    if (!compiled) return usage_error((ends_with(o.scene, ".json") ? "" : "scene '" + o.scene + "': ") + compiled.error());
    for (const std::string& w : compiled->warnings) std::fprintf(stderr, "glint: warning: %s\n", w.c_str());
    if (Status s = check_writable(o.out); !s) return usage_error(s.error());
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
    render_pass(pool, *compiled, camera, settings, state, settings.samples_per_pixel, control);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    bar.finish();

    Status saved = *format == ImageFormat::png
                       ? save_png(o.out, settings.width, settings.height, resolve_display(state))
                       : save_pfm(o.out, settings.width, settings.height, state.film.linear_rgb());
    if (!saved) {
        std::fprintf(stderr, "glint: error: %s\n", saved.error().c_str());
        return exit_failure;
    }
    uint64_t samples = static_cast<uint64_t>(settings.width) * settings.height * settings.samples_per_pixel;
    std::fprintf(stderr, "glint: %s %dx%d, %d spp, depth %d, %d threads, %s, %s, %s: %.3f s, %llu samples, %.0f samples/s",
                 o.out.c_str(), settings.width, settings.height, settings.samples_per_pixel, settings.max_depth, threads,
                 o.accel == "embree" ? "Embree" : "built-in BVH", o.integrator.c_str(), o.sampler.c_str(),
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
        std::printf("%-12s %9s %4s %5s %7s %5s %-11s %8s %8s %8s %10s %11s %12s\n", "scene", "size", "spp", "depth",
                    "threads", "accel", "kernel", "build s", "wall s", "cpu s", "samples", "rays", "Mrays/cpu-s");
        bool first = true;
        std::vector<bool> backends;  // false: built-in BVH, true: Embree
        if (o.accel != "embree") backends.push_back(false);
        if (o.accel != "bvh") backends.push_back(true);
        for (const BenchWorkload& w : chosen) {
            for (int t : threads) {
                double builtin_cpu = 0;
                for (bool embree : backends) {
                    Result<BenchResult> r = glint::run_bench(w, t, o.generic, embree);
                    if (!r) {
                        std::fprintf(stderr, "glint: error: %s: %s\n", w.scene, r.error().c_str());
                        return exit_failure;
                    }
                    char size[32];
                    std::snprintf(size, sizeof size, "%dx%d", w.width, w.height);
                    std::printf("%-12s %9s %4d %5d %7d %5s %-11s %8.3f %8.3f %8.3f %10llu %11llu %12.2f\n", w.scene, size,
                                w.samples_per_pixel, w.max_depth, t, r->accel.c_str(), r->kernel.c_str(), r->build_seconds, r->wall_seconds,
                                r->cpu_seconds, static_cast<unsigned long long>(r->samples),
                                static_cast<unsigned long long>(r->rays), r->mrays_per_cpu_second());
                    std::fflush(stdout);
                    std::snprintf(line, sizeof line,
                                  "%s  {\"scene\": \"%s\", \"width\": %d, \"height\": %d, \"spp\": %d, \"depth\": %d, "
                                  "\"threads\": %d, \"accel\": \"%s\", \"integrator\": \"%s\", \"kernel\": \"%s\", \"build_s\": %.6g, "
                                  "\"wall_s\": %.6g, \"cpu_s\": %.6g, \"samples\": %llu, \"rays\": %llu, "
                                  "\"mrays_per_cpu_s\": %.6g}",
                                  first ? "" : ",\n", w.scene, w.width, w.height, w.samples_per_pixel, w.max_depth, t,
                                  r->accel.c_str(), r->integrator.c_str(), r->kernel.c_str(), r->build_seconds, r->wall_seconds, r->cpu_seconds,
                                  static_cast<unsigned long long>(r->samples), static_cast<unsigned long long>(r->rays),
                                  r->mrays_per_cpu_second());
                    rows += line;
                    first = false;
                    if (!embree) builtin_cpu = r->cpu_seconds;
                    if (embree && backends.size() == 2)
                        std::printf("%-12s %d threads: built-in BVH at %.2fx Embree's speed (CPU s: Embree %.3f, built-in %.3f)\n",
                                    w.scene, t, r->cpu_seconds / std::max(builtin_cpu, 1e-9), r->cpu_seconds, builtin_cpu);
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

}  // namespace glint::app
