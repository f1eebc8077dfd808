#include "fuzz_scene_input.h"

#include "render/render.h"
#include "sceneio/scene_json.h"

#include <algorithm>
#include <string>

namespace glint::fuzz {

void run_scene_input(const uint8_t* data, size_t size) {
    std::string text(reinterpret_cast<const char*>(data), size);
    // Relative image paths resolve against a folder that does not exist: textures become magenta stand-ins.
    Result<Scene> scene = parse_scene_json(text, "fuzz.json", "/nonexistent-fuzz-dir");
    if (!scene) return;
    // Limits small enough that every accepted input compiles and renders in milliseconds.
    CompileOptions options;
    options.limits.max_instances = 4096;
    options.limits.max_primitives = 20000;
    options.limits.max_planes = 64;
    options.limits.max_texture_pixels = 1 << 20;
    Result<CompiledScene> compiled = compile_scene(*scene, options);
    if (!compiled) return;
    RenderSettings settings;
    settings.width = 8;
    settings.height = 6;
    settings.max_depth = std::clamp(scene->defaults.max_depth, 1, 8);
    ThreadPool pool(1);
    Camera camera = make_camera(scene->camera, settings.width, settings.height, compiled->render_origin);
    for (Integrator integrator : {Integrator::books, Integrator::nee}) {
        settings.integrator = integrator;
        RenderState state = make_render_state(settings);
        render_pass(pool, *compiled, camera, settings, state, 1);
        (void)resolve_display(state);
    }
}

}  // namespace glint::fuzz
