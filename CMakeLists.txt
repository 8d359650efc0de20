cmake_minimum_required(VERSION 3.25)
# C is enabled for the idlc-generated DDS type support (docs/toolchain.md: without it the .c is not compiled).
project(coop VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COOP_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(COOP_BUILD_TESTS "Build the tests" ON)
option(COOP_BUILD_BENCH "Build the benchmarks" ON)
option(COOP_WERROR "Treat warnings in our code as errors" OFF)
option(COOP_FUZZ "Build the libFuzzer targets (clang; tests/fuzz/run.sh)" OFF)

# Warnings for our targets only (third-party headers come in as SYSTEM includes).
add_library(coop_warnings INTERFACE)
target_compile_options(coop_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${COOP_WERROR}>:-Werror>)

if(COOP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(COOP_FUZZ)  # every library instrumented for coverage and checked; the fuzz targets link libFuzzer's main
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(CycloneDDS 0.10 REQUIRED CONFIG)

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(drivers)
add_subdirectory(idl)
add_subdirectory(nodes)
add_subdirectory(deploy)

if(COOP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(COOP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(COOP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
