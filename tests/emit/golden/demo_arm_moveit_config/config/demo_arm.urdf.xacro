<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="demo_arm">
    <xacro:arg name="initial_positions_file" default="initial_positions.yaml" />

    <!-- Import demo_arm urdf file -->
    <xacro:include filename="$(find demo_arm_description)/urdf/demo_arm.urdf.xacro" />

    <!-- Import control_xacro -->
    <xacro:include filename="demo_arm.ros2_control.xacro" />


    <xacro:demo_arm_ros2_control name="FakeSystem" initial_positions_file="$(arg initial_positions_file)"/>

</robot>
