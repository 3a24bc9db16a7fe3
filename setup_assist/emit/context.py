"""Template contexts: pure functions from :class:`PackageInputs` to the data each file shows.

Every value a template prints is computed here (names, joint lists, formatted numbers); the
templates in ``templates/`` only loop and place. Defaults that MoveIt's Setup Assistant uses
are named constants below, with the places this tool deliberately does better:

* ``kinematics.yaml``: KDL for every chain group (MSA's default is "None": no IK at all).
* ``joint_limits.yaml``: acceleration limits are always written, from the spec or
  :data:`DEFAULT_ACCELERATION_TIME` (MSA writes ``has_acceleration_limits: false``, which makes
  time parameterization fail).
* ``ompl_planning.yaml``: written at all (MSA does not), with per-group settings.
* ``ros2_control``: mimic joints are listed with state interfaces only, so
  ``joint_state_broadcaster`` publishes them (moveit/moveit2#2079).

The contexts live in :mod:`setup_assist.emit.ctx_planning` (planning files) and
:mod:`setup_assist.emit.ctx_control` (controllers, ros2_control); the inputs in
:mod:`setup_assist.emit.inputs`. This module has the rest and re-exports them all.
"""

from __future__ import annotations

from typing import Any

from setup_assist.emit.ctx_control import (
    GRIPPER_ROS2_TYPE,
    JTC,
    control_joints,
    controllers,
    initial_positions_context,
    moveit_controllers_context,
    ros2_control_context,
    ros2_control_macro_name,
    ros2_controllers_context,
)
from setup_assist.emit.ctx_planning import (
    DEFAULT_ACCELERATION_SCALING,
    DEFAULT_ACCELERATION_TIME,
    DEFAULT_IK_TIMEOUT,
    DEFAULT_PLANNER,
    DEFAULT_SEARCH_RESOLUTION,
    DEFAULT_VELOCITY_SCALING,
    FALLBACK_VELOCITY,
    HUMBLE_REQUEST_ADAPTERS,
    JAZZY_REQUEST_ADAPTERS,
    JAZZY_RESPONSE_ADAPTERS,
    LONGEST_VALID_SEGMENT_FRACTION,
    PLANNER_PARAMS,
    joint_limits_context,
    kinematics_context,
    moveit_cpp_context,
    ompl_context,
)
from setup_assist.emit.inputs import (
    COMMAND_INTERFACES,
    LAUNCH_FILES,
    STATE_INTERFACES,
    ControllerInfo,
    PackageInputs,
    UrdfRef,
    default_package_name,
    urdf_ros2_control,
)
from setup_assist.emit.yamlfmt import yaml_scalar
from setup_assist.model import RobotModel
from setup_assist.srdf import Srdf

__all__ = [
    "COMMAND_INTERFACES",
    "DEFAULT_ACCELERATION_SCALING",
    "DEFAULT_ACCELERATION_TIME",
    "DEFAULT_IK_TIMEOUT",
    "DEFAULT_PLANNER",
    "DEFAULT_SEARCH_RESOLUTION",
    "DEFAULT_VELOCITY_SCALING",
    "FALLBACK_VELOCITY",
    "GRIPPER_ROS2_TYPE",
    "HUMBLE_REQUEST_ADAPTERS",
    "JAZZY_REQUEST_ADAPTERS",
    "JAZZY_RESPONSE_ADAPTERS",
    "JTC",
    "LAUNCH_FILES",
    "LONGEST_VALID_SEGMENT_FRACTION",
    "PLANNER_PARAMS",
    "STATE_INTERFACES",
    "ControllerInfo",
    "PackageInputs",
    "UrdfRef",
    "control_joints",
    "controllers",
    "default_package_name",
    "initial_positions_context",
    "joint_limits_context",
    "kinematics_context",
    "moveit_controllers_context",
    "moveit_cpp_context",
    "ompl_context",
    "ros2_control_context",
    "ros2_control_macro_name",
    "ros2_controllers_context",
    "urdf_ros2_control",
]


def urdf_xacro_context(inp: PackageInputs) -> dict[str, Any]:
    """``config/<robot>.urdf.xacro`` (the modified URDF moveit_configs_utils loads first)."""
    return {
        "robot_name": inp.robot_name,
        "macro_name": ros2_control_macro_name(inp.robot_name),
        "urdf_location": inp.urdf.location,
        "initial_positions_arg": inp.urdf.initial_positions_arg,
        "control": bool(control_joints(inp)),
    }


