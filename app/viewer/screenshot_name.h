#pragma once

#include <string>

namespace glint::viewer {

/// The screenshot file name for a scene at a sample count and a local time stamp (YYYYmmdd-HHMMSS):
/// glint-<scene>-<spp>spp-<stamp>.png, with characters other than letters, digits, '-' and '_' replaced.
std::string screenshot_name(const std::string& scene, int spp, const std::string& stamp);

}  // namespace glint::viewer
