"""Hand-made MoveIt config packages for tests (independent of ``generate``).

:func:`write_panda_package` writes, for example-robot-data's panda, the files a MoveIt
Setup Assistant package has (SRDF with groups and poses, kinematics, joint limits with
accelerations, OMPL, controllers, Pilz limits, ``.setup_assistant``, a launch file), all
referring to the URDF through ``.setup_assistant`` (package ``example-robot-data``), so the
package loads only with ``--package-path <share>`` — as a package outside a ROS workspace.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

PANDA_ACC = {
    "panda_joint1": 3.75,
    "panda_joint2": 1.875,
    "panda_joint3": 2.5,
    "panda_joint4": 3.125,
    "panda_joint5": 3.75,
    "panda_joint6": 5.0,
    "panda_joint7": 5.0,
    "panda_finger_joint1": 1.0,
    "panda_finger_joint2": 1.0,
}
PANDA_VEL = {
    "panda_joint1": 2.175,
    "panda_joint2": 2.175,
    "panda_joint3": 2.175,
    "panda_joint4": 2.175,
    "panda_joint5": 2.61,
    "panda_joint6": 2.61,
    "panda_joint7": 2.61,
    "panda_finger_joint1": 0.2,
    "panda_finger_joint2": 0.2,
}

#: Named states of the fixture's SRDF: ``(name, group, {joint: value})``.
_ARM = [f"panda_joint{i}" for i in range(1, 8)]
_STATES = (
    ("ready", "arm", dict(zip(_ARM, (0, -0.785, 0, -2.356, 0, 1.571, 0.785)))),
    ("extended", "arm", dict(zip(_ARM, (0, 0.3, 0, -0.5, 0, 1.0, 0.785)))),
    ("left", "arm", dict(zip(_ARM, (1.5, -0.3, 0, -2.0, 0, 1.8, 0.785)))),
    ("open", "hand", {"panda_finger_joint1": 0.01}),
    ("close", "hand", {"panda_finger_joint1": 0}),
)
_EXTRA_STATES = (
    "".join(
        f'    <group_state name="{name}" group="{group}">\n'
        + "".join(f'        <joint name="{j}" value="{v}"/>\n' for j, v in joints.items())
        + "    </group_state>\n"
        for name, group, joints in _STATES
    )
    + '    <virtual_joint name="virtual_joint" type="fixed" parent_frame="world" child_link="panda_link0"/>\n'
    + '    <passive_joint name="panda_finger_joint2"/>\n'
)


def panda_srdf_text(erd_srdf: Path) -> str:
    """example-robot-data's panda SRDF with arm/hand poses, a virtual and a passive joint."""
    text = erd_srdf.read_text()
    idx = text.index("    <end_effector")
    text = text[:idx] + _EXTRA_STATES.lstrip("\n") + "\n" + text[idx:]
    return text.replace('<end_effector name="end_effector" parent_link="panda_hand_tcp" group="arm"/>',
                        '<end_effector name="end_effector" parent_link="panda_link8" group="hand" parent_group="arm"/>')


def _joint_limits() -> str:
    out = [
        "# joint_limits.yaml (hand-made test fixture)",
        "default_velocity_scaling_factor: 0.5",
        "default_acceleration_scaling_factor: 0.5",
        "joint_limits:",
    ]
    for j in sorted(PANDA_VEL):
        out += [
            f"  {j}:",
            "    has_velocity_limits: true",
            f"    max_velocity: {PANDA_VEL[j]}",
            "    has_acceleration_limits: true",
            f"    max_acceleration: {PANDA_ACC[j]}",
        ]
    return "\n".join(out) + "\n"


KINEMATICS = """arm:
  kinematics_solver: kdl_kinematics_plugin/KDLKinematicsPlugin
  kinematics_solver_search_resolution: 0.005
  kinematics_solver_timeout: 0.05
"""

