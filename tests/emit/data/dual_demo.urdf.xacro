<?xml version="1.0"?>
<!-- Test robot: two demo arms (each with its gripper) on a torso, for multi-arm inference. -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="dual_demo">
  <xacro:include filename="$(find demo_arm_description)/urdf/demo_arm_macro.xacro"/>
  <xacro:include filename="$(find demo_arm_description)/urdf/gripper_macro.xacro"/>

  <link name="torso">
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="0.2 0.5 0.5"/></geometry>
    </collision>
  </link>

  <xacro:demo_arm prefix="left_"/>
  <xacro:demo_arm prefix="right_"/>
  <joint name="left_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="left_base_link"/>
    <origin xyz="0 0.6 0.5" rpy="0 0 0"/>
  </joint>
  <joint name="right_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="right_base_link"/>
    <origin xyz="0 -0.6 0.5" rpy="0 0 0"/>
  </joint>
  <xacro:demo_gripper prefix="left_" parent="left_tool0">
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </xacro:demo_gripper>
  <xacro:demo_gripper prefix="right_" parent="right_tool0">
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </xacro:demo_gripper>
</robot>
