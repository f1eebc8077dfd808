// glint: the command line entry point. Parses arguments and hands off to the subcommands in cli.cpp.

#include "cli.h"

#include "integrator/path_tracer.h"

#ifdef GLINT_HAVE_VIEWER
#include "viewer/viewer.h"
#endif

#include <CLI/CLI.hpp>

#include <cstdio>
#include <regex>

namespace {
/// Rejects a leading minus sign, which CLI11 would otherwise wrap around into an unsigned seed.
const CLI::Validator non_negative_integer(
    [](std::string& value) { return !value.empty() && value[0] == '-' ? std::string("must be a non-negative integer") : std::string(); },
    "UINT");
}  // namespace

int main(int argc, char** argv) {
    using namespace glint::app;
    CLI::App app{"Glint: a progressive CPU path tracer for the scenes of \"Ray Tracing in One Weekend\"", "glint"};
    app.require_subcommand(0, 1);
    app.footer("With no subcommand, glint opens the interactive viewer.");

    std::string view_scene = "cover", view_size = "1280x720", screenshot_dir = ".", screenshot;
    uint64_t view_seed = 0;
    int view_threads = 0, exit_after_spp = 0;
    app.add_option("--scene", view_scene, "Viewer: built-in scene name or a .json scene file (default cover)");
    app.add_option("--size", view_size, "Viewer: render and window size, WxH (default 1280x720)");
    app.add_option("--seed", view_seed, "Viewer: random seed (default 0)")->check(non_negative_integer);
    app.add_option("--threads", view_threads, "Viewer: render threads (default: all hardware threads)");
    app.add_option("--screenshot-dir", screenshot_dir, "Viewer: folder for F12 screenshots (default: the working directory)");
    app.add_option("--exit-after-spp", exit_after_spp, "Viewer: render to N samples per pixel at full resolution, then exit (a scripted run: each step the viewer takes is also reported on stderr, for a script to wait on)");
    std::string view_integrator = "nee", view_sampler = "random";
    app.add_option("--integrator", view_integrator, "Viewer: estimator, nee (default) or books");
    app.add_option("--sampler", view_sampler, "Viewer: random (default) or sobol");
    app.add_option("--screenshot", screenshot, "Viewer: with --exit-after-spp, write the final image here (.png, .exr or .pfm)");

    app.add_subcommand("scenes", "List the built-in scenes");

    RenderOptions render;
    CLI::App* render_cmd = app.add_subcommand("render", "Render a scene to an image file, without a display");
    render_cmd->add_option("--scene", render.scene, "Built-in scene name or a .json scene file")->required();
    render_cmd->add_option("--out", render.out, "Output image: .png (8-bit, gamma 2), .exr (linear, OpenEXR) or .pfm (linear float)")->required();
    render_cmd->add_flag("--half", render.half, "Write the .exr in 16-bit half floats (default 32-bit)");
    render_cmd->add_option("--width", render.width, "Image width in pixels (default: the scene's)");
    render_cmd->add_option("--height", render.height, "Image height in pixels (default: from the width and the scene's aspect)");
    render_cmd->add_option("--spp", render.spp, "Samples per pixel (default: the scene's)");
    render_cmd->add_option("--depth", render.depth, "Maximum path segments (default: the scene's)");
    render_cmd->add_option("--seed", render.seed, "Random seed (default 0)")->check(non_negative_integer);
    render_cmd->add_option("--threads", render.threads, "Render threads (default: all hardware threads)");
    render_cmd->add_option("--accel", render.accel, "Acceleration structure: bvh (built-in, default) or embree");
    render_cmd->add_flag("--generic", render.generic, "Trace with the generic kernel instead of the scene's specialised one (same image)");
    render_cmd->add_option("--integrator", render.integrator, "Estimator: nee (light sampling with MIS, default) or books (the books' own)");
    render_cmd->add_option("--sampler", render.sampler, "Random numbers: random (independent, default) or sobol (Owen-scrambled Sobol)");
    render_cmd->add_option("--noise-threshold", render.noise_threshold,
                           "Adaptive sampling: stop sampling pixels whose relative standard error is below this (such as 0.02)");
    render_cmd->add_option("--max-instances", render.max_instances, "Refuse scenes that place groups more often (default 4194304; about 800 bytes each while compiling)");
    render_cmd->add_option("--max-primitives", render.max_primitives, "Refuse scenes whose groups hold more objects (default 67108864)");
    render_cmd->add_option("--max-planes", render.max_planes, "Refuse scenes with more planes after instancing (default 4096)");
    render_cmd->add_option("--max-texture-pixels", render.max_texture_pixels, "Refuse image textures with more pixels (default 67108864)");
    render_cmd->add_flag("--verbose", render.verbose, "Also print the scene's memory by part and per instance");
    render_cmd->add_option("--time", render.time, "Render until this many seconds have passed; --spp is then a cap (default none)");

    ExportOptions exp;
    CLI::App* export_cmd = app.add_subcommand("export", "Write a scene as a JSON scene file");
    export_cmd->add_option("--scene", exp.scene, "Built-in scene name or a .json scene file")->required();
    export_cmd->add_option("--out", exp.out, "Output .json file")->required();

    StressOptions stress;
    CLI::App* stress_cmd = app.add_subcommand(
        "stress", "Render a scene at many scales and distances from the origin and compare each with the unit one");
    stress_cmd->add_option("--scene", stress.scene, "Built-in scene name or a .json scene file")->required();
    stress_cmd->add_option("--scales", stress.scales, "Comma-separated scale factors (default 1e-4,1e-2,1,1e2,1e4)")
        ->delimiter(',');
    stress_cmd->add_option("--offsets", stress.offsets,
                           "Comma-separated offsets v: the scene moves by v (1, -2, 3) (default 0,1e3,1e6)")
        ->delimiter(',');
    stress_cmd->add_option("--width", stress.width, "Image width (default 200; the height follows the scene's aspect)");
    stress_cmd->add_option("--spp", stress.spp, "Samples per pixel, at least 2 (default 64)");
    stress_cmd->add_option("--depth", stress.depth, "Maximum path segments (default: the scene's)");
    stress_cmd->add_option("--seed", stress.seed, "Seed of the unit render; variant k uses seed + k (default 0)")
        ->check(non_negative_integer);
    stress_cmd->add_option("--threads", stress.threads, "Render threads (default: all hardware threads)");
    stress_cmd->add_option("--json", stress.json, "Also write the rows to this JSON file");
    stress_cmd->add_option("--integrator", stress.integrator, "Estimator: nee (default) or books");
    stress_cmd->add_option("--sampler", stress.sampler, "Random numbers: random (default) or sobol");

    BenchOptions bench;
    CLI::App* bench_cmd = app.add_subcommand(
        "bench", "Time the benchmark workloads (cover, cornell-box, final) in wall and CPU seconds, counting every ray");
    bench_cmd->add_option("--scenes", bench.scenes, "Comma-separated workloads (default: all)")->delimiter(',');
    bench_cmd->add_option("--threads", bench.threads, "Comma-separated thread counts (default: 1 and all hardware threads)")
        ->delimiter(',');
    bench_cmd->add_option("--accel", bench.accel, "Acceleration structure: bvh (built-in, default), embree, or both (with the ratio)");
    bench_cmd->add_option("--json", bench.json, "Also write the rows to this JSON file");
    bench_cmd->add_flag("--generic", bench.generic, "Force the generic kernel, which runs every feature's code");
    bench_cmd->add_option("--integrator", bench.integrator, "Estimator: books (default: the books' own, as their code runs) or nee");
    bench_cmd->add_option("--sampler", bench.sampler, "Random numbers: random (default) or sobol");
    bench_cmd->add_option("--repeat", bench.repeat,
                          "Run every row N times, in rounds (all rows, then all again), and print each one's best and median CPU "
                          "seconds: on a shared machine, compare those (default 1)");
    bench_cmd->add_option("--build", bench.build, "Instead: build a BVH over N random spheres, print seconds and bytes per primitive");

    ErrorBenchCliOptions error_bench;
    CLI::App* error_cmd = bench_cmd->add_subcommand(
        "error", "Run time against error: each estimator and sampler at 1, 2, 4, ... spp, against a reference");
    error_cmd->add_option("--scene", error_bench.scene, "Built-in scene name or a .json scene file")->required();
    error_cmd->add_option("--reference", error_bench.reference,
                          "Reference image (.exr or .pfm) of the same size; default: rendered once (nee, sobol, other seeds) and cached");
    error_cmd->add_option("--max-spp", error_bench.max_spp, "Last level of samples per pixel (default 256)");
    error_cmd->add_option("--seconds", error_bench.seconds, "Instead: double the samples while a render has taken less CPU time");
    error_cmd->add_option("--seeds", error_bench.seeds, "Renders per level, with seeds 0..K-1, averaged (default 4)");
    error_cmd->add_option("--integrator", error_bench.integrators, "Comma-separated estimators (default books,nee)")->delimiter(',');
    error_cmd->add_option("--sampler", error_bench.samplers, "Comma-separated samplers (default random,sobol)")->delimiter(',');
    error_cmd->add_option("--width", error_bench.width, "Image width (default 200; the height follows the scene's aspect)");
    error_cmd->add_option("--depth", error_bench.depth, "Maximum path segments (default: the scene's)");
    error_cmd->add_option("--threads", error_bench.threads, "Render threads (default: all hardware threads)");
    error_cmd->add_option("--reference-spp", error_bench.reference_spp, "Samples of the rendered reference (default: 16 x the last level, at least 4096)");
    error_cmd->add_option("--cache-dir", error_bench.cache_dir, "Where rendered references are kept (default $XDG_CACHE_HOME/glint or ~/.cache/glint)");
    error_cmd->add_option("--noise-threshold", error_bench.noise_threshold,
                          "Also run each configuration with adaptive sampling at this threshold (the level's spp a cap)");
    error_cmd->add_option("--csv", error_bench.csv, "Write the rows here: integrator, sampler, noise_threshold, spp, mean_spp, seconds, wall_seconds, mse, rmse, relmse, seeds");
    error_cmd->add_option("--plot", error_bench.plot, "Draw error against time and samples to this .png (python3-matplotlib)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "glint: error: %s (see glint --help)\n", e.what());
        return exit_usage;
    }

    // No exception leaves a command: whatever escapes (memory exhausted, a library's error) ends in one line
    // and exit status 2, never in std::terminate.
    auto guarded = [](auto&& command) -> int {
        try {
            return command();
        } catch (const std::bad_alloc&) {
            std::fprintf(stderr, "glint: error: out of memory (the scene or image needs more than this machine or its limits allow)\n");
        } catch (const std::exception& e) {
            std::fprintf(stderr, "glint: error: %s\n", e.what());
        } catch (...) {
            std::fprintf(stderr, "glint: error: unexpected failure\n");
        }
        return exit_usage;
    };
    if (app.got_subcommand("scenes")) return guarded([&] { return run_scenes(); });
    if (app.got_subcommand(render_cmd)) return guarded([&] { return run_render(render); });
    if (app.got_subcommand(export_cmd)) return guarded([&] { return run_export(exp); });
    if (app.got_subcommand(stress_cmd)) return guarded([&] { return run_stress(stress); });
    if (app.got_subcommand(bench_cmd))
        return guarded([&] { return error_cmd->parsed() ? run_bench_error(error_bench) : run_bench(bench); });

    std::smatch m;
    if (!std::regex_match(view_size, m, std::regex("([0-9]{1,5})x([0-9]{1,5})")) || std::stoi(m[1]) <= 0 || std::stoi(m[2]) <= 0) {
        std::fprintf(stderr, "glint: error: --size: expected WxH with positive integers, such as 1280x720, got '%s'\n",
                     view_size.c_str());
        return exit_usage;
    }
    if (static_cast<long long>(std::stoi(m[1])) * std::stoi(m[2]) > (1ll << 26)) {
        std::fprintf(stderr, "glint: error: --size %s is too large for the viewer (at most 2^26 pixels)\n", view_size.c_str());
        return exit_usage;
    }
    if (view_threads < 0) {
        std::fprintf(stderr, "glint: error: --threads must be a positive integer, got %d\n", view_threads);
        return exit_usage;
    }
    if (exit_after_spp < 0) {
        std::fprintf(stderr, "glint: error: --exit-after-spp must be a positive integer, got %d\n", exit_after_spp);
        return exit_usage;
    }
    if (!screenshot.empty() && exit_after_spp == 0) {
        std::fprintf(stderr, "glint: error: --screenshot needs --exit-after-spp N\n");
        return exit_usage;
    }
    glint::Integrator integrator;
    if (!glint::parse_integrator(view_integrator, &integrator)) {
        std::fprintf(stderr, "glint: error: --integrator: expected books or nee, got '%s'\n", view_integrator.c_str());
        return exit_usage;
    }
    glint::SamplerKind sampler;
    if (!glint::parse_sampler(view_sampler, &sampler)) {
        std::fprintf(stderr, "glint: error: --sampler: expected random or sobol, got '%s'\n", view_sampler.c_str());
        return exit_usage;
    }
#ifdef GLINT_HAVE_VIEWER
    glint::viewer::ViewerOptions options;
    options.integrator = integrator;
    options.sampler = sampler;
    options.scene = view_scene;
    options.width = std::stoi(m[1]);
    options.height = std::stoi(m[2]);
    options.seed = view_seed;
    options.threads = view_threads;
    options.screenshot_dir = screenshot_dir;
    options.exit_after_spp = exit_after_spp;
    options.screenshot = screenshot;
    return guarded([&] { return glint::viewer::run_viewer(options); });
#else
    std::fprintf(stderr, "glint: this build has no viewer (GLFW, ImGui or glad was not found); use `glint render`\n");
    return exit_usage;
#endif
}
