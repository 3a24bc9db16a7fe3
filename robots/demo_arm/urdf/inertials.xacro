<?xml version="1.0"?>
<!-- Inertia helpers shared by demo_arm_macro.xacro and gripper_macro.xacro (solid bodies). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- solid box of size x y z, axes of the given origin -->
  <xacro:macro name="demo_box_inertial" params="m x y z *origin">
    <inertial>
      <xacro:insert_block name="origin"/>
      <mass value="${m}"/>
      <inertia ixx="${m * (y*y + z*z) / 12.0}" ixy="0.0" ixz="0.0"
               iyy="${m * (x*x + z*z) / 12.0}" iyz="0.0"
               izz="${m * (x*x + y*y) / 12.0}"/>
    </inertial>
  </xacro:macro>

  <!-- solid cylinder of radius r and length l along the z axis of the given origin -->
  <xacro:macro name="demo_cylinder_inertial" params="m r l *origin">
    <inertial>
      <xacro:insert_block name="origin"/>
      <mass value="${m}"/>
      <inertia ixx="${m * (3.0*r*r + l*l) / 12.0}" ixy="0.0" ixz="0.0"
               iyy="${m * (3.0*r*r + l*l) / 12.0}" iyz="0.0"
               izz="${m * r * r / 2.0}"/>
    </inertial>
  </xacro:macro>

</robot>
