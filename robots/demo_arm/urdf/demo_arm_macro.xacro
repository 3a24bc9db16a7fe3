<?xml version="1.0"?>
<!--
  demo_arm: 6-DoF industrial-style serial arm (about 0.88 m reach from the shoulder axis).

  Zero configuration: upper arm vertical, forearm horizontal along +x, wrist straight.
    base_link      cylinder R0.08 x 0.10 (collision), lathe OBJ (visual)
    shoulder_link  U-shaped clevis (concave STL mesh), joint_2 axis through its prongs
    upper_arm_link tapered body, STL stored in millimetres (scale 0.001), sits in the clevis
    forearm_link   TWO collisions: elbow sphere R0.06 + cylinder R0.045 along x
    camera_link    visual only (no collision), fixed on top of the forearm
    wrist_1_link   forearm-roll housing with a fork (concave STL, relative mesh path)
    wrist_2_link   box between the fork prongs
    wrist_3_link   flange cylinder R0.025
    tool0          frame only (no geometry), z out of the flange

  Adjacent links overlap by 1-3 mm at their joints; non-adjacent links are apart at zero.
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">

  <xacro:include filename="inertials.xacro"/>

  <xacro:macro name="demo_arm" params="prefix">

    <!-- ============================== links ============================== -->
    <link name="${prefix}base_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/visual/base.obj"/>
        </geometry>
        <material name="demo_arm/dark_grey"><color rgba="0.25 0.25 0.27 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0.05" rpy="0 0 0"/>
        <geometry>
          <cylinder radius="0.08" length="0.10"/>
        </geometry>
      </collision>
      <xacro:demo_cylinder_inertial m="4.0" r="0.08" l="0.10">
        <origin xyz="0 0 0.05" rpy="0 0 0"/>
      </xacro:demo_cylinder_inertial>
    </link>

    <link name="${prefix}shoulder_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/shoulder_fork.stl"/>
        </geometry>
        <material name="demo_arm/orange"><color rgba="0.95 0.45 0.05 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/shoulder_fork.stl"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="3.5" x="0.12" y="0.15" z="0.24">
        <origin xyz="0 0 0.09" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}upper_arm_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/upper_arm_mm.stl" scale="0.001 0.001 0.001"/>
        </geometry>
        <material name="demo_arm/orange"><color rgba="0.95 0.45 0.05 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <!-- CAD export in millimetres -->
          <mesh filename="package://demo_arm_description/meshes/collision/upper_arm_mm.stl" scale="0.001 0.001 0.001"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="4.0" x="0.10" y="0.10" z="0.45">
        <origin xyz="0 0 0.19" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}forearm_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <sphere radius="0.06"/>
        </geometry>
        <material name="demo_arm/orange"><color rgba="0.95 0.45 0.05 1.0"/></material>
      </visual>
      <visual>
        <origin xyz="0.12 0 0" rpy="0 ${pi/2} 0"/>
        <geometry>
          <cylinder radius="0.045" length="0.24"/>
        </geometry>
        <material name="demo_arm/orange"><color rgba="0.95 0.45 0.05 1.0"/></material>
      </visual>
      <!-- two collision elements: elbow housing + tube -->
      <collision name="elbow_housing">
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <sphere radius="0.06"/>
        </geometry>
      </collision>
      <collision name="forearm_tube">
        <origin xyz="0.12 0 0" rpy="0 ${pi/2} 0"/>
        <geometry>
          <cylinder radius="0.045" length="0.24"/>
        </geometry>
      </collision>
      <xacro:demo_cylinder_inertial m="2.5" r="0.045" l="0.24">
        <origin xyz="0.10 0 0" rpy="0 ${pi/2} 0"/>
      </xacro:demo_cylinder_inertial>
    </link>

    <!-- cosmetic camera on the forearm: visual geometry only, no collision -->
    <link name="${prefix}camera_link">
      <visual>
        <origin xyz="0 0 0.0125" rpy="0 0 0"/>
        <geometry>
          <box size="0.03 0.08 0.025"/>
        </geometry>
        <material name="demo_arm/black"><color rgba="0.05 0.05 0.05 1.0"/></material>
      </visual>
      <visual>
        <origin xyz="0.02 0 0.0125" rpy="0 ${pi/2} 0"/>
        <geometry>
          <cylinder radius="0.008" length="0.01"/>
        </geometry>
        <material name="demo_arm/glass"><color rgba="0.3 0.5 0.8 1.0"/></material>
      </visual>
      <xacro:demo_box_inertial m="0.1" x="0.03" y="0.08" z="0.025">
        <origin xyz="0 0 0.0125" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}wrist_1_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <mesh filename="package://demo_arm_description/meshes/collision/wrist_1.stl"/>
        </geometry>
        <material name="demo_arm/dark_grey"><color rgba="0.25 0.25 0.27 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <!-- relative to the URDF file (urdf/) -->
          <mesh filename="package://demo_arm_description/meshes/collision/wrist_1.stl"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="1.2" x="0.20" y="0.09" z="0.08">
        <origin xyz="0.08 0 0" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}wrist_2_link">
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <box size="0.07 0.062 0.07"/>
        </geometry>
        <material name="demo_arm/orange"><color rgba="0.95 0.45 0.05 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry>
          <box size="0.07 0.062 0.07"/>
        </geometry>
      </collision>
      <xacro:demo_box_inertial m="0.8" x="0.07" y="0.062" z="0.07">
        <origin xyz="0 0 0" rpy="0 0 0"/>
      </xacro:demo_box_inertial>
    </link>

    <link name="${prefix}wrist_3_link">
      <visual>
        <origin xyz="0.0215 0 0" rpy="0 ${pi/2} 0"/>
        <geometry>
          <cylinder radius="0.025" length="0.047"/>
        </geometry>
        <material name="demo_arm/dark_grey"><color rgba="0.25 0.25 0.27 1.0"/></material>
      </visual>
      <collision>
        <origin xyz="0.0215 0 0" rpy="0 ${pi/2} 0"/>
        <geometry>
          <cylinder radius="0.025" length="0.047"/>
        </geometry>
      </collision>
      <xacro:demo_cylinder_inertial m="0.3" r="0.025" l="0.047">
        <origin xyz="0.0215 0 0" rpy="0 ${pi/2} 0"/>
      </xacro:demo_cylinder_inertial>
    </link>

    <!-- tool frame: no geometry, no inertia -->
    <link name="${prefix}tool0"/>

    <!-- ============================== joints ============================= -->
    <joint name="${prefix}joint_1" type="revolute">
      <parent link="${prefix}base_link"/>
      <child link="${prefix}shoulder_link"/>
      <origin xyz="0 0 0.10" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${radians(-170)}" upper="${radians(170)}" effort="150.0" velocity="2.175"/>
      <dynamics damping="0.5" friction="0.0"/>
    </joint>

    <joint name="${prefix}joint_2" type="revolute">
      <parent link="${prefix}shoulder_link"/>
      <child link="${prefix}upper_arm_link"/>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${radians(-100)}" upper="${radians(120)}" effort="150.0" velocity="2.175"/>
      <!-- soft limits 5 degrees inside the hard limits -->
      <safety_controller soft_lower_limit="${radians(-95)}" soft_upper_limit="${radians(115)}"
                         k_position="100.0" k_velocity="40.0"/>
      <dynamics damping="0.5" friction="0.0"/>
    </joint>

    <joint name="${prefix}joint_3" type="revolute">
      <parent link="${prefix}upper_arm_link"/>
      <child link="${prefix}forearm_link"/>
      <origin xyz="0 0 0.40" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${radians(-175)}" upper="${radians(83)}" effort="80.0" velocity="2.6"/>
    </joint>

    <joint name="${prefix}camera_joint" type="fixed">
      <parent link="${prefix}forearm_link"/>
      <child link="${prefix}camera_link"/>
      <origin xyz="0.12 0 0.045" rpy="0 0 0"/>
    </joint>

    <joint name="${prefix}joint_4" type="revolute">
      <parent link="${prefix}forearm_link"/>
      <child link="${prefix}wrist_1_link"/>
      <origin xyz="0.24 0 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit lower="${radians(-200)}" upper="${radians(200)}" effort="28.0" velocity="5.5"/>
    </joint>

    <joint name="${prefix}joint_5" type="revolute">
      <parent link="${prefix}wrist_1_link"/>
      <child link="${prefix}wrist_2_link"/>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${radians(-125)}" upper="${radians(125)}" effort="28.0" velocity="5.5"/>
    </joint>

    <!-- wrist roll: endless -->
    <joint name="${prefix}joint_6" type="continuous">
      <parent link="${prefix}wrist_2_link"/>
      <child link="${prefix}wrist_3_link"/>
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit effort="12.0" velocity="7.5"/>
    </joint>

    <!-- flange face; tool0 z axis points out of the flange (ROS-Industrial convention) -->
    <joint name="${prefix}tool0_joint" type="fixed">
      <parent link="${prefix}wrist_3_link"/>
      <child link="${prefix}tool0"/>
      <origin xyz="0.045 0 0" rpy="0 ${pi/2} 0"/>
    </joint>

  </xacro:macro>
</robot>