#: The adapter chain of a Jazzy ``ompl_planning.yaml`` (the fixture's own).
JAZZY_OMPL_ADAPTERS = """request_adapters:
  - default_planning_request_adapters/ResolveConstraintFrames
  - default_planning_request_adapters/ValidateWorkspaceBounds
  - default_planning_request_adapters/CheckStartStateBounds
  - default_planning_request_adapters/CheckStartStateCollision
response_adapters:
  - default_planning_response_adapters/AddTimeOptimalParameterization
  - default_planning_response_adapters/ValidateSolution
  - default_planning_response_adapters/DisplayMotionPath
"""

OMPL = (
    "planning_plugins:\n  - ompl_interface/OMPLPlanner\n"
    + JAZZY_OMPL_ADAPTERS
    + """planner_configs:
  RRTConnect:
    type: geometric::RRTConnect
    range: 0.0
  RRT:
    type: geometric::RRT
    range: 0.0
    goal_bias: 0.05
  KPIECE:
    type: geometric::KPIECE
    range: 0.0
    goal_bias: 0.05
    border_fraction: 0.9
    failed_expansion_score_factor: 0.5
    min_valid_path_fraction: 0.5
  PRM:
    type: geometric::PRM
    max_nearest_neighbors: 10
arm:
  default_planner_config: RRTConnect
  planner_configs:
    - RRTConnect
    - RRT
    - KPIECE
    - PRM
  projection_evaluator: joints(panda_joint1,panda_joint2)
  longest_valid_segment_fraction: 0.005
hand:
  default_planner_config: RRTConnect
  planner_configs:
    - RRTConnect
arm_and_hand:
  default_planner_config: RRTConnect
  planner_configs:
    - RRTConnect
"""
)

MOVEIT_CONTROLLERS = """# MoveIt uses this configuration for controller management
moveit_controller_manager: moveit_simple_controller_manager/MoveItSimpleControllerManager

moveit_simple_controller_manager:
  controller_names:
    - arm_controller
    - hand_controller

  arm_controller:
    type: FollowJointTrajectory
    joints:
      - panda_joint1
      - panda_joint2
      - panda_joint3
      - panda_joint4
      - panda_joint5
      - panda_joint6
      - panda_joint7
    action_ns: follow_joint_trajectory
    default: true
  hand_controller:
    type: GripperCommand
    joints:
      - panda_finger_joint1
    action_ns: gripper_cmd
    default: true
"""

ROS2_CONTROLLERS = """# This config file is used by ros2_control
controller_manager:
  ros__parameters:
    update_rate: 100  # Hz

    arm_controller:
      type: joint_trajectory_controller/JointTrajectoryController

    hand_controller:
      type: position_controllers/GripperActionController

    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster

arm_controller:
  ros__parameters:
    joints:
      - panda_joint1
      - panda_joint2
      - panda_joint3
      - panda_joint4
      - panda_joint5
      - panda_joint6
      - panda_joint7
    command_interfaces:
      - position
    state_interfaces:
      - position
      - velocity
    allow_nonzero_velocity_at_trajectory_end: true
hand_controller:
  ros__parameters:
    joint: panda_finger_joint1
"""

PILZ = """# Limits for the Pilz planner
cartesian_limits:
  max_trans_vel: 1.0
  max_trans_acc: 2.25
  max_trans_dec: -5.0
  max_rot_vel: 1.57
"""

MOVEIT_CPP = """# moveit_py parameters, in the shape of the moveit2 tutorials' motion_planning_python_api config
planning_scene_monitor_options:
  name: "planning_scene_monitor"
  robot_description: "robot_description"
  joint_state_topic: "/joint_states"
  wait_for_initial_state_timeout: 10.0
planning_pipelines:
  pipeline_names: ["ompl", "pilz_industrial_motion_planner"]
plan_request_params:
  planning_attempts: 1
  planning_pipeline: ompl
  planner_id: "RRTConnect"
  max_velocity_scaling_factor: 1.0
  max_acceleration_scaling_factor: 1.0
pilz_lin:
  plan_request_params:
    planning_attempts: 1
    planning_pipeline: pilz_industrial_motion_planner
    planner_id: "LIN"
    planning_time: 0.8
"""

