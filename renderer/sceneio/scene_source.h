#pragma once

#include "scene/scene.h"
#include "util/result.h"

#include <string>

namespace glint {

/// The scene a user names: a built-in scene's name, or a JSON scene file (a name ending in .json or
/// containing a '/'). An unknown name is an error that lists the known ones.
Result<Scene> load_scene_source(const std::string& name_or_path);

}  // namespace glint
