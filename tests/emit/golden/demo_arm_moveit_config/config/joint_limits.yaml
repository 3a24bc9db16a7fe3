# joint_limits.yaml allows the dynamics properties specified in the URDF to be overwritten or augmented as needed

# For beginners, we downscale velocity and acceleration limits.
# You can always specify higher scaling factors (<= 1.0) in your motion requests.
# Increase the values below to 1.0 to always move at maximum speed.
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1

# Specific joint properties can be changed with the keys [max_position, min_position, max_velocity, max_acceleration]
# Joint limits can be turned off with [has_velocity_limits, has_acceleration_limits]
#
# A URDF has no acceleration limits, and MoveIt's time parameterization needs them. Joints marked
# "default" use max_acceleration = max_velocity / 1.0 s (full speed after 1.0 s).
# That is a conservative guess, not your robot's real limit: put the data sheet values here,
# or in the spec (joint_limits.max_acceleration).
joint_limits:
  finger_left_joint:
    has_velocity_limits: true
    max_velocity: 0.1
    has_acceleration_limits: true
    max_acceleration: 0.1  # default, see above: replace with the real limit
  finger_right_joint:
    has_velocity_limits: true
    max_velocity: 0.1
    has_acceleration_limits: true
    max_acceleration: 0.1  # default, see above: replace with the real limit
  joint_1:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 2.175  # default, see above: replace with the real limit
  joint_2:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 2.175  # default, see above: replace with the real limit
  joint_3:
    has_velocity_limits: true
    max_velocity: 2.6
    has_acceleration_limits: true
    max_acceleration: 2.6  # default, see above: replace with the real limit
  joint_4:
    has_velocity_limits: true
    max_velocity: 5.5
    has_acceleration_limits: true
    max_acceleration: 5.5  # default, see above: replace with the real limit
  joint_5:
    has_velocity_limits: true
    max_velocity: 5.5
    has_acceleration_limits: true
    max_acceleration: 5.5  # default, see above: replace with the real limit
  joint_6:
    has_velocity_limits: true
    max_velocity: 7.5
    has_acceleration_limits: true
    max_acceleration: 7.5  # default, see above: replace with the real limit
