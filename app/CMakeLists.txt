# glint: the command line (and, with the window packages, the viewer). A thin shell over glint::renderer.
add_executable(glint
  main.cpp
  cli.cpp
)
target_compile_features(glint PRIVATE cxx_std_20)
target_link_libraries(glint PRIVATE glint::renderer glint::cli11 glint::warnings glint::sanitize)
set_target_properties(glint PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
