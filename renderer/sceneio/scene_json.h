#pragma once
// Glint's JSON scene files (format described in docs/scene-format.md). Reading validates structure and
// names; compile_scene() validates values.

#include "scene/scene.h"
#include "util/result.h"

#include <cstdint>
#include <string>

namespace glint {

/// The largest scene file load_scene_json() reads (256 MiB).
inline constexpr uint64_t max_scene_file_bytes = uint64_t{1} << 28;

/// Parses a scene file. Errors name the file and either the line and column (malformed JSON) or the JSON
/// path of the offending value (unknown type or reference, missing or mistyped field). Relative image paths
/// are resolved against the file's folder.
Result<Scene> load_scene_json(const std::string& path);

/// Parses scene text; `source` names it in messages and `base_dir` resolves relative image paths.
Result<Scene> parse_scene_json(const std::string& text, const std::string& source, const std::string& base_dir = "");

/// The scene as JSON text that parse_scene_json() reads back to an equal scene.
std::string scene_to_json(const Scene& scene);

/// Writes scene_to_json() to `path` atomically.
Status save_scene_json(const Scene& scene, const std::string& path);

}  // namespace glint
