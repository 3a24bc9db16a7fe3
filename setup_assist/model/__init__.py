"""Model stage: URDF/xacro → an immutable :class:`RobotModel`, plus batch forward kinematics."""

from setup_assist.model.kinematics import Kinematics
from setup_assist.model.load import LoadOptions, load_robot, parse_xacro_args
from setup_assist.model.packages import PackageMap
from setup_assist.model.types import (
    CollisionElement,
    Joint,
    JointLimit,
    Link,
    MeshData,
    Mimic,
    RobotModel,
    SourceLocation,
    joint_bounds,
)

__all__ = [
    "CollisionElement",
    "Joint",
    "JointLimit",
    "Kinematics",
    "Link",
    "LoadOptions",
    "MeshData",
    "Mimic",
    "PackageMap",
    "RobotModel",
    "SourceLocation",
    "joint_bounds",
    "load_robot",
    "parse_xacro_args",
]
