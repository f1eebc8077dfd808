// glint: the command line entry point. Parses arguments and hands off to the subcommands in cli.cpp.

#include "cli.h"

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
    using namespace glint::app;
    CLI::App app{"Glint: a progressive CPU path tracer for the scenes of \"Ray Tracing in One Weekend\"", "glint"};
    app.require_subcommand(0, 1);

    app.add_subcommand("scenes", "List the built-in scenes");

    RenderOptions render;
    CLI::App* render_cmd = app.add_subcommand("render", "Render a scene to an image file, without a display");
    render_cmd->add_option("--scene", render.scene, "Built-in scene name or a .json scene file")->required();
    render_cmd->add_option("--out", render.out, "Output image; .png (8-bit, gamma 2) or .pfm (linear float)")->required();
    render_cmd->add_option("--width", render.width, "Image width in pixels (default: the scene's)");
    render_cmd->add_option("--height", render.height, "Image height in pixels (default: from the width and the scene's aspect)");
    render_cmd->add_option("--spp", render.spp, "Samples per pixel (default: the scene's)");
    render_cmd->add_option("--depth", render.depth, "Maximum path segments (default: the scene's)");
    render_cmd->add_option("--seed", render.seed, "Random seed (default 0)");
    render_cmd->add_option("--threads", render.threads, "Render threads (default: all hardware threads)");

    ExportOptions exp;
    CLI::App* export_cmd = app.add_subcommand("export", "Write a scene as a JSON scene file");
    export_cmd->add_option("--scene", exp.scene, "Built-in scene name or a .json scene file")->required();
    export_cmd->add_option("--out", exp.out, "Output .json file")->required();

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

    if (app.got_subcommand("scenes")) return run_scenes();
    if (app.got_subcommand(render_cmd)) return run_render(render);
    if (app.got_subcommand(export_cmd)) return run_export(exp);

    // The interactive viewer lands with its own issue; until then the default renders the cover scene.
    std::fprintf(stderr, "glint: the interactive viewer is coming; rendering 'cover' to glint-cover.png instead\n");
    RenderOptions cover;
    cover.scene = "cover";
    cover.out = "glint-cover.png";
    return run_render(cover);
}
