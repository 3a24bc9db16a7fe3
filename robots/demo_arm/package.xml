<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>demo_arm_description</name>
  <version>0.1.0</version>
  <description>URDF/xacro description of demo_arm, the 6-DoF demo robot (with an optional parallel gripper) bundled with setup_assist.</description>
  <maintainer email="maintainer@example.com">setup_assist maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>

  <exec_depend>xacro</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
