# The libFuzzer target (GLINT_FUZZ=ON, clang only): the renderer and this target are built with
# -fsanitize=fuzzer-no-link,address,undefined (coverage for the fuzzer), the target links libFuzzer's main.
add_executable(glint_fuzz_scene fuzz_scene.cpp fuzz_scene_input.cpp)
target_compile_features(glint_fuzz_scene PRIVATE cxx_std_20)
target_include_directories(glint_fuzz_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_fuzz_scene PRIVATE glint::renderer)
target_link_options(glint_fuzz_scene PRIVATE -fsanitize=fuzzer)
