// The fuzzer's seed corpus (every built-in scene's export) and every input it ever crashed on
// (tests/fuzz/regressions/), replayed through the fuzz target's path in the normal suite, where ASan and
// UBSan see them too.

#include "fuzz/fuzz_scene_input.h"
#include "sceneio/scene_json.h"
#include "test_util.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace glint {
namespace {

std::vector<std::filesystem::path> files_in(const std::string& dir) {
    std::vector<std::filesystem::path> out;
    if (std::filesystem::exists(dir))
        for (const auto& e : std::filesystem::directory_iterator(dir))
            if (e.is_regular_file()) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

TEST(Fuzz, TheSeedCorpusIsEveryBuiltinSceneAndRunsThroughTheWholePath) {
    std::vector<std::filesystem::path> corpus = files_in(std::string(GLINT_SOURCE_DIR) + "/tests/fuzz/corpus");
    ASSERT_GE(corpus.size(), 12u);
    for (const auto& p : corpus) {
        std::string text = slurp(p);
        // A seed that the parser refused would teach the fuzzer nothing about the compile and render steps.
        Result<Scene> scene = parse_scene_json(text, p.string(), "");
        ASSERT_TRUE(scene.ok()) << scene.error();
        EXPECT_TRUE(compile_scene(*scene).ok()) << p;
        fuzz::run_scene_input(reinterpret_cast<const uint8_t*>(text.data()), text.size());
    }
}

TEST(Fuzz, EveryInputThatOnceCrashedRunsCleanly) {
    for (const auto& p : files_in(std::string(GLINT_SOURCE_DIR) + "/tests/fuzz/regressions")) {
        if (p.filename() == "README.md") continue;
        std::string text = slurp(p);
        SCOPED_TRACE(p.string());
        fuzz::run_scene_input(reinterpret_cast<const uint8_t*>(text.data()), text.size());
    }
}

}  // namespace
}  // namespace glint
