<?xml version="1.0"?>
<!--
  demo_gripper: two-finger parallel gripper for demo_arm.

  Frames (gripper_base = mounting frame, z = approach direction):
    gripper_base       box collision 0.05 x 0.11 x 0.05, chamfered STL visual (file:// URI)
    finger_left_link   prismatic finger_left_joint along +y, 0 (closed) .. 0.04 m (open)
    finger_right_link  finger_right_joint mimics finger_left_joint; reuses the left finger
                       mesh mirrored with scale="1 -1 1"
    tcp                frame only (no geometry) between the fingertips

  At zero (closed) the fingers are 4 mm apart.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="inertials.xacro"/>

  <xacro:macro name="demo_gripper" params="prefix parent *origin">

    <joint name="${prefix}gripper_mount_joint" type="fixed">
      <parent link="${parent}"/>
      <child link="${prefix}gripper_base"/>
      <xacro:insert_block name="origin"/>
    </joint>

    <link name="${prefix}gripper_base">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="file://$(find demo_arm_description)/meshes/visual/gripper_base.stl"/>
        </geometry>
        <material name="demo_arm/light_grey"><color rgba="0.7 0.7 0.72 1.0"/></material>
      </visual>
      <collision>
        <!-- 1 mm into the flange (wrist_3_link) -->
        <origin xyz="0 0 0.0245" rpy="0 0 0"/>
        <geometry>
          <box size="0.05 0.11 0.051"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="0.6" x="0.05" y="0.11" z="0.05">
        <origin xyz="0 0 0.025" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}finger_left_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/finger.stl"/>
        </geometry>
        <material name="demo_arm/black"><color rgba="0.05 0.05 0.05 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/finger.stl"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="0.05" x="0.02" y="0.014" z="0.06">
        <origin xyz="0 0.007 0.028" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}finger_right_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/finger.stl" scale="1 -1 1"/>
        </geometry>
        <material name="demo_arm/black"><color rgba="0.05 0.05 0.05 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <!-- the left finger mirrored in y -->
          <mesh filename="package://demo_arm_description/meshes/collision/finger.stl" scale="1 -1 1"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="0.05" x="0.02" y="0.014" z="0.06">
        <origin xyz="0 -0.007 0.028" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <joint name="${prefix}finger_left_joint" type="prismatic">
      <parent link="${prefix}gripper_base"/>
      <child link="${prefix}finger_left_link"/>
      <origin xyz="0 0.002 0.05" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="0.0" upper="0.04" effort="100.0" velocity="0.1"/>
    </joint>

    <joint name="${prefix}finger_right_joint" type="prismatic">
      <parent link="${prefix}gripper_base"/>
      <child link="${prefix}finger_right_link"/>
      <origin xyz="0 -0.002 0.05" rpy="0 0 0"/>
      <axis xyz="0 -1 0"/>
      <limit lower="0.0" upper="0.04" effort="100.0" velocity="0.1"/>
      <mimic joint="${prefix}finger_left_joint" multiplier="1" offset="0"/>
    </joint>

    <!-- tool centre point between the fingertips: no geometry -->
    <link name="${prefix}tcp"/>
    <joint name="${prefix}tcp_joint" type="fixed">
      <parent link="${prefix}gripper_base"/>
      <child link="${prefix}tcp"/>
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
    </joint>

  </xacro:macro>
</robot>