SETUP_ASSISTANT = """moveit_setup_assistant_config:
  urdf:
    package: example-robot-data
    relative_path: robots/panda_description/urdf/panda.urdf
  srdf:
    relative_path: config/panda.srdf
  package_settings:
    author_name: test
    author_email: test@example.com
    generated_timestamp: 1700000000
"""

PACKAGE_XML = """<?xml version="1.0"?>
<package format="3">
  <name>panda_moveit_config</name>
  <version>0.3.0</version>
  <description>hand-made test fixture</description>
  <maintainer email="test@example.com">test</maintainer>
  <license>BSD-3-Clause</license>
</package>
"""

LAUNCH = """from moveit_configs_utils import MoveItConfigsBuilder
from moveit_configs_utils.launches import generate_demo_launch


def generate_launch_description():
    moveit_config = MoveItConfigsBuilder("panda", package_name="panda_moveit_config").to_moveit_configs()
    return generate_demo_launch(moveit_config)
"""


def write_panda_package(dst: Path, erd_srdf: Path) -> Path:
    """Write the hand-made panda package under ``dst/panda_moveit_config``; return its path."""
    root = dst / "panda_moveit_config"
    cfg = root / "config"
    (root / "launch").mkdir(parents=True, exist_ok=True)
    cfg.mkdir(parents=True, exist_ok=True)
    files = {
        "package.xml": PACKAGE_XML,
        ".setup_assistant": SETUP_ASSISTANT,
        "launch/demo.launch.py": LAUNCH,
        "config/panda.srdf": panda_srdf_text(erd_srdf),
        "config/kinematics.yaml": KINEMATICS,
        "config/joint_limits.yaml": _joint_limits(),
        "config/ompl_planning.yaml": OMPL,
        "config/moveit_controllers.yaml": MOVEIT_CONTROLLERS,
        "config/ros2_controllers.yaml": ROS2_CONTROLLERS,
        "config/pilz_cartesian_limits.yaml": PILZ,
        "config/moveit_cpp.yaml": MOVEIT_CPP,
    }
    for rel, text in files.items():
        (root / rel).write_text(text)
    return root


def copy_package(src: Path, dst: Path) -> Path:
    """A copy of the config package ``src`` at ``dst`` (the session fixtures stay untouched)."""
    shutil.copytree(src, dst)
    return dst


def edit(path: Path, old: str, new: str, count: int = 1) -> None:
    """Replace ``old`` by ``new`` in a file (asserting it occurs)."""
    text = path.read_text()
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, count))


def edit_re(path: Path, pattern: str, repl: str) -> None:
    """Regex replace in a file (asserting one match at least)."""
    text = path.read_text()
    new, n = re.subn(pattern, repl, text, count=1, flags=re.S)
    assert n, f"{pattern!r} not in {path}"
    path.write_text(new)


TINY_XACRO = """<?xml version="1.0"?>
<robot name="tiny" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="length" default="0.5"/>
  <xacro:property name="L" value="$(arg length)"/>
  <link name="base_link">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <link name="link1">
    <collision><origin xyz="0 0 ${L/2}"/><geometry><box size="0.05 0.05 ${L}"/></geometry></collision>
  </link>
  <link name="link2">
    <collision><origin xyz="0 0 ${L/2}"/><geometry><box size="0.04 0.04 ${L}"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" velocity="1.0" effort="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 ${L}"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="1.5" effort="10"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/><child link="tool"/><origin xyz="0 0 ${L}"/>
  </joint>
</robot>
"""

TINY_SRDF = """<?xml version="1.0" encoding="UTF-8"?>
<robot name="tiny">
    <group name="arm">
        <chain base_link="base_link" tip_link="tool"/>
    </group>
    <group_state name="home" group="arm">
        <joint name="j1" value="0"/>
        <joint name="j2" value="0"/>
    </group_state>
    <group_state name="bent" group="arm">
        <joint name="j1" value="1.0"/>
        <joint name="j2" value="1.2"/>
    </group_state>
    <virtual_joint name="virtual_joint" type="fixed" parent_frame="world" child_link="base_link"/>
    <disable_collisions link1="base_link" link2="link1" reason="Adjacent"/>
    <disable_collisions link1="link1" link2="link2" reason="Adjacent"/>
</robot>
"""


