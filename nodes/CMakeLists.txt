add_subdirectory(service)
add_subdirectory(dds)

# The executables: thin shells around core/ and sim/, each linking only the modules it uses.
add_executable(coop coop/main.cpp coop/dds_run.cpp coop/run_record.cpp coop/run_files.cpp coop/record.cpp coop/device_files.cpp coop/echo.cpp)
target_link_libraries(coop PRIVATE coop::inproc coop::report coop_dds CLI11::CLI11 nlohmann_json::nlohmann_json coop_warnings)
add_dependencies(coop coop-sim coop-agent coop-cnmpc coop-mocap coop-actuator)
# coop run --secure finds deploy/security/make-pki.sh in the source tree of its build (installed: share/coop)
target_compile_definitions(coop PRIVATE COOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(coop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The DDS participants, each its own process. The simulated plant plans nothing: no solver stack.
add_executable(coop-sim sim/main.cpp sim/devices.cpp)
target_link_libraries(coop-sim PRIVATE coop_dds coop::plant coop::simulated_devices nlohmann_json::nlohmann_json coop_warnings)
foreach(node agent cnmpc)
  add_executable(coop-${node} ${node}/main.cpp)
  target_link_libraries(coop-${node} PRIVATE coop_dds coop::control coop_warnings)
endforeach()
# The robot side: the motion capture and one actuator per robot (drivers, no solver stack).
add_executable(coop-mocap mocap/main.cpp)
target_link_libraries(coop-mocap PRIVATE coop_dds coop::robot_config coop_warnings)
add_executable(coop-actuator actuator/main.cpp)
target_link_libraries(coop-actuator PRIVATE coop_dds coop::robot_config coop_warnings)
# ROS 2's view of a mission: the mirror topics (no solver, no drivers)
add_executable(coop-ros2-mirror ros2_mirror/main.cpp)
target_link_libraries(coop-ros2-mirror PRIVATE coop_dds coop_msgs_idl coop_warnings)
foreach(node sim agent cnmpc mocap actuator ros2-mirror)
  set_target_properties(coop-${node} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
