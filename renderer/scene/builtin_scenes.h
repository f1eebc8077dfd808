#pragma once
// Every scene the books render, built as their code defines it (../shared/book/SCENES.md), with each book's
// image settings as the scene's defaults. Floors are infinite planes, never huge spheres.

#include "scene/scene.h"

#include <optional>
#include <span>
#include <string_view>

namespace glint {

struct BuiltinScene {
    std::string_view name;
    std::string_view description;
    Scene (*make)();
};

/// All built-in scenes, in the books' order.
std::span<const BuiltinScene> builtin_scenes();

/// The named built-in scene, or nothing.
std::optional<Scene> make_builtin_scene(std::string_view name);

/// Where the earth texture comes from: Debian's xplanet-images equirectangular map.
inline constexpr const char* earth_texture_path = "/usr/share/xplanet/images/earth.jpg";

}  // namespace glint
