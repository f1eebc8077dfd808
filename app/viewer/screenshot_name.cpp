#include "viewer/screenshot_name.h"

#include <cctype>

namespace glint::viewer {

std::string screenshot_name(const std::string& scene, int spp, const std::string& stamp) {
    std::string safe;
    for (char c : scene) safe += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
    if (safe.empty()) safe = "scene";
    return "glint-" + safe + "-" + std::to_string(spp) + "spp-" + stamp + ".png";
}

}  // namespace glint::viewer
