cmake_minimum_required(VERSION 3.25)
# C is enabled because idlc emits C sources for the DDS topic types.
project(flotilla VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLOTILLA_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(FLOTILLA_WERROR "Warnings are errors in flotilla's own code (on in the presets and CI)" OFF)
option(FLOTILLA_BUILD_BENCH "Build the benchmarks in tests/bench" ON)
# Every library instrumented for libFuzzer (clang only, with the
# sanitizers), so that the targets in tests/fuzz are fuzzers; with
# FLOTILLA_SANITIZE too (the asan preset) the tests build beside them, alone
# only the fuzz targets.
option(FLOTILLA_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
option(FLOTILLA_PYTHON "Build the Python module (python/: import flotilla)" ON)
if(FLOTILLA_PYTHON)
  # The module is a shared object over the static libraries.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FlotillaWarnings)

if(FLOTILLA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FLOTILLA_FUZZ needs clang (libFuzzer): use the preset, cmake --preset asan")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(FLOTILLA_SANITIZE OR FLOTILLA_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# A program loads only the shared libraries it uses: every robot is its own
# process, and a flotilla-agent that also mapped and relocated civetweb,
# Bullet and zstd (through the static libraries' link interfaces) spent
# that at every start, 250 times for 250 robots.
add_link_options(LINKER:--as-needed)

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL REQUIRED)

# Dependencies point one way: synth <- agent <- world <- monitor/deploy.
add_subdirectory(idl)
add_subdirectory(synth)
add_subdirectory(agent)
add_subdirectory(world)
add_subdirectory(monitor)
add_subdirectory(deploy)
if(FLOTILLA_PYTHON AND NOT FLOTILLA_FUZZ)
  add_subdirectory(python)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
