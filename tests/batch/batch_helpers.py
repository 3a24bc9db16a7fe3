"""Constants of the batch tests."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"

#: example-robot-data robots with simple geometry whose fleet run passes every stage at the small
#: sample counts of the tests (robots/<package>/<file>).
FLEET = (
    "ur_description/urdf/ur3_robot.urdf",
    "ur_description/urdf/ur5_robot.urdf",
    "ur_description/urdf/ur3_joint_limited_robot.urdf",
    "ur_description/urdf/ur5_joint_limited_robot.urdf",
    "ur_description/urdf/ur3_gripper.urdf",
    "ur_description/urdf/ur5_gripper.urdf",
    "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "so_arm_description/urdf/so100.urdf",
    "so_arm_description/urdf/so101.urdf",
    "bolt_description/robots/bolt.urdf",
    "finger_edu_description/robots/finger_edu.urdf",
    "asr_twodof_description/urdf/TwoDofs.urdf",
    "simple_humanoid_description/urdf/simple_humanoid.urdf",
    "panda_description/urdf/panda_collision.urdf",
    "xarm_description/urdf/xarm7.urdf",
)
