# Benchmarks (Google Benchmark): speed is measured here, never in timed unit tests.
add_executable(bench_model bench_model.cpp)
target_link_libraries(bench_model PRIVATE coop::model benchmark::benchmark coop_warnings)

add_executable(bench_ocp bench_ocp.cpp)
target_link_libraries(bench_ocp PRIVATE coop::inproc coop::cpu_variant benchmark::benchmark coop_warnings)
target_compile_definitions(bench_ocp PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_qp bench_qp.cpp)
target_link_libraries(bench_qp PRIVATE coop::control coop::cpu_variant benchmark::benchmark coop_warnings)
target_compile_definitions(bench_qp PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_drivers bench_drivers.cpp)
target_link_libraries(bench_drivers PRIVATE coop::drivers coop::simulated_devices benchmark::benchmark coop_warnings)
