# Benchmarks (Google Benchmark): speed is measured here, never in timed unit tests.
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE coop::core benchmark::benchmark coop_warnings)
