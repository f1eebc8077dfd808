# The GoogleTest suite, run by ctest. Each test file is one executable; gtest_discover_tests registers every
# test case with ctest.
include(GoogleTest)

set(glint_test_sources
  test_bvh.cpp
  test_camera.cpp
  test_cli.cpp
  test_film.cpp
  test_fuzz_regressions.cpp
  fuzz/fuzz_scene_input.cpp
  test_geometry.cpp
  test_lights.cpp
  test_materials.cpp
  test_math.cpp
  test_render.cpp
  test_robustness.cpp
  test_scene_json.cpp
  test_scenes.cpp
  test_stress.cpp
  test_textures.cpp
  test_viewer_core.cpp
)

if(GLINT_HAVE_EMBREE)
  list(APPEND glint_test_sources test_embree.cpp)
endif()

add_executable(glint_tests ${glint_test_sources})
target_compile_features(glint_tests PRIVATE cxx_std_20)
target_include_directories(glint_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_tests PRIVATE glint::renderer glint::viewer_core glint::stb glint::gtest glint::warnings glint::sanitize)
target_compile_definitions(glint_tests PRIVATE
  GLINT_EXECUTABLE="$<TARGET_FILE:glint>"
  GLINT_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(glint_tests glint)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
gtest_discover_tests(glint_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The viewer against the headless renderer, in a real window under Xvfb.
if(GLINT_HAVE_VIEWER_DEPS)
  find_program(GLINT_XVFB Xvfb REQUIRED)
  foreach(scene cover cornell-smoke)
    add_test(NAME Viewer.MatchesRender.${scene}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_matches_render.sh $<TARGET_FILE:glint> ${CMAKE_CURRENT_BINARY_DIR}/tmp ${scene})
    # Mesa's and X's own allocations are not ours to leak-check; everything else stays under the sanitizers.
    # One at a time: two software-GL viewers at once would each get half the CPU they are timed with.
    set_tests_properties(Viewer.MatchesRender.${scene} PROPERTIES TIMEOUT 300 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
                         RESOURCE_LOCK xvfb)
  endforeach()
  # The two scripts below drive the viewer's panel step by step (tests/drive_viewer.sh) and compare its
  # image bit for bit: a sanitizer build, 16 (ASan) to 33 (TSan) times slower, renders 4 samples per
  # pixel, which tell as much about bit-exactness as 32 or 48.
  if(GLINT_SANITIZE)
    set(viewer_edit_spp_saves 4)
    set(viewer_edit_spp_undo 4)
  else()
    set(viewer_edit_spp_saves 32)
    set(viewer_edit_spp_undo 48)
  endif()
  # A material edited in the real viewer with xdotool, saved with Ctrl+S: glint render of the file gives
  # the viewer's image.
  add_test(NAME Viewer.SavesEditsThatRenderTheSame
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_saves_edits.sh $<TARGET_FILE:glint> ${CMAKE_CURRENT_BINARY_DIR}/tmp
                   ${viewer_edit_spp_saves})
  set_tests_properties(Viewer.SavesEditsThatRenderTheSame PROPERTIES TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
                       RESOURCE_LOCK xvfb)
  # Open a broken file, edit a material, undo: the viewer's image is the unedited scene's, bit for bit, and
  # nothing is written into its working folder.
  add_test(NAME Viewer.UndoRestoresTheExactImage
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer_undo.sh $<TARGET_FILE:glint> ${CMAKE_CURRENT_BINARY_DIR}/tmp
                   ${viewer_edit_spp_undo})
  set_tests_properties(Viewer.UndoRestoresTheExactImage PROPERTIES TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
                       RESOURCE_LOCK xvfb)
endif()
