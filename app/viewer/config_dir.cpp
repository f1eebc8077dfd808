#include "viewer/config_dir.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace glint::viewer {

std::string config_dir(const char* xdg_config_home, const char* home) {
    if (xdg_config_home && xdg_config_home[0] == '/') return std::string(xdg_config_home) + "/glint";
    if (home && home[0] == '/') return std::string(home) + "/.config/glint";
    return {};
}

std::string ensure_config_dir(std::string* why) {
    std::string dir = config_dir(std::getenv("XDG_CONFIG_HOME"), std::getenv("HOME"));
    if (dir.empty()) {
        if (why) *why = "neither XDG_CONFIG_HOME nor HOME is set";
        return {};
    }
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir)) {
        if (why) *why = dir + ": " + (ec ? ec.message() : "not a folder");
        return {};
    }
    return dir;
}

}  // namespace glint::viewer
