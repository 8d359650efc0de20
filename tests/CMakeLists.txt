# Unit tests of core/ (and later sim/, drivers/) and the command's behaviour on bad input.
add_executable(coop_unit_tests
  unit/test_agent.cpp
  unit/test_dynamics.cpp
  unit/test_geometry.cpp
  unit/test_ocp.cpp
  unit/test_qp.cpp
  unit/test_sqp.cpp
  unit/test_scenario.cpp
  unit/test_state_estimator.cpp
  unit/test_follower_rates.cpp
  unit/test_terms.cpp
  unit/test_command_hold.cpp
  unit/test_command_latency.cpp
  unit/test_actuator_safety.cpp
  unit/test_plan_handoff.cpp
  unit/test_cycle_assembler.cpp
  unit/test_service_watchdog.cpp
  unit/terms.cpp
  unit/model_terms.cpp
)
target_link_libraries(coop_unit_tests PRIVATE coop::control coop::run GTest::gtest_main coop_warnings)
target_compile_definitions(coop_unit_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(coop_unit_tests PROPERTIES LABELS unit)

# The service manager's protocol (nodes/service), against sockets of the test's own.
add_executable(coop_service_tests unit/test_systemd_notify.cpp unit/test_cpu_variant.cpp)
target_link_libraries(coop_service_tests PRIVATE coop::service coop::cpu_variant spdlog::spdlog GTest::gtest_main coop_warnings)
gtest_discover_tests(coop_service_tests PROPERTIES LABELS unit)

add_executable(coop_cli_tests cli/test_validate.cpp cli/test_run.cpp cli/test_report.cpp cli/test_limits.cpp cli/test_cpu_variant.cpp)
target_link_libraries(coop_cli_tests PRIVATE coop::report coop::cpu_variant GTest::gtest_main nlohmann_json::nlohmann_json coop_warnings)
target_compile_definitions(coop_cli_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  COOP_BINARY="$<TARGET_FILE:coop>")
add_dependencies(coop_cli_tests coop)
gtest_discover_tests(coop_cli_tests PROPERTIES LABELS cli)

# Closed-loop runs of the controllers in one process (seconds each).
add_executable(coop_loop_tests loop/test_closed_loop.cpp loop/test_nominal_runs.cpp loop/test_plant.cpp loop/test_dynamic_plant.cpp loop/test_dynamic_loop.cpp)
target_link_libraries(coop_loop_tests PRIVATE coop::inproc GTest::gtest_main coop_warnings)
target_compile_definitions(coop_loop_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coop_loop_tests PROPERTIES LABELS loop DISCOVERY_TIMEOUT 30)

# The drivers' codecs (golden packets; no device, no I/O)
add_executable(coop_driver_tests unit/test_drivers.cpp unit/test_robot_config.cpp)
target_link_libraries(coop_driver_tests PRIVATE coop::drivers coop::robot_config coop::simulated_devices GTest::gtest_main coop_warnings)
target_compile_definitions(coop_driver_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coop_driver_tests PROPERTIES LABELS unit)

# The DDS system end to end: participants as processes, each test on its own domain id.
add_executable(coop_dds_tests dds/test_dds_runs.cpp)
target_link_libraries(coop_dds_tests PRIVATE coop::report coop_dds GTest::gtest_main nlohmann_json::nlohmann_json coop_warnings)
target_compile_definitions(coop_dds_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COOP_BINARY="$<TARGET_FILE:coop>")
add_dependencies(coop_dds_tests coop)
gtest_discover_tests(coop_dds_tests TEST_FILTER "-*RealTime*:*WithoutCoop*" PROPERTIES LABELS dds TIMEOUT 300)
# the wall-clock tests run alone: they measure timing (the real-time clock, a lost peer noticed within its lease),
# and a test beside them on 2 cores would be what they measure. The dynamic real-time run is control on the wall
# clock: under the sanitizers the closed chain's integration alone takes longer than a period (cycles of 145 ms
# against 100 ms: every cycle a deadline miss, the robots braking), so that build checks its memory in the
# lock-step dynamic runs
if(COOP_SANITIZE)
  set(realtime_dds_tests "*RealTime*:*WithoutCoop*:-*DynamicCnmpcOnTheRealTime*")
else()
  set(realtime_dds_tests "*RealTime*:*WithoutCoop*")
endif()
gtest_discover_tests(coop_dds_tests TEST_FILTER "${realtime_dds_tests}" PROPERTIES LABELS dds TIMEOUT 300 RUN_SERIAL TRUE)
# The experiment through the simulated devices (actuators, mocap, ptys, a QTM server); the real-time ones alone
add_executable(coop_device_tests dds/test_device_runs.cpp)
target_link_libraries(coop_device_tests PRIVATE coop::report GTest::gtest_main nlohmann_json::nlohmann_json coop_warnings)
target_compile_definitions(coop_device_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COOP_BINARY="$<TARGET_FILE:coop>")
add_dependencies(coop_device_tests coop)
# under the sanitizers the lock-step runs through the devices run alone too: eight processes of the slower
# build beside another test on 2 cores once let two status writers' 0.2 s leases lapse at once (a 2 s run of
# 6.3.1 stopped as a lost participant, seen in CI); the plain build runs them beside the others
if(COOP_SANITIZE)
  set(device_tests_alone TRUE)
else()
  set(device_tests_alone FALSE)
endif()
gtest_discover_tests(coop_device_tests TEST_FILTER "-*RealTime*" PROPERTIES LABELS devices TIMEOUT 300 RUN_SERIAL ${device_tests_alone})
# the real-time convergence runs measure control on the wall clock: the sanitizers' build solves ~20x slower
# (6.3.1 CNMPC: 6.3 ms median, 129 ms max per solve against a 0.1 s period, 6 processes on 2 cores) and would
# measure that; its memory checks of the same code are the lock-step runs and the real-time fault runs
if(COOP_SANITIZE)
  set(realtime_device_tests "*RealTime*:-*RealTimeExperiment*")
else()
  set(realtime_device_tests "*RealTime*")
endif()
gtest_discover_tests(coop_device_tests TEST_FILTER "${realtime_device_tests}" PROPERTIES LABELS devices TIMEOUT 300 RUN_SERIAL TRUE)
add_executable(coop_actuator_tests dds/test_actuator_process.cpp)
target_link_libraries(coop_actuator_tests PRIVATE coop_dds coop::simulated_devices GTest::gtest_main coop_warnings)
target_compile_definitions(coop_actuator_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COOP_BINARY="$<TARGET_FILE:coop>")
add_dependencies(coop_actuator_tests coop)
gtest_discover_tests(coop_actuator_tests PROPERTIES LABELS devices TIMEOUT 120 RUN_SERIAL TRUE)
add_executable(coop_dds_layer_tests dds/test_dds_layer.cpp)
target_link_libraries(coop_dds_layer_tests PRIVATE coop_dds GTest::gtest_main coop_warnings)
target_compile_definitions(coop_dds_layer_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coop_dds_layer_tests PROPERTIES LABELS dds TIMEOUT 60)
# SampleChecker rule by rule (no traffic: samples built in memory)
add_executable(coop_sample_checker_tests dds/test_sample_checker.cpp)
target_link_libraries(coop_sample_checker_tests PRIVATE coop_dds GTest::gtest_main coop_warnings)
target_compile_definitions(coop_sample_checker_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coop_sample_checker_tests PROPERTIES LABELS unit)
add_executable(coop_garbage_publisher dds/garbage_publisher.cpp)
target_link_libraries(coop_garbage_publisher PRIVATE coop_dds coop_warnings)
add_executable(coop_intruder dds/intruder.cpp)
target_link_libraries(coop_intruder PRIVATE coop_dds coop_warnings)
target_compile_definitions(coop_dds_tests PRIVATE COOP_GARBAGE="$<TARGET_FILE:coop_garbage_publisher>"
                           COOP_INTRUDER="$<TARGET_FILE:coop_intruder>")
add_dependencies(coop_dds_tests coop_garbage_publisher coop_intruder)

# The real-time solvers' steps allocate nothing: a binary of its own, as it replaces operator new to count.
add_executable(coop_alloc_tests alloc/test_no_allocation.cpp)
target_link_libraries(coop_alloc_tests PRIVATE coop::control GTest::gtest_main coop_warnings)
target_compile_definitions(coop_alloc_tests PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(coop_alloc_tests PROPERTIES LABELS unit)

# What each participant binary links (its ELF NEEDED entries): the simulated plant plans nothing, so it
# carries no Ipopt, MUMPS or BLAS; the controllers do (the check's positive control).
set(solver_libs "libipopt|mumps|blas|lapack")
add_test(NAME LinkDependencies.TheSimulatedPlantLinksNoSolver
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link/check_needed.sh $<TARGET_FILE:coop-sim> --forbid "${solver_libs}"
                 --require "libddsc|libsundials_cvode|libyaml-cpp")
add_test(NAME LinkDependencies.TheControllersLinkTheSolverAndNoPlant
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link/check_needed.sh $<TARGET_FILE:coop-agent> --require "libipopt|libddsc"
                 --forbid "libsundials")
add_test(NAME LinkDependencies.TheCentralizedControllerLinksTheSolverAndNoPlant
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link/check_needed.sh $<TARGET_FILE:coop-cnmpc> --require "libipopt|libddsc"
                 --forbid "libsundials")
# what runs on a robot: the drivers and DDS, no solver, no plant, and none of the simulated devices' code
foreach(node actuator mocap)
  add_test(NAME LinkDependencies.TheRobotSide_${node}_LinksNoSolverAndNoSimulatedDevice
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link/check_needed.sh $<TARGET_FILE:coop-${node}> --require "libddsc"
                   --forbid "${solver_libs}|libsundials" --forbid-symbols "SimArbotix|SimBaseBoard|SimQtmServer|SimulatedSerialDevice|SimulatedRobot")
  set_tests_properties(LinkDependencies.TheRobotSide_${node}_LinksNoSolverAndNoSimulatedDevice PROPERTIES LABELS unit)
endforeach()
# the ROS 2 mirror: DDS only (it plans nothing, simulates nothing, drives nothing)
add_test(NAME LinkDependencies.TheRosTwoMirrorLinksDdsOnly
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/link/check_needed.sh $<TARGET_FILE:coop-ros2-mirror> --require "libddsc"
                 --forbid "${solver_libs}|libsundials" --forbid-symbols "ArmDriver|BaseDriver|QtmClient|SimulatedRobot")
set_tests_properties(LinkDependencies.TheRosTwoMirrorLinksDdsOnly PROPERTIES LABELS unit)
set_tests_properties(LinkDependencies.TheSimulatedPlantLinksNoSolver LinkDependencies.TheControllersLinkTheSolverAndNoPlant
                     LinkDependencies.TheCentralizedControllerLinksTheSolverAndNoPlant PROPERTIES LABELS unit)

# everything `ctest -L unit` runs, as one target (the arm64 cross-build builds it and the packaged programs only)
add_custom_target(unit_tests DEPENDS coop_unit_tests coop_service_tests coop_driver_tests coop_sample_checker_tests
                  coop_alloc_tests coop-sim coop-agent coop-cnmpc coop-actuator coop-mocap coop-ros2-mirror)

# The deployment (tests/deploy/deploy_test.sh, docs/deploy.md): the .deb installed by apt into a fresh Debian 12
# root, its units linted there, the root booted with systemd as PID 1 in podman. Root, podman and debootstrap
# needed (skipped otherwise: exit 77). Off for the sanitizer build (the same units, a slower package).
option(COOP_DEPLOY_TESTS "Run the package, unit-lint and boot tests" ON)
if(COOP_DEPLOY_TESTS)
  set(deploy_test ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_test.sh)
  add_test(NAME Deploy.ThePackageInstallsWithAptIntoAFreshDebianRoot COMMAND ${deploy_test} image ${CMAKE_BINARY_DIR})
  add_test(NAME Deploy.EveryUnitPassesSystemdAnalyzeVerifyWithoutAWord COMMAND ${deploy_test} lint ${CMAKE_BINARY_DIR})
  add_test(NAME Deploy.BootedWithSystemdTheMissionRunsAndAKilledOrFrozenAgentIsRestarted COMMAND ${deploy_test} boot ${CMAKE_BINARY_DIR})
  set_tests_properties(Deploy.ThePackageInstallsWithAptIntoAFreshDebianRoot PROPERTIES FIXTURES_SETUP deploy_image TIMEOUT 900)
  set_tests_properties(Deploy.EveryUnitPassesSystemdAnalyzeVerifyWithoutAWord PROPERTIES FIXTURES_REQUIRED deploy_image TIMEOUT 60)
  set_tests_properties(Deploy.BootedWithSystemdTheMissionRunsAndAKilledOrFrozenAgentIsRestarted PROPERTIES
                       FIXTURES_REQUIRED deploy_image TIMEOUT 300 RUN_SERIAL TRUE)
  set_tests_properties(Deploy.ThePackageInstallsWithAptIntoAFreshDebianRoot Deploy.EveryUnitPassesSystemdAnalyzeVerifyWithoutAWord
                       Deploy.BootedWithSystemdTheMissionRunsAndAKilledOrFrozenAgentIsRestarted PROPERTIES LABELS deploy SKIP_RETURN_CODE 77)
endif()

# Several hosts: each participant in its own network namespace on a bridge (tests/deploy/netns_test.sh,
# docs/deploy.md). Root and iproute2 needed (skipped otherwise: exit 77).
add_executable(coop_link_emulator deploy/link_emulator.cpp)
target_link_libraries(coop_link_emulator PRIVATE coop_warnings)
set(netns_test ${CMAKE_CURRENT_SOURCE_DIR}/deploy/netns_test.sh)
add_test(NAME Netns.TheThesisDnmpcAcrossThreeHostsOnALanEqualsTheRunInOneProcess COMMAND ${netns_test} lan ${CMAKE_BINARY_DIR})
add_test(NAME Netns.TheWifiProfileDiscoversByUnicastWhereMulticastIsDropped COMMAND ${netns_test} wifi ${CMAKE_BINARY_DIR})
add_test(NAME Netns.ARobotsLinkCutStopsTheTeamWithinThreePeriodsAndTheNextMissionRuns COMMAND ${netns_test} linkcut ${CMAKE_BINARY_DIR})
# the partition's team is the 3-robot DNMPC on the real-time clock: under the sanitizers its chain of three
# solves no longer fits the period (solve median 2.4-3.7 ms, max 55-60 ms), and a follower's time-limited solve
# stopped the team before the split (measured); the sanitizers' build checks the lost-peer path in linkcut
if(NOT COOP_SANITIZE)
  add_test(NAME Netns.APartitionStopsBothHalvesOfTheTeamWithinThreePeriods COMMAND ${netns_test} partition ${CMAKE_BINARY_DIR})
  set_tests_properties(Netns.APartitionStopsBothHalvesOfTheTeamWithinThreePeriods
                       PROPERTIES LABELS netns SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
# the delay budget of the product's build: under the sanitizers each solve is 3-5x slower and the chain over
# the slow link no longer fits the period (measured: cycle median 147 ms), so not there
if(NOT COOP_SANITIZE)
  add_test(NAME Netns.TheRealTimeTeamHoldsOverALinkWith10msDelayAnd2PercentLoss
           COMMAND ${netns_test} impaired ${CMAKE_BINARY_DIR} 0.01 0.02 clean)
  add_test(NAME Netns.OverALinkSlowerThanThePeriodTheTeamStopsNamingTheFollowerLeftBehind
           COMMAND ${netns_test} impaired ${CMAKE_BINARY_DIR} 0.05 0 stops)
  set_tests_properties(Netns.TheRealTimeTeamHoldsOverALinkWith10msDelayAnd2PercentLoss
                       Netns.OverALinkSlowerThanThePeriodTheTeamStopsNamingTheFollowerLeftBehind PROPERTIES
                       LABELS netns SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
set_tests_properties(Netns.TheThesisDnmpcAcrossThreeHostsOnALanEqualsTheRunInOneProcess
                     Netns.TheWifiProfileDiscoversByUnicastWhereMulticastIsDropped
                     Netns.ARobotsLinkCutStopsTheTeamWithinThreePeriodsAndTheNextMissionRuns
                     PROPERTIES LABELS netns SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

# DDS Security on every participant (tests/deploy/security_test.sh, deploy/security/): each case in a network
# namespace of its own. Root, openssl, python3 (skipped otherwise). Not in the sanitizer build: the lost-peer
# case bounds the stop in time, and the plugins' code is Cyclone's, not ours.
if(NOT COOP_SANITIZE)
foreach(case run intruders lost-peer)
  if(case STREQUAL "run")
    set(name Security.TheSecureRunIsThePlainRunAndItsPayloadIsEncrypted)
  elseif(case STREQUAL "intruders")
    set(name Security.NoIntruderReachesTheTeamAndEachRefusalIsNamed)
  else()
    set(name Security.AKilledAgentStillStopsTheSecureTeam)
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/security_test.sh ${CMAKE_BINARY_DIR} ${case})
  set_tests_properties(${name} PROPERTIES LABELS security SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
endif()

# The compose deployment across containers (tests/deploy/compose_test.sh, deploy/compose/). Root, podman,
# podman-compose, debootstrap (skipped otherwise).
if(COOP_DEPLOY_TESTS)
  add_test(NAME Compose.TheThesisAndTheLabsExperimentThroughDevicesConvergeAcrossContainers
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/compose_test.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Compose.TheThesisAndTheLabsExperimentThroughDevicesConvergeAcrossContainers PROPERTIES
                       LABELS deploy SKIP_RETURN_CODE 77 TIMEOUT 900 FIXTURES_REQUIRED deploy_image RUN_SERIAL TRUE)
endif()

# Every IDL type @final, as idlc compiles it (XCDR2-only types silently stop interoperating with Fast DDS 2.x)
find_program(COOP_IDLC idlc NO_CMAKE_FIND_ROOT_PATH REQUIRED)  # the host's, as idlc_generate finds it
add_test(NAME Idl.EveryTypeIsFinalSoFastDdsTwoCanReadIt
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interop/idl_final_check.sh ${COOP_IDLC} ${PROJECT_SOURCE_DIR}/idl/coop.idl)
set_tests_properties(Idl.EveryTypeIsFinalSoFastDdsTwoCanReadIt PROPERTIES LABELS interop)
# The ROS 2 mirror's types: the .msg files, idl/coop_msgs.idl and idl/coop.idl field for field
add_test(NAME Ros2.TheMirrorTypesAreTheMsgFilesAndCoopsTypes
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/interop/msg_types.py check ${PROJECT_SOURCE_DIR}/deploy/ros2/coop_msgs/msg
                 ${PROJECT_SOURCE_DIR}/idl/coop_msgs.idl ${PROJECT_SOURCE_DIR}/idl/coop.idl)
set_tests_properties(Ros2.TheMirrorTypesAreTheMsgFilesAndCoopsTypes PROPERTIES LABELS interop)

# Fast DDS interop (tests/interop): not in the sanitizer build (Fast DDS's code is not ours, and the e-stop case
# bounds the stop in time), nor cross-built (the sysroot has no Fast DDS).
if(NOT COOP_SANITIZE AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(interop)
endif()
