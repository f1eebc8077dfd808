#include "sceneio/scene_source.h"

#include "scene/builtin_scenes.h"
#include "sceneio/scene_json.h"

namespace glint {

Result<Scene> load_scene_source(const std::string& arg) {
    bool json = (arg.size() >= 5 && arg.compare(arg.size() - 5, 5, ".json") == 0) || arg.find('/') != std::string::npos;
    if (json) return load_scene_json(arg);
    if (std::optional<Scene> s = make_builtin_scene(arg)) return std::move(*s);
    std::string known;
    for (const BuiltinScene& b : builtin_scenes()) known += (known.empty() ? "" : ", ") + std::string(b.name);
    return Error{"unknown scene '" + arg + "' (known: " + known + "; or a .json scene file)"};
}

}  // namespace glint
