#pragma once
// The headless command line: `glint scenes`, `glint render`, `glint export`. Each returns the process exit
// status: 0 on success, 2 on bad input (one clear line on stderr), 1 on a failure while working.

#include <cstdint>
#include <optional>
#include <string>

namespace glint::app {

inline constexpr int exit_ok = 0;
inline constexpr int exit_failure = 1;
inline constexpr int exit_usage = 2;

struct RenderOptions {
    std::string scene;
    std::string out;
    std::optional<int> width, height, spp, depth, threads;
    uint64_t seed = 0;
};

struct ExportOptions {
    std::string scene;
    std::string out;
};

int run_scenes();
int run_render(const RenderOptions& options);
int run_export(const ExportOptions& options);

}  // namespace glint::app
