# coop::core - the model, geometry, scenario files the OCP, the Ipopt adapter, the controllers, run records. No DDS here.
add_library(coop_core STATIC
  src/agent.cpp
  src/ipopt_solver.cpp
  src/ocp_qp.cpp
  src/sqp_solver.cpp
  src/solve_result.cpp
  src/kinematic_problems.cpp
  src/mpc.cpp
  src/recorder.cpp
  src/team_controller.cpp
  src/transcription.cpp
  src/geometry.cpp
  src/model_terms.cpp
  src/scenario.cpp
  src/report.cpp
  src/svg.cpp
  src/terms.cpp
)
add_library(coop::core ALIAS coop_core)
target_include_directories(coop_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(coop_core PUBLIC Eigen3::Eigen spdlog::spdlog PRIVATE yaml-cpp PkgConfig::IPOPT nlohmann_json::nlohmann_json coop_warnings)
