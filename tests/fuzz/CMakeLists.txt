# libFuzzer targets (tests/fuzz/run.sh builds them with clang: -DCOOP_FUZZ=ON, every library instrumented
# with fuzzer-no-link + ASan + UBSan). One binary per input format; none is in ctest: run.sh runs each for a
# bounded time on its corpus (corpus/<target>/), and every crash found becomes a regression test.
foreach(target scenario robot_config sample_checker drivers)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${target} PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_link_libraries(fuzz_scenario PRIVATE coop::scenario)
target_link_libraries(fuzz_robot_config PRIVATE coop::robot_config)
target_link_libraries(fuzz_sample_checker PRIVATE coop_dds)
target_link_libraries(fuzz_drivers PRIVATE coop::drivers)
