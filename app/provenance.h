#pragma once
// How an image or a saved scene was made, as PNG text chunks and as a scene file's "generator": the same
// words from `glint render` and from the viewer, so that the two write the same bytes for the same render.

#include "film/image_io.h"
#include "render/render.h"

#include <string>

namespace glint::app {

inline PngText image_provenance(const std::string& scene, const RenderSettings& s, int spp, bool edited = false) {
    PngText t = {{"Software", std::string("glint ") + GLINT_VERSION},
                 {"glint:scene", scene},
                 {"glint:size", std::to_string(s.width) + "x" + std::to_string(s.height)},
                 {"glint:spp", std::to_string(spp)},
                 {"glint:seed", std::to_string(s.seed)},
                 {"glint:depth", std::to_string(s.max_depth)},
                 {"glint:integrator", integrator_names[static_cast<int>(s.integrator)]},
                 {"glint:sampler", sampler_names[static_cast<int>(s.sampler)]}};
    if (s.noise_threshold > 0.0f) t.push_back({"glint:noise-threshold", std::to_string(s.noise_threshold)});
    if (edited) t.push_back({"glint:edited", "in the viewer"});
    return t;
}

}  // namespace glint::app
