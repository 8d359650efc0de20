# core/: everything without DDS, one library per module (src/<module> mirrors include/coop/<module>), each
# with only the dependencies it needs (docs/architecture.md has the picture):
#   coop::model     agent/object kinematics and dynamics, geometry            Eigen
#   coop::ocp       the OCP transcription, the Riccati QP, the SQP / RTI      model
#   coop::ipopt     the Ipopt adapter                                         ocp, Ipopt (+ MUMPS)
#   coop::config    validated YAML files: raw checks, problems with key paths  yaml-cpp
#   coop::scenario  scenario files                                            model, ocp (solver names), config
#   coop::policy    plan handoff, command hold (with expiry and watchdog)     model, ocp (result types)
#   coop::control   the kinematic problems, MpcController, DNMPC / CNMPC      ocp, ipopt, scenario, policy
#   coop::run       the run record (summary.json, trajectory.csv)             scenario, policy, nlohmann-json
#   coop::report    figures and report.html (from a run folder)              scenario, nlohmann-json
# coop::base: the header-only vocabulary every module shares (coop/core: Error, names and exit codes, limits,
# checked file writes)
add_library(coop_base INTERFACE)
add_library(coop::base ALIAS coop_base)
target_include_directories(coop_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

function(coop_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(coop_${name} STATIC ${M_SOURCES})
  add_library(coop::${name} ALIAS coop_${name})
  target_include_directories(coop_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(coop_${name} PUBLIC Eigen3::Eigen ${M_PUBLIC} PRIVATE coop_warnings ${M_PRIVATE})
endfunction()

coop_module(model SOURCES src/model/agent.cpp src/model/dynamics.cpp src/model/geometry.cpp src/model/torque_law.cpp)
coop_module(ocp SOURCES src/ocp/solve_result.cpp src/ocp/ocp_solver.cpp src/ocp/transcription.cpp src/ocp/ocp_qp.cpp src/ocp/sqp_solver.cpp src/ocp/symmetric_eigen.cpp
            PUBLIC coop::model)
coop_module(ipopt SOURCES src/ocp/ipopt_solver.cpp PUBLIC coop::ocp PRIVATE PkgConfig::IPOPT)
coop_module(config SOURCES src/config/yaml_file.cpp PUBLIC yaml-cpp)
coop_module(scenario SOURCES src/scenario/scenario.cpp PUBLIC coop::model coop::ocp coop::config)
coop_module(policy SOURCES src/policy/service_watchdog.cpp src/policy/actuator_safety.cpp src/policy/fault_monitor.cpp src/policy/command_hold.cpp src/policy/command_latency.cpp src/policy/object_plan.cpp src/policy/plan_handoff.cpp PUBLIC coop::model coop::ocp)
coop_module(control SOURCES src/control/constraint_terms.cpp src/control/kinematic_problems.cpp src/control/terminal_cost.cpp src/control/follower_rates.cpp src/control/state_estimator.cpp src/control/torque_rows.cpp src/control/mpc.cpp src/control/team_controller.cpp
            PUBLIC coop::ocp coop::ipopt coop::scenario coop::policy)
coop_module(run SOURCES src/run/recorder.cpp src/run/cycle_assembler.cpp PUBLIC coop::scenario coop::policy PRIVATE nlohmann_json::nlohmann_json)
coop_module(report SOURCES src/report/report.cpp src/report/svg.cpp
            PRIVATE coop::scenario nlohmann_json::nlohmann_json)
