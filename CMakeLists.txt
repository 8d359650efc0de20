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

# CPU variants (docs/deploy.md): the programs that solve or integrate (coop, coop-sim, coop-agent, coop-cnmpc; the
# package installs these) and the solver's benchmarks built once more for each CPU level named here, by a build of
# this tree of its own (every library the programs link compiled for that CPU: Eigen's layouts and allocations
# differ by CPU level, so no object of one build may meet one of another) into <build>/libexec/coop/<variant>/,
# installed in libexec/coop/<variant>/. A baseline program re-executes its variant at start when the CPU runs it
# (coop::service::exec_cpu_variant).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$" AND NOT CMAKE_CROSSCOMPILING AND NOT COOP_SANITIZE AND NOT COOP_FUZZ
   AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(coop_default_cpu_variants x86-64-v3)
else()
  set(coop_default_cpu_variants "")
endif()
set(COOP_CPU_VARIANTS "${coop_default_cpu_variants}" CACHE STRING
    "CPU levels (GCC -march names, oldest first) the solver programs are built for besides the baseline")
set(COOP_CPU_VARIANT "" CACHE STRING "this build is the variant for that CPU level (set by the baseline build)")
if(COOP_CPU_VARIANT)
  add_compile_options(-march=${COOP_CPU_VARIANT})
  set(COOP_CPU_VARIANTS "")
endif()
set(coop_variant_installed_programs coop coop-sim coop-agent coop-cnmpc)  # deploy/ installs their variants
set(coop_variant_programs ${coop_variant_installed_programs})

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
  list(APPEND coop_variant_programs bench_ocp bench_qp)
endif()

include(ExternalProject)
foreach(variant ${COOP_CPU_VARIANTS})
  string(MAKE_C_IDENTIFIER ${variant} id)
  set(out ${CMAKE_BINARY_DIR}/libexec/coop/${variant})
  set(copies "")
  foreach(program ${coop_variant_programs})
    if(program MATCHES "^bench_")
      list(APPEND copies COMMAND ${CMAKE_COMMAND} -E copy_if_different <BINARY_DIR>/bench/${program} ${out}/)
    else()
      list(APPEND copies COMMAND ${CMAKE_COMMAND} -E copy_if_different <BINARY_DIR>/bin/${program} ${out}/)
    endif()
  endforeach()
  if(CMAKE_GENERATOR MATCHES "Makefiles")
    set(build "$(MAKE)" ${coop_variant_programs})  # the outer make's jobs
  else()
    set(build ${CMAKE_COMMAND} --build <BINARY_DIR> --target ${coop_variant_programs})
  endif()
  ExternalProject_Add(coop_variant_${id}
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${CMAKE_BINARY_DIR}/variants/${variant}
    CMAKE_ARGS -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
               -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DCOOP_CPU_VARIANT=${variant} -DCOOP_BUILD_TESTS=OFF
               -DCOOP_BUILD_BENCH=${COOP_BUILD_BENCH} -DCOOP_WERROR=${COOP_WERROR}
    BUILD_COMMAND ${build}
    INSTALL_COMMAND ${CMAKE_COMMAND} -E make_directory ${out} ${copies}
    BUILD_ALWAYS ON  # the sub-build decides what is out of date
    USES_TERMINAL_BUILD ON)
  foreach(program ${coop_variant_programs})
    add_dependencies(${program} coop_variant_${id})  # building a program builds what it re-executes
  endforeach()
endforeach()
