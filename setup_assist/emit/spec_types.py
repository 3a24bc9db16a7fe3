"""The spec file's result types and vocabularies (:class:`Spec` and its parts, frozen).

Read by :mod:`.spec` (:func:`~setup_assist.emit.spec.load_spec`), used by the rest of ``emit``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from setup_assist.errors import SpecError

DEFAULT_ROS_DISTRO = "jazzy"

#: The planners of ``moveit_configs_utils/default_configs/ompl_defaults.yaml``, in its order.
OMPL_PLANNERS = (
    "AnytimePathShortening",
    "SBL",
    "EST",
    "LBKPIECE",
    "BKPIECE",
    "KPIECE",
    "RRT",
    "RRTConnect",
    "RRTstar",
    "TRRT",
    "PRM",
    "PRMstar",
    "FMT",
    "BFMT",
    "PDST",
    "STRIDE",
    "BiTRRT",
    "LBTRRT",
    "BiEST",
    "ProjEST",
    "LazyPRM",
    "LazyPRMstar",
    "SPARS",
    "SPARStwo",
)
VIRTUAL_JOINT_TYPES = ("fixed", "floating", "planar")
#: MoveIt simple controller manager types.
CONTROLLER_TYPES = ("FollowJointTrajectory", "GripperCommand")
SENSOR_TYPES = ("point_cloud", "depth_image")
INTERFACES = ("position", "velocity", "effort", "acceleration")

_TOP_KEYS = (
    "version",
    "package",
    "ros_distro",
    "infer",
    "groups",
    "end_effectors",
    "named_poses",
    "initial_pose",
    "virtual_joints",
    "passive_joints",
    "kinematics",
    "controllers",
    "trajectory_execution",
    "planning",
    "joint_limits",
    "sensors",
)


# ---------------------------------------------------------------------------------------------
# result types


@dataclass(frozen=True, slots=True)
class GroupSpec:
    """A planning group: any mix of a chain ``(base, tip)``, joints, links and subgroups."""

    name: str
    chain: tuple[str, str] | None = None
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    subgroups: tuple[str, ...] = ()
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class EndEffectorSpec:
    """An end effector: group ``group`` attached to ``parent_link`` (of ``parent_group``)."""

    name: str
    parent_link: str
    group: str
    parent_group: str | None = None
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class PoseSpec:
    """A named pose (SRDF ``group_state``); joints not given take MoveIt's default values."""

    name: str
    group: str
    joints: tuple[tuple[str, float], ...] = ()
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class VirtualJointSpec:
    """A virtual joint from an external ``parent_frame`` to ``child_link``."""

    name: str
    type: str
    parent_frame: str
    child_link: str
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class KinematicsSpec:
    """``kinematics.yaml`` entry of one group (``solver: null`` writes no entry)."""

    group: str
    solver: str | None
    search_resolution: float | None = None
    timeout: float | None = None
    attempts: int | None = None
    parameters: tuple[tuple[str, Any], ...] = ()
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class ControllerSpec:
    """A controller: written to ``moveit_controllers.yaml`` and ``ros2_controllers.yaml``."""

    name: str
    type: str = "FollowJointTrajectory"
    group: str | None = None
    joints: tuple[str, ...] = ()
    action_ns: str | None = None
    default: bool = True
    ros2_type: str | None = None
    command_interfaces: tuple[str, ...] | None = None
    state_interfaces: tuple[str, ...] | None = None
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class PlannerGroupSpec:
    """Per-group OMPL settings."""

    group: str
    default_planner: str | None = None
    planners: tuple[str, ...] | None = None
    projection_evaluator: str | None = None
    longest_valid_segment_fraction: float | None = None
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class SensorSpec:
    """A 3D sensor for ``sensors_3d.yaml``; ``params`` override the MoveIt defaults of its type."""

    name: str
    type: str
    params: tuple[tuple[str, Any], ...] = ()
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Spec:
    """A validated spec file (all fields optional; an empty spec changes nothing).

    Attributes:
        path: The file it came from (None for :func:`empty_spec`).
        sha256: Hash of the file's bytes (recorded in the manifest).
        infer: Infer groups, end effectors, virtual joint and ``home`` (default True).
        virtual_joints: None when the spec does not mention them (infer the default).
        passive_joints: None when not given (infer).
    """

    path: str | None = None
    sha256: str | None = None
    package_name: str | None = None
    package_version: str | None = None
    description: str | None = None
    author_name: str | None = None
    author_email: str | None = None
    license: str | None = None
    ros_distro: str | None = None
    infer: bool = True
    groups: tuple[GroupSpec, ...] = ()
    end_effectors: tuple[EndEffectorSpec, ...] = ()
    named_poses: tuple[PoseSpec, ...] = ()
    initial_pose: str | None = None
    virtual_joints: tuple[VirtualJointSpec, ...] | None = None
    passive_joints: tuple[str, ...] | None = None
    kinematics: tuple[KinematicsSpec, ...] = ()
    controllers: tuple[ControllerSpec, ...] = ()
    trajectory_execution: tuple[tuple[str, Any], ...] = ()
    default_planner: str | None = None
    planners: tuple[str, ...] | None = None
    planner_groups: tuple[PlannerGroupSpec, ...] = ()
    velocity_scaling: float | None = None
    acceleration_scaling: float | None = None
    default_max_acceleration: float | None = None
    max_acceleration: tuple[tuple[str, float], ...] = ()
    max_velocity: tuple[tuple[str, float], ...] = ()
    sensors: tuple[SensorSpec, ...] = ()

    def error(self, message: str, line: int | None = None) -> SpecError:
        """A :class:`SpecError` located in this spec file."""
        return SpecError(message, path=self.path, line=line)


def empty_spec() -> Spec:
    """The spec used without ``--spec``: infer everything, MoveIt defaults elsewhere."""
    return Spec()
