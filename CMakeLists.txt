cmake_minimum_required(VERSION 3.25)
project(glint VERSION 0.1.0 LANGUAGES C CXX)

# Release is the default: a plain `cmake -S . -B build` gives an optimised renderer.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GLINT_BUILD_APP "Build the glint executable" ON)
option(GLINT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GLINT_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(GLINT_SANITIZE "Build Glint's own code with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

add_subdirectory(third_party)

# Warnings for Glint's own targets only (third-party headers are SYSTEM includes).
add_library(glint_warnings INTERFACE)
target_compile_options(glint_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wimplicit-fallthrough>)
add_library(glint::warnings ALIAS glint_warnings)

# Sanitizers, applied to Glint's own targets (renderer, app, tests) when GLINT_SANITIZE is on.
add_library(glint_sanitize INTERFACE)
if(GLINT_SANITIZE)
  target_compile_options(glint_sanitize INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(glint_sanitize INTERFACE -fsanitize=address,undefined)
endif()
add_library(glint::sanitize ALIAS glint_sanitize)

add_subdirectory(renderer)
if(GLINT_BUILD_APP)
  add_subdirectory(app)
endif()
if(GLINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GLINT_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
