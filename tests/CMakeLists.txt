# The GoogleTest suite, run by ctest. Each test file is one executable; gtest_discover_tests registers every
# test case with ctest.
include(GoogleTest)

set(glint_test_sources
  test_bvh.cpp
  test_camera.cpp
  test_cli.cpp
  test_film.cpp
  test_geometry.cpp
  test_materials.cpp
  test_math.cpp
  test_render.cpp
  test_scene_json.cpp
  test_scenes.cpp
  test_textures.cpp
)

add_executable(glint_tests ${glint_test_sources})
target_compile_features(glint_tests PRIVATE cxx_std_20)
target_link_libraries(glint_tests PRIVATE glint::renderer glint::stb glint::gtest glint::warnings glint::sanitize)
target_compile_definitions(glint_tests PRIVATE
  GLINT_EXECUTABLE="$<TARGET_FILE:glint>"
  GLINT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(glint_tests glint)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
gtest_discover_tests(glint_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
