#pragma once
// The interactive viewer: a GLFW window showing the render worker's newest frame as a texture, with ImGui
// panels that edit the scene description, the camera and the render settings.

#include "integrator/path_tracer.h"

#include <optional>
#include <string>

namespace glint::viewer {

struct ViewerOptions {
    std::string scene = "cover";  ///< built-in scene name or .json file
    int width = 1280, height = 720;  ///< render and window size
    uint64_t seed = 0;
    int threads = 0;  ///< 0: all hardware threads
    std::string screenshot_dir = ".";
    int exit_after_spp = 0;  ///< > 0: render to this many samples per pixel, then exit
    std::string screenshot;  ///< with exit_after_spp: write the final image here (.png or .pfm)
    Integrator integrator = Integrator::nee;
    SamplerKind sampler = SamplerKind::random;
};

/// Runs the viewer until its window closes; returns the process exit status (2 when there is no display).
int run_viewer(const ViewerOptions& options);

}  // namespace glint::viewer
