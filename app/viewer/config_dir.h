#pragma once

#include <string>

namespace glint::viewer {

/// Where the viewer keeps its settings (ImGui's window layout): $XDG_CONFIG_HOME/glint when that is an
/// absolute path, else $HOME/.config/glint (the XDG base directory rules); empty when neither is known.
std::string config_dir(const char* xdg_config_home, const char* home);

/// config_dir() of this process's environment, created (with its parents) if missing; empty, with the reason
/// in `why`, when it cannot be.
std::string ensure_config_dir(std::string* why);

}  // namespace glint::viewer