# ---------------------------------------------------------------------------------------------
# the rest


def planning_frame(srdf: Srdf, model: RobotModel) -> str:
    """MoveIt's model frame: the parent frame of a virtual joint at the root, else the root."""
    for v in srdf.virtual_joints:
        if v.child_link == model.root_link:
            return v.parent_frame
    return model.root_link


def rviz_context(inp: PackageInputs) -> dict[str, Any]:
    """``config/moveit.rviz``."""
    arms = inp.semantics.arm_groups()
    return {
        "planning_frame": planning_frame(inp.srdf, inp.model),
        "planning_group": arms[0] if arms else next(iter(inp.semantics.groups), ""),
    }


def sensors_context(inp: PackageInputs) -> dict[str, Any]:
    """``config/sensors_3d.yaml`` (only rendered when the spec names a sensor)."""
    return {
        "sensors": [{"name": s.name, "params": [(k, yaml_scalar(v)) for k, v in s.params]} for s in inp.spec.sensors]
    }


def launch_context(inp: PackageInputs, stem: str) -> dict[str, Any]:
    """One of the eight launch files."""
    return {"robot_name": inp.robot_name, "package_name": inp.package_name, "function": f"generate_{stem}_launch"}


def package_xml_context(inp: PackageInputs) -> dict[str, Any]:
    """``package.xml``: MSA's dependencies, plus the controllers' packages; warehouse_ros_mongo commented out."""
    spec = inp.spec
    deps = {
        "moveit_configs_utils",
        "robot_state_publisher",
        "rviz2",
        "rviz_common",
        "rviz_default_plugins",
        "moveit_ros_visualization",
        "moveit_ros_move_group",
        "tf2_ros",
        "controller_manager",
        "moveit_setup_assistant",
        "moveit_ros_warehouse",
        "xacro",
        "joint_state_broadcaster",
    }
    if inp.urdf.package != inp.package_name:  # not when the description is vendored
        deps.add(inp.urdf.package)
    deps.update(inp.urdf.depends)
    for c in controllers(inp):
        deps.add(c.ros2_type.split("/")[0])
    base = (
        "moveit_ros_move_group",
        "moveit_kinematics",
        "moveit_planners",
        "moveit_simple_controller_manager",
        "joint_state_publisher",
        "joint_state_publisher_gui",
        "tf2_ros",
        "xacro",
    )
    return {
        "package_name": inp.package_name,
        "version": spec.package_version or "0.3.0",
        "description": spec.description
        or f"An automatically generated package with all the configuration and launch files for using the {inp.robot_name} with the MoveIt Motion Planning Framework",
        "author_name": spec.author_name or "setup_assist user",
        "author_email": spec.author_email or "user@example.com",
        "license": spec.license or "BSD-3-Clause",
        "base_depends": base,
        "other_depends": sorted(deps - set(base)),
    }


def setup_assistant_context(inp: PackageInputs) -> dict[str, Any]:
    """``.setup_assistant`` (what MSA and moveit_configs_utils read back)."""
    spec = inp.spec
    return {
        "urdf_package": yaml_scalar(inp.urdf.package),
        "urdf_relative_path": yaml_scalar(inp.urdf.relative_path),
        "xacro_args": yaml_scalar(inp.urdf.xacro_args_text) if inp.urdf.xacro_args else None,
        "srdf_relative_path": yaml_scalar(inp.srdf_relpath),
        "author_name": yaml_scalar(spec.author_name or "setup_assist user"),
        "author_email": yaml_scalar(spec.author_email or "user@example.com"),
        "timestamp": int(inp.timestamp),
        "control_xacro": bool(control_joints(inp)),
        "command_interfaces": COMMAND_INTERFACES,
        "state_interfaces": STATE_INTERFACES,
    }


def cmake_context(inp: PackageInputs) -> dict[str, Any]:
    """``CMakeLists.txt``."""
    own = inp.urdf.package == inp.package_name and inp.urdf.relative_path.startswith("description/")
    return {"package_name": inp.package_name, "vendored": own}
