#include "cli.h"

#include "film/image_io.h"
#include "render/render.h"
#include "scene/builtin_scenes.h"
#include "sceneio/scene_json.h"
#include "sceneio/scene_source.h"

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
    if (static_cast<int64_t>(settings.width) * settings.height > (int64_t{1} << 28))
        return usage_error("image of " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
                           " pixels is too large (at most 2^28 pixels)");
    int threads = o.threads.value_or(ThreadPool::hardware_threads());

    Result<CompiledScene> compiled = compile_scene(*scene);
    if (!compiled) return usage_error((ends_with(o.scene, ".json") ? "" : "scene '" + o.scene + "': ") + compiled.error());
    for (const std::string& w : compiled->warnings) std::fprintf(stderr, "glint: warning: %s\n", w.c_str());
    if (Status s = check_writable(o.out); !s) return usage_error(s.error());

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
    std::fprintf(stderr, "glint: %s %dx%d, %d spp, depth %d, %d threads: %.3f s, %llu samples, %.0f samples/s",
                 o.out.c_str(), settings.width, settings.height, settings.samples_per_pixel, settings.max_depth, threads,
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

}  // namespace glint::app
