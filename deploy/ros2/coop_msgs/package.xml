<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>coop_msgs</name>
  <version>0.1.0</version>
  <description>The messages of coop's ROS 2 mirror topics (/coop/agent_state, ...): what ros2 topic echo needs to
    read a coop team. Wire-compatible with coop-ros2-mirror's DDS types (coop_msgs::msg::dds_::Name_).</description>
  <maintainer email="coop@localhost">coop maintainers</maintainer>
  <license>Proprietary</license>  <!-- as coop itself: no licence is granted yet -->
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
