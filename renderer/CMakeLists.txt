# glint_renderer: the GUI-free core. It includes no GL, GLFW or ImGui header.
add_library(glint_renderer STATIC
  accel/bvh.cpp
  accel/wide_bvh.cpp
  camera/camera.cpp
  film/film.cpp
  film/film_compare.cpp
  film/image_io.cpp
  integrator/path_tracer.cpp
  light/lights.cpp
  math/glibc_random.cpp
  math/transform.cpp
  render/bench.cpp
  render/error_bench.cpp
  render/render.cpp
  render/stress.cpp
  render/thread_pool.cpp
  scene/builtin_scenes.cpp
  scene/compiled_scene.cpp
  scene/scene.cpp
  scene/scene_transform.cpp
  sceneio/scene_json.cpp
  sceneio/scene_source.cpp
  texture/image.cpp
  texture/perlin.cpp
  texture/texture.cpp
)
add_library(glint::renderer ALIAS glint_renderer)
target_compile_features(glint_renderer PUBLIC cxx_std_20)
target_include_directories(glint_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(glint_renderer
  PUBLIC glint::glm glint::threads glint::sanitize glint::arch
  PRIVATE glint::stb glint::json glint::tinyexr glint::warnings)

# The Embree backend: one more translation unit, and the define that tells the rest of the code it exists.
if(GLINT_HAVE_EMBREE)
  target_sources(glint_renderer PRIVATE accel/embree_scene.cpp)
  target_link_libraries(glint_renderer PRIVATE glint::embree)
  target_compile_definitions(glint_renderer PUBLIC GLINT_HAVE_EMBREE=1)
endif()