def write_tiny_packages(dst: Path, *, xacro_args: str = "length:=0.4") -> tuple[Path, Path]:
    """A description package ``tiny_description`` (xacro) and ``tiny_moveit_config`` beside it.

    The config package names its URDF through ``.setup_assistant`` (package + relative path +
    xacro args), so loading it exercises sibling-package lookup and xacro arguments.
    """
    desc = dst / "tiny_description"
    (desc / "urdf").mkdir(parents=True, exist_ok=True)
    (desc / "package.xml").write_text(PACKAGE_XML.replace("panda_moveit_config", "tiny_description"))
    (desc / "urdf" / "tiny.urdf.xacro").write_text(TINY_XACRO)
    cfgpkg = dst / "tiny_moveit_config"
    (cfgpkg / "config").mkdir(parents=True, exist_ok=True)
    (cfgpkg / "package.xml").write_text(PACKAGE_XML.replace("panda_moveit_config", "tiny_moveit_config"))
    sa = (
        "moveit_setup_assistant_config:\n"
        "  urdf:\n    package: tiny_description\n    relative_path: urdf/tiny.urdf.xacro\n"
        + (f"    xacro_args: \"{xacro_args}\"\n" if xacro_args else "")
        + "  srdf:\n    relative_path: config/tiny.srdf\n"
    )
    (cfgpkg / ".setup_assistant").write_text(sa)
    files = {
        "config/tiny.srdf": TINY_SRDF,
        "config/kinematics.yaml": "arm:\n  kinematics_solver: kdl_kinematics_plugin/KDLKinematicsPlugin\n  kinematics_solver_timeout: 0.05\n",
        "config/joint_limits.yaml": (
            "default_velocity_scaling_factor: 1.0\ndefault_acceleration_scaling_factor: 1.0\njoint_limits:\n"
            "  j1:\n    has_velocity_limits: true\n    max_velocity: 1.0\n    has_acceleration_limits: true\n    max_acceleration: 2.0\n"
            "  j2:\n    has_velocity_limits: true\n    max_velocity: 1.5\n    has_acceleration_limits: true\n    max_acceleration: 3.0\n"
        ),
        "config/pilz_cartesian_limits.yaml": PILZ,
        "config/moveit_controllers.yaml": (
            "moveit_controller_manager: moveit_simple_controller_manager/MoveItSimpleControllerManager\n"
            "moveit_simple_controller_manager:\n  controller_names:\n    - arm_controller\n"
            "  arm_controller:\n    type: FollowJointTrajectory\n    joints: [j1, j2]\n    action_ns: follow_joint_trajectory\n    default: true\n"
        ),
        "config/ros2_controllers.yaml": (
            "controller_manager:\n  ros__parameters:\n    update_rate: 100\n"
            "    arm_controller:\n      type: joint_trajectory_controller/JointTrajectoryController\n"
            "    joint_state_broadcaster:\n      type: joint_state_broadcaster/JointStateBroadcaster\n"
            "arm_controller:\n  ros__parameters:\n    joints: [j1, j2]\n"
        ),
        "config/ompl_planning.yaml": (
            "planning_plugins: [ompl_interface/OMPLPlanner]\n"
            "planner_configs:\n  RRTConnect:\n    type: geometric::RRTConnect\n    range: 0.0\n"
            "arm:\n  default_planner_config: RRTConnect\n  planner_configs: [RRTConnect]\n"
        ),
    }
    for rel, text in files.items():
        (cfgpkg / rel).write_text(text)
    return desc, cfgpkg


def generate(urdf: Path, out: Path, *extra: str) -> Path:
    """Run ``setup-assist generate`` in-process (few samples: the ACM is not under test here)."""
    from setup_assist.cli import main

    rc = main(["generate", str(urdf), "-o", str(out), "--samples", "5000", "--jobs", "1", "-q", *extra])
    assert rc == 0, f"setup-assist generate failed for {urdf} (rc {rc})"
    return out
