"""Contexts of the controller files: ``moveit_controllers.yaml``, ``ros2_controllers.yaml``,
``<robot>.ros2_control.xacro`` and ``initial_positions.yaml``."""

from __future__ import annotations

from typing import Any

from setup_assist.emit.inputs import COMMAND_INTERFACES, STATE_INTERFACES, ControllerInfo, PackageInputs
from setup_assist.emit.spec import ControllerSpec
from setup_assist.emit.yamlfmt import yaml_float, yaml_scalar
from setup_assist.errors import SpecError

JTC = "joint_trajectory_controller/JointTrajectoryController"
GRIPPER_ROS2_TYPE = {
    "humble": "position_controllers/GripperActionController",
    "jazzy": "parallel_gripper_action_controller/GripperActionController",
}


def _interfaces(inp: PackageInputs, joints: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Union of the joints' interfaces: the URDF's tags where present, else MSA's defaults."""
    cmd: list[str] = []
    st: list[str] = []
    for j in joints:
        c, s = inp.urdf_interfaces.get(j, (COMMAND_INTERFACES, STATE_INTERFACES))
        cmd += [x for x in c if x not in cmd]
        st += [x for x in s if x not in st]
    return tuple(cmd), tuple(st)


# ---------------------------------------------------------------------------------------------
# controllers


def controllers(inp: PackageInputs) -> tuple[ControllerInfo, ...]:
    """Controllers: one per arm group and per gripper group, then the spec's (see docs/spec.md).

    A spec controller replaces an inferred one of the same name, and any inferred one that
    drives one of its joints.
    """
    sem, spec, distro = inp.semantics, inp.spec, inp.ros_distro
    out: dict[str, ControllerInfo] = {}
    if spec.infer or not spec.controllers:
        covered: set[str] = set()
        for name, g in sem.groups.items():
            if not g.variables or (not g.is_chain and not g.is_end_effector):
                continue
            if covered & set(g.variables):
                continue
            covered |= set(g.variables)
            if g.is_end_effector and len(g.variables) == 1:
                out[f"{name}_controller"] = ControllerInfo(
                    f"{name}_controller",
                    "GripperCommand",
                    GRIPPER_ROS2_TYPE[distro],
                    g.variables,
                    "gripper_cmd",
                    True,
                    *_interfaces(inp, g.variables),
                )
            else:
                out[f"{name}_controller"] = ControllerInfo(
                    f"{name}_controller",
                    "FollowJointTrajectory",
                    JTC,
                    g.variables,
                    "follow_joint_trajectory",
                    True,
                    *_interfaces(inp, g.variables),
                )
    for c in spec.controllers:
        info = _spec_controller(inp, c)
        for k in [k for k, v in out.items() if k == c.name or set(v.joints) & set(info.joints)]:
            del out[k]
        out[c.name] = info
    return tuple(out.values())


def _spec_controller(inp: PackageInputs, c: ControllerSpec) -> ControllerInfo:
    sem, spec, model = inp.semantics, inp.spec, inp.model
    if c.group is not None:
        if c.group not in sem.groups:
            raise SpecError(
                f"controllers.{c.name}: unknown group '{c.group}'; valid: {', '.join(sem.groups)}",
                path=spec.path,
                line=c.line,
            )
        joints = sem.groups[c.group].variables
    else:
        for j in c.joints:
            if not model.has_joint(j) or not model.joint(j).is_active:
                valid = ", ".join(model.active_joint_names)
                raise SpecError(
                    f"controllers.{c.name}: '{j}' is not an active (non-mimic, moving) joint; valid: {valid}",
                    path=spec.path,
                    line=c.line,
                )
        joints = c.joints
    if not joints:
        raise SpecError(f"controllers.{c.name}: no joints to control", path=spec.path, line=c.line)
    if c.type == "GripperCommand":
        ros2 = c.ros2_type or GRIPPER_ROS2_TYPE[inp.ros_distro]
        ns = c.action_ns or "gripper_cmd"
    else:
        ros2 = c.ros2_type or JTC
        ns = c.action_ns or "follow_joint_trajectory"
    if ros2 in GRIPPER_ROS2_TYPE.values() and len(joints) != 1:
        raise SpecError(
            f"controllers.{c.name}: {ros2} drives exactly one joint, got {len(joints)} ({', '.join(joints)}); "
            "use type FollowJointTrajectory for several joints",
            path=spec.path,
            line=c.line,
        )
    return ControllerInfo(
        c.name,
        c.type,
        ros2,
        tuple(joints),
        ns,
        c.default,
        c.command_interfaces or _interfaces(inp, tuple(joints))[0],
        c.state_interfaces or _interfaces(inp, tuple(joints))[1],
    )


def moveit_controllers_context(inp: PackageInputs) -> dict[str, Any]:
    """``moveit_controllers.yaml``."""
    return {
        "trajectory_execution": [(k, yaml_scalar(v)) for k, v in inp.spec.trajectory_execution],
        "controllers": controllers(inp),
    }


def ros2_controllers_context(inp: PackageInputs) -> dict[str, Any]:
    """``ros2_controllers.yaml``; the gripper action controllers take ``joint``, not ``joints``."""
    return {
        "distro": inp.ros_distro,
        "controllers": controllers(inp),
        "gripper_types": tuple(GRIPPER_ROS2_TYPE.values()),
        "jtc": JTC,
    }


# ---------------------------------------------------------------------------------------------
# ros2_control


def control_joints(inp: PackageInputs) -> list[dict[str, Any]]:
    """Joints of ``<robot>.ros2_control.xacro``: group joints in MSA's order, then mimic joints.

    Joints the URDF already puts in a ``<ros2_control>`` tag are left out (as MSA does).
    Interfaces are the union over the controllers that drive a joint (MSA's defaults: position
    / position+velocity). Mimic joints get state interfaces only (and on Humble the ``mimic``
    parameters mock_components needs), so joint_state_broadcaster publishes them.
    """
    seen: list[str] = []
    for g in inp.semantics.groups.values():
        for j in g.variables:
            if j not in seen:
                seen.append(j)
    ifaces: dict[str, tuple[list[str], list[str]]] = {}
    for c in controllers(inp):
        for j in c.joints:
            cmd, st = ifaces.setdefault(j, ([], []))
            cmd += [x for x in c.command_interfaces if x not in cmd]
            st += [x for x in c.state_interfaces if x not in st]
    tagged = inp.urdf_interfaces
    out = []
    for j in seen:
        if j in tagged:
            continue
        cmd, st = ifaces.get(j, (list(COMMAND_INTERFACES), list(STATE_INTERFACES)))
        out.append({"name": j, "command": cmd, "state": st, "mimic": None})
    members = {j for g in inp.semantics.groups.values() for j in g.joints}
    for j in inp.model.mimic_joints:
        if j.name in members and j.name not in tagged and j.mimic is not None and j.mimic.joint in seen:
            out.append(
                {
                    "name": j.name,
                    "command": [],
                    "state": list(STATE_INTERFACES),
                    "mimic": {
                        "joint": j.mimic.joint,
                        "multiplier": yaml_float(j.mimic.multiplier),
                        "offset": yaml_float(j.mimic.offset),
                    },
                }
            )
    return out


def ros2_control_macro_name(robot_name: str) -> str:
    """The xacro macro of ``<robot>.ros2_control.xacro``: ``<robot>_ros2_control`` as MSA names it,
    made a valid xacro macro name (see :func:`setup_assist.emit.encode.macro_name`)."""
    from setup_assist.emit.encode import macro_name

    return macro_name(robot_name)


def ros2_control_context(inp: PackageInputs) -> dict[str, Any]:
    """``config/<robot>.ros2_control.xacro``."""
    return {
        "robot_name": inp.robot_name,
        "macro_name": ros2_control_macro_name(inp.robot_name),
        "joints": control_joints(inp),
        "distro": inp.ros_distro,
    }


def initial_positions_context(inp: PackageInputs) -> dict[str, Any]:
    """``initial_positions.yaml``: every ros2_control joint, sorted by name (MSA's std::map)."""
    vals = inp.initial_positions
    joints = sorted(j["name"] for j in control_joints(inp))
    return {"robot_name": inp.robot_name, "positions": [(j, yaml_float(vals.get(j, 0.0))) for j in joints]}
