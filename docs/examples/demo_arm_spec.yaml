# Spec for the bundled demo arm (robots/demo_arm): every key is optional.
#   setup-assist generate robots/demo_arm/urdf/demo_arm.urdf.xacro -o out/demo_arm_moveit_config \
#       --spec docs/examples/demo_arm_spec.yaml
# Reference: docs/spec.md
version: 1

package:
  name: demo_arm_moveit_config
  version: 0.1.0
  description: MoveIt 2 configuration of the setup_assist demo arm
  author_name: Jane Doe
  author_email: jane.doe@example.com
  license: BSD-3-Clause

ros_distro: jazzy

# Keep the inferred groups (arm, gripper), end effector, virtual joint and home pose;
# the entries below replace inferred ones of the same name or add to them.
infer: true

groups:
  arm:
    chain: {base: base_link, tip: tool0}
  gripper:
    joints: [finger_left_joint, finger_right_joint]
  arm_with_gripper:
    subgroups: [arm, gripper]

end_effectors:
  gripper: {parent_link: tool0, group: gripper, parent_group: arm}

named_poses:
  ready:
    group: arm
    joints: {joint_2: -0.5, joint_3: 1.0, joint_5: -0.5}
  open:
    group: gripper
    joints: {finger_left_joint: 0.04}
  closed:
    group: gripper
    joints: {finger_left_joint: 0.0}

# initial_positions.yaml (where the simulated robot starts): every pose with this name
initial_pose: ready

virtual_joints:
  virtual_joint: {type: fixed, parent_frame: world, child_link: base_link}

passive_joints: []

kinematics:
  arm:
    solver: kdl_kinematics_plugin/KDLKinematicsPlugin
    search_resolution: 0.005
    timeout: 0.05
    attempts: 3

controllers:
  arm_controller: {type: FollowJointTrajectory, group: arm}
  gripper_controller: {type: GripperCommand, joints: [finger_left_joint]}

trajectory_execution:
  allowed_execution_duration_scaling: 1.2
  allowed_goal_duration_margin: 0.5
  allowed_start_tolerance: 0.01
  execution_duration_monitoring: true

planning:
  default_planner: RRTConnect
  groups:
    arm:
      default_planner: RRTstar
      projection_evaluator: joints(joint_1,joint_2)
      longest_valid_segment_fraction: 0.005

joint_limits:
  velocity_scaling: 0.2
  acceleration_scaling: 0.2
  default_max_acceleration: 2.0     # rad/s² (m/s² for the fingers) for joints not listed below
  max_acceleration:
    joint_1: 4.0
    joint_2: 4.0
    finger_left_joint: 0.5
    finger_right_joint: 0.5

sensors:
  - name: wrist_camera
    type: point_cloud
    point_cloud_topic: /wrist_camera/depth/points
    max_range: 2.0
