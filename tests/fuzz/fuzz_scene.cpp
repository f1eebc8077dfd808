// libFuzzer target over the scene path (fuzz_scene_input.h). Built with clang by -DGLINT_FUZZ=ON:
//   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DGLINT_FUZZ=ON && cmake --build build-fuzz --target glint_fuzz_scene
//   build-fuzz/tests/fuzz/glint_fuzz_scene -dict=tests/fuzz/scene.dict -max_total_time=60 NEW_DIR tests/fuzz/corpus

#include "fuzz_scene_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    glint::fuzz::run_scene_input(data, size);
    return 0;
}
