# Default initial positions for demo_arm's ros2_control fake system

initial_positions:
  finger_left_joint: 0.0
  finger_right_joint: 0.0
  joint_1: 0.0
  joint_2: 0.0
  joint_3: 0.0
  joint_4: 0.0
  joint_5: 0.0
  joint_6: 0.0
