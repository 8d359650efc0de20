# coop_msgs: build in a ROS 2 workspace (colcon build --packages-select coop_msgs) to read coop's mirror topics
# with ros2 topic echo (docs/interop.md). Not part of coop's own build.
cmake_minimum_required(VERSION 3.8)
project(coop_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/AgentState.msg msg/AgentCommand.msg msg/ObjectPlan.msg msg/ParticipantStatus.msg msg/Stop.msg msg/ActuatorStatus.msg)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
