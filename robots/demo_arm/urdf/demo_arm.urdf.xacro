<?xml version="1.0"?>
<!--
  demo_arm: the bundled demo robot of setup_assist.

  xacro args:
    prefix        prepended to every link and joint name (default "")
    with_gripper  mount the two-finger parallel gripper on tool0 (default true)

  Expand (with ROS):  xacro demo_arm.urdf.xacro prefix:=left_ with_gripper:=false
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="demo_arm">

  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="with_gripper" default="true"/>

  <xacro:include filename="$(find demo_arm_description)/urdf/demo_arm_macro.xacro"/>
  <xacro:include filename="$(find demo_arm_description)/urdf/gripper_macro.xacro"/>

  <xacro:demo_arm prefix="$(arg prefix)"/>

  <xacro:if value="$(arg with_gripper)">
    <xacro:demo_gripper prefix="$(arg prefix)" parent="$(arg prefix)tool0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
    </xacro:demo_gripper>
  </xacro:if>

</robot>
