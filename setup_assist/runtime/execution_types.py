"""The controllers and execution settings of a package (read by :mod:`.execution`, run by
:mod:`.execution_sim`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from setup_assist.errors import Diagnostic

#: MoveIt's TrajectoryExecutionManager defaults.
DEFAULT_SCALING = 1.1
DEFAULT_MARGIN = 0.5
DEFAULT_START_TOLERANCE = 0.01
#: The action each ros2 controller type serves, and the MoveIt handle type that talks to it.
ROS2_ACTION = {
    "joint_trajectory_controller/JointTrajectoryController": ("FollowJointTrajectory", "follow_joint_trajectory"),
    "position_controllers/GripperActionController": ("GripperCommand", "gripper_cmd"),
    "effort_controllers/GripperActionController": ("GripperCommand", "gripper_cmd"),
    "parallel_gripper_action_controller/GripperActionController": ("ParallelGripperCommand", "gripper_cmd"),
}
#: Interfaces a gripper action controller claims (command, state).
GRIPPER_INTERFACES = {
    "position_controllers/GripperActionController": (("position",), ("position", "velocity")),
    "effort_controllers/GripperActionController": (("effort",), ("position", "velocity")),
    "parallel_gripper_action_controller/GripperActionController": (("position",), ("position",)),
}


@dataclass(frozen=True)
class Controller:
    """One controller as MoveIt and ros2_control see it."""

    name: str
    moveit_type: str | None
    action_ns: str | None
    joints: tuple[str, ...]
    line: int | None
    ros2_type: str | None = None
    ros2_line: int | None = None
    command_interfaces: tuple[str, ...] = ()
    state_interfaces: tuple[str, ...] = ()
    params_line: int | None = None
    allow_partial: bool = False
    allow_nonzero_end_velocity: bool = False
    stopped_velocity_tolerance: float = 0.01
    goal_time: float = 0.0
    path_tolerance: dict = field(default_factory=dict)
    goal_tolerance: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ExecutionConfig:
    """The simulated controllers and MoveIt's execution settings of a package."""

    controllers: dict[str, Controller]
    scaling: float = DEFAULT_SCALING
    margin: float = DEFAULT_MARGIN
    start_tolerance: float = DEFAULT_START_TOLERANCE
    monitoring: bool = True
    update_rate: float = 100.0
    interfaces: dict = field(default_factory=dict)  # joint -> runtime.ros2_control.JointInterfaces (cmd, state, file, line, block)
    moveit_path: str | None = None
    ros2_path: str | None = None
    manager: str | None = None
    names_line: int | None = None
    diagnostics: tuple[Diagnostic, ...] = ()
