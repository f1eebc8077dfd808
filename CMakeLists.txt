cmake_minimum_required(VERSION 3.25)
project(glint VERSION 0.1.0 LANGUAGES C CXX)

# Release is the default: a plain `cmake -S . -B build` gives an optimised renderer.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GLINT_BUILD_APP "Build the glint executable" ON)
option(GLINT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GLINT_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
set(GLINT_SANITIZE OFF CACHE STRING
  "Sanitizers for Glint's own code: OFF, ON or address (AddressSanitizer and UndefinedBehaviorSanitizer), thread (ThreadSanitizer)")
set_property(CACHE GLINT_SANITIZE PROPERTY STRINGS OFF ON address thread)
option(GLINT_PORTABLE "Build for any x86-64 machine instead of the one building (-march=native)" OFF)
option(GLINT_AVX512 "With -march=native, let the compiler use the machine's AVX-512 (VL: 32 vector registers and mask registers for the 256-bit kernels); OFF for valgrind, which cannot run it" ON)
option(GLINT_EMBREE "Build the Embree backend (--accel embree) when libembree-dev is found" ON)
option(GLINT_FUZZ "Build the libFuzzer target tests/fuzz (clang; everything with ASan, UBSan and coverage)" OFF)
if(GLINT_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GLINT_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()

add_subdirectory(third_party)

# Warnings for Glint's own targets only (third-party headers are SYSTEM includes).
add_library(glint_warnings INTERFACE)
target_compile_options(glint_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wimplicit-fallthrough>)
add_library(glint::warnings ALIAS glint_warnings)

# Sanitizers, applied to Glint's own targets (renderer, app, tests) when GLINT_SANITIZE is set.
# GLINT_SANITIZED tells tests that the sanitizer's shadow memory needs more address space than any ulimit.
add_library(glint_sanitize INTERFACE)
if(GLINT_FUZZ)
  target_compile_options(glint_sanitize INTERFACE
    -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(glint_sanitize INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(glint_sanitize INTERFACE GLINT_SANITIZED=1)
elseif(GLINT_SANITIZE STREQUAL "thread")
  target_compile_options(glint_sanitize INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(glint_sanitize INTERFACE -fsanitize=thread)
  target_compile_definitions(glint_sanitize INTERFACE GLINT_SANITIZED=1 GLINT_TSAN=1)
elseif(GLINT_SANITIZE)
  target_compile_options(glint_sanitize INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(glint_sanitize INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(glint_sanitize INTERFACE GLINT_SANITIZED=1)
endif()
add_library(glint::sanitize ALIAS glint_sanitize)

# The instruction set: by default the building machine's own (AVX2 and FMA where it has them, AVX-512 too),
# so the renderer uses all of it; GLINT_PORTABLE=ON gives binaries that run on any x86-64. The kernels stay
# 256 bits wide (the BVH's 8-wide node test needs no more); AVX-512VL encodes them with 32 vector registers
# instead of 16 and compares into mask registers, which spills less (measured: the Cornell box about 5% faster,
# the same bits). Valgrind 3.19 (Debian 12), whose callgrind instruction counts are our repeatable measure of
# work, cannot decode AVX-512's EVEX instructions: profile a build configured with -DGLINT_AVX512=OFF.
add_library(glint_arch INTERFACE)
# Every float expression rounds as written: no fused multiply-adds that the compiler picks per build. The
# SIMD kernels then compute bit for bit what their scalar references do, and native and portable builds
# render the same image (measured: about 3% more instructions than with contraction). And no errno from the
# maths functions, which nothing reads: std::sqrt is then one instruction, without a test of its argument
# and a call kept for the errno of a negative one (the same values, 0.5-0.7% fewer instructions).
target_compile_options(glint_arch INTERFACE -ffp-contract=off -fno-math-errno)
if(NOT GLINT_PORTABLE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native GLINT_HAVE_MARCH_NATIVE)
  if(GLINT_HAVE_MARCH_NATIVE)
    target_compile_options(glint_arch INTERFACE -march=native -mprefer-vector-width=256)
    if(NOT GLINT_AVX512)
      target_compile_options(glint_arch INTERFACE -mno-avx512f)
    endif()
  endif()
endif()
add_library(glint::arch ALIAS glint_arch)

add_subdirectory(renderer)
if(GLINT_BUILD_APP)
  add_subdirectory(app)
endif()
if(GLINT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(GLINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GLINT_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
