<?xml version="1.0"?>
<package format="3">
  <name>wakesteer_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the wakesteer wind-farm wake-steering controller.</description>
  <maintainer email="wakesteer@example.invalid">wakesteer</maintainer>
  <license>MIT OR Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
</package>
