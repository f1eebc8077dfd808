# glint: the command line and the viewer. A thin shell over glint::renderer: it computes no radiance.

# The viewer's logic that needs no window (camera controller, render worker, names): tested without a display.
add_library(glint_viewer_core STATIC
  viewer/camera_controller.cpp
  viewer/config_dir.cpp
  viewer/file_writer.cpp
  viewer/render_worker.cpp
  viewer/screenshot_name.cpp
)
add_library(glint::viewer_core ALIAS glint_viewer_core)
target_compile_features(glint_viewer_core PUBLIC cxx_std_20)
target_include_directories(glint_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_viewer_core PUBLIC glint::renderer PRIVATE glint::warnings glint::sanitize)

add_executable(glint
  main.cpp
  cli.cpp
)
target_compile_features(glint PRIVATE cxx_std_20)
target_link_libraries(glint PRIVATE glint::renderer glint::cli11 glint::warnings glint::sanitize)
set_target_properties(glint PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `glint bench error --plot` runs scripts/plot_error.py from the source tree.
target_compile_definitions(glint PRIVATE GLINT_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts" GLINT_VERSION="${PROJECT_VERSION}")

if(GLINT_HAVE_VIEWER_DEPS)
  target_sources(glint PRIVATE viewer/viewer.cpp)
  target_link_libraries(glint PRIVATE glint::viewer_core glint::glad glint::imgui glint::glfw)
  target_compile_definitions(glint PRIVATE GLINT_HAVE_VIEWER=1)
  target_include_directories(glint PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()
