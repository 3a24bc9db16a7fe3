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
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from setup_assist.emit.semantics import KDL, Semantics
from setup_assist.emit.spec import OMPL_PLANNERS, ControllerSpec, Spec
from setup_assist.emit.yamlfmt import yaml_float, yaml_scalar
from setup_assist.errors import SpecError
from setup_assist.model import RobotModel
from setup_assist.names import file_component
from setup_assist.srdf import Srdf

DEFAULT_SEARCH_RESOLUTION = 0.005
DEFAULT_IK_TIMEOUT = 0.005
DEFAULT_VELOCITY_SCALING = 0.1
DEFAULT_ACCELERATION_SCALING = 0.1
#: Default acceleration limit = max_velocity / this time [s] (full speed after one second).
DEFAULT_ACCELERATION_TIME = 1.0
#: Velocity limit written for joints whose URDF velocity is 0 or absent (MSA writes
#: ``has_velocity_limits: false``, and such a joint cannot be time-parameterized) [rad/s], [m/s].
FALLBACK_VELOCITY = {"revolute": 1.0, "continuous": 1.0, "prismatic": 0.1}
DEFAULT_PLANNER = "RRTConnect"
LONGEST_VALID_SEGMENT_FRACTION = 0.005
COMMAND_INTERFACES = ("position",)
STATE_INTERFACES = ("position", "velocity")
JTC = "joint_trajectory_controller/JointTrajectoryController"
GRIPPER_ROS2_TYPE = {
    "humble": "position_controllers/GripperActionController",
    "jazzy": "parallel_gripper_action_controller/GripperActionController",
}
#: Launch bundles of MSA, in its order: file stem → moveit_configs_utils function.
LAUNCH_FILES = (
    "rsp",
    "moveit_rviz",
    "move_group",
    "static_virtual_joint_tfs",
    "spawn_controllers",
    "demo",
    "setup_assistant",
    "warehouse_db",
)


@dataclass(frozen=True)
class UrdfRef:
    """How the package refers to the robot description.

    Attributes:
        package: ROS package holding the file (None when it is not inside a package).
        relative_path: Path inside that package (the absolute path when ``package`` is None).
        xacro_args: ``(name, value)`` pairs recorded in ``.setup_assistant``.
    """

    package: str | None
    relative_path: str
    xacro_args: tuple[tuple[str, str], ...] = ()

    @property
    def location(self) -> str:
        """``$(find pkg)/rel/path`` or the absolute path, as xacro includes it."""
        return f"$(find {self.package})/{self.relative_path}" if self.package else self.relative_path

    @property
    def xacro_args_text(self) -> str:
        """``a:=1 b:=2`` (what ``.setup_assistant`` stores)."""
        return " ".join(f"{k}:={v}" for k, v in self.xacro_args)


@dataclass(frozen=True)
class ControllerInfo:
    """A controller as both YAML files describe it."""

    name: str
    moveit_type: str  # FollowJointTrajectory | GripperCommand
    ros2_type: str
    joints: tuple[str, ...]
    action_ns: str
    default: bool
    command_interfaces: tuple[str, ...]
    state_interfaces: tuple[str, ...]


@dataclass(frozen=True)
class PackageInputs:
    """Everything :func:`setup_assist.emit.render.render_config` needs; rendering is pure in these.

    Attributes:
        model: The robot.
        semantics: Groups, poses, end effectors, virtual/passive joints.
        srdf: The complete SRDF (semantics plus the ACM).
        spec: The spec (empty without ``--spec``).
        ros_distro: ``humble`` or ``jazzy``.
        package_name: The config package's name.
        urdf: How to find the robot description.
        timestamp: ``generated_timestamp`` of ``.setup_assistant`` [s since epoch].
        initial_positions: ``{joint: value}`` for ``initial_positions.yaml`` (home pose).
    """

    model: RobotModel
    semantics: Semantics
    srdf: Srdf
    spec: Spec
    ros_distro: str
    package_name: str
    urdf: UrdfRef
    timestamp: int
    initial_positions: dict[str, float] = field(default_factory=dict)

    @property
    def robot_name(self) -> str:
        """The URDF robot name (file names and ``MoveItConfigsBuilder``'s first argument)."""
        return self.model.name

    @property
    def srdf_relpath(self) -> str:
        """``config/<robot>.srdf``."""
        return "config/" + file_component(self.robot_name, what="robot name", suffix=".srdf")

    @cached_property
    def urdf_interfaces(self) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
        """``{joint: (command, state)}`` interfaces of the URDF's own ``<ros2_control>`` tags."""
        return urdf_ros2_control(self.model)

    @property
    def passive(self) -> frozenset[str]:
        """Passive joint names."""
        return frozenset(p.name for p in self.srdf.passive_joints)


def urdf_ros2_control(model: RobotModel) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Joints that already have a ``<ros2_control>`` entry in the URDF, with their interfaces.

    MoveIt's assistant leaves those joints alone (no fake-hardware entry: a joint must belong to
    one hardware system only) and takes their controller interfaces from these tags.
    """
    from lxml import etree

    try:
        root = etree.fromstring(model.urdf_xml.encode("utf-8"))
    except etree.XMLSyntaxError:
        return {}
    out: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {}
    for rc in root.findall("ros2_control"):
        for j in rc.findall("joint"):
            name = j.get("name")
            if name:
                cmd = tuple(x.get("name") for x in j.findall("command_interface") if x.get("name"))
                st = tuple(x.get("name") for x in j.findall("state_interface") if x.get("name"))
                out[name] = (cmd, st)
    return out


def _interfaces(inp: PackageInputs, joints: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Union of the joints' interfaces: the URDF's tags where present, else MSA's defaults."""
    cmd: list[str] = []
    st: list[str] = []
    for j in joints:
        c, s = inp.urdf_interfaces.get(j, (COMMAND_INTERFACES, STATE_INTERFACES))
        cmd += [x for x in c if x not in cmd]
        st += [x for x in s if x not in st]
    return tuple(cmd), tuple(st)


def default_package_name(robot_name: str) -> str:
    """``<robot>_moveit_config`` made a valid ROS package name (lower case, ``_``)."""
    base = re.sub(r"[^a-z0-9_]+", "_", robot_name.lower()).strip("_") or "robot"
    if not base[0].isalpha():
        base = "robot_" + base
    return f"{base}_moveit_config"


# ---------------------------------------------------------------------------------------------
# config/kinematics.yaml


def kinematics_context(inp: PackageInputs) -> dict[str, Any]:
    """One entry per group with a solver, sorted by group name (MSA's std::map order)."""
    specs = {k.group: k for k in inp.spec.kinematics}
    for g in specs:
        if g not in inp.semantics.groups:
            raise SpecError(
                f"kinematics: unknown group '{g}'; valid: {', '.join(inp.semantics.groups)}",
                path=inp.spec.path,
                line=specs[g].line,
            )
    entries = []
    for name in sorted(inp.semantics.groups):
        info = inp.semantics.groups[name]
        ks = specs.get(name)
        solver = (
            ks.solver
            if ks is not None
            else (KDL if info.is_chain and not info.is_end_effector and info.variables else None)
        )
        if not solver or solver == "None":
            continue
        entries.append(
            {
                "name": name,
                "solver": solver,
                "search_resolution": yaml_float(
                    ks.search_resolution if ks and ks.search_resolution else DEFAULT_SEARCH_RESOLUTION
                ),
                "timeout": yaml_float(ks.timeout if ks and ks.timeout else DEFAULT_IK_TIMEOUT),
                "attempts": ks.attempts if ks else None,
                "parameters": [(k, yaml_scalar(v)) for k, v in (ks.parameters if ks else ())],
            }
        )
    return {"groups": entries}


# ---------------------------------------------------------------------------------------------
# config/joint_limits.yaml


def joint_limits_context(inp: PackageInputs) -> dict[str, Any]:
    """Every single-variable joint of every group (incl. mimic, passive), sorted by name."""
    model, spec = inp.model, inp.spec
    names = sorted({j for g in inp.semantics.groups.values() for j in g.single_dof})
    acc = dict(spec.max_acceleration)
    vel = dict(spec.max_velocity)
    for kind, d in (("max_acceleration", acc), ("max_velocity", vel)):
        for j in d:
            if j not in names:
                raise SpecError(
                    f"joint_limits.{kind}: '{j}' is not a moving joint of any group; valid: {', '.join(names)}",
                    path=spec.path,
                )
    joints = []
    any_default = any_default_velocity = False
    for n in names:
        j = model.joint(n)
        urdf_v = j.limit.velocity if j.limit is not None else float("inf")
        v = vel.get(n, urdf_v)
        v_note = ""
        if not (v == v and 0.0 < v < float("inf")):  # 0, missing (inf) or NaN
            v = FALLBACK_VELOCITY[j.type]
            v_note = "  # no velocity limit in the URDF: default, see above"
            any_default_velocity = True
        if n in acc:
            a, note = acc[n], ""
        elif spec.default_max_acceleration is not None:
            a, note = spec.default_max_acceleration, "  # spec default_max_acceleration"
        else:
            a = v / DEFAULT_ACCELERATION_TIME
            note = "  # default, see above: replace with the real limit"
            any_default = True
        joints.append(
            {
                "name": n,
                "has_velocity_limits": "true",
                "max_velocity": yaml_float(v),
                "max_acceleration": yaml_float(a),
                "note": note,
                "velocity_note": v_note,
            }
        )
    return {
        "velocity_scaling": yaml_float(spec.velocity_scaling or DEFAULT_VELOCITY_SCALING),
        "acceleration_scaling": yaml_float(spec.acceleration_scaling or DEFAULT_ACCELERATION_SCALING),
        "joints": joints,
        "any_default": any_default,
        "any_default_velocity": any_default_velocity,
        "fallback_velocity": {k: yaml_float(v) for k, v in FALLBACK_VELOCITY.items()},
        "acceleration_time": yaml_float(DEFAULT_ACCELERATION_TIME),
    }


# ---------------------------------------------------------------------------------------------
# config/ompl_planning.yaml

#: ``moveit_configs_utils/default_configs/ompl_defaults.yaml`` parameters per planner, as
#: YAML text that PyYAML reads as numbers (10e-10 → 1.0e-09, 1e300 → 1.0e+300).
PLANNER_PARAMS: dict[str, tuple[tuple[str, str], ...]] = {
    "AnytimePathShortening": (
        ("shortcut", "1"),
        ("hybridize", "1"),
        ("max_hybrid_paths", "24"),
        ("num_planners", "4"),
        ("planners", '""'),
    ),
    "SBL": (("range", "0.0"),),
    "EST": (("range", "0.0"), ("goal_bias", "0.05")),
    "LBKPIECE": (("range", "0.0"), ("border_fraction", "0.9"), ("min_valid_path_fraction", "0.5")),
    "BKPIECE": (
        ("range", "0.0"),
        ("border_fraction", "0.9"),
        ("failed_expansion_score_factor", "0.5"),
        ("min_valid_path_fraction", "0.5"),
    ),
    "KPIECE": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("border_fraction", "0.9"),
        ("failed_expansion_score_factor", "0.5"),
        ("min_valid_path_fraction", "0.5"),
    ),
    "RRT": (("range", "0.0"), ("goal_bias", "0.05")),
    "RRTConnect": (("range", "0.0"),),
    "RRTstar": (("range", "0.0"), ("goal_bias", "0.05"), ("delay_collision_checking", "1")),
    "TRRT": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("max_states_failed", "10"),
        ("temp_change_factor", "2.0"),
        ("min_temperature", "1.0e-09"),
        ("init_temperature", "1.0e-05"),
        ("frountier_threshold", "0.0"),
        ("frountierNodeRatio", "0.1"),
        ("k_constant", "0.0"),
    ),
    "PRM": (("max_nearest_neighbors", "10"),),
    "PRMstar": (),
    "FMT": (
        ("num_samples", "1000"),
        ("radius_multiplier", "1.1"),
        ("nearest_k", "1"),
        ("cache_cc", "1"),
        ("heuristics", "0"),
        ("extended_fmt", "1"),
    ),
    "BFMT": (
        ("num_samples", "1000"),
        ("radius_multiplier", "1.0"),
        ("nearest_k", "1"),
        ("balanced", "0"),
        ("optimality", "1"),
        ("heuristics", "1"),
        ("cache_cc", "1"),
        ("extended_fmt", "1"),
    ),
    "PDST": (),
    "STRIDE": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("use_projected_distance", "0"),
        ("degree", "16"),
        ("max_degree", "18"),
        ("min_degree", "12"),
        ("max_pts_per_leaf", "6"),
        ("estimated_dimension", "0.0"),
        ("min_valid_path_fraction", "0.2"),
    ),
    "BiTRRT": (
        ("range", "0.0"),
        ("temp_change_factor", "0.1"),
        ("init_temperature", "100"),
        ("frountier_threshold", "0.0"),
        ("frountier_node_ratio", "0.1"),
        ("cost_threshold", "1.0e+300"),
    ),
    "LBTRRT": (("range", "0.0"), ("goal_bias", "0.05"), ("epsilon", "0.4")),
    "BiEST": (("range", "0.0"),),
    "ProjEST": (("range", "0.0"), ("goal_bias", "0.05")),
    "LazyPRM": (("range", "0.0"),),
    "LazyPRMstar": (),
    "SPARS": (
        ("stretch_factor", "3.0"),
        ("sparse_delta_fraction", "0.25"),
        ("dense_delta_fraction", "0.001"),
        ("max_failures", "1000"),
    ),
    "SPARStwo": (
        ("stretch_factor", "3.0"),
        ("sparse_delta_fraction", "0.25"),
        ("dense_delta_fraction", "0.001"),
        ("max_failures", "5000"),
    ),
}
assert tuple(PLANNER_PARAMS) == OMPL_PLANNERS

HUMBLE_REQUEST_ADAPTERS = (
    "default_planner_request_adapters/AddTimeOptimalParameterization",
    "default_planner_request_adapters/ResolveConstraintFrames",
    "default_planner_request_adapters/FixWorkspaceBounds",
    "default_planner_request_adapters/FixStartStateBounds",
    "default_planner_request_adapters/FixStartStateCollision",
    "default_planner_request_adapters/FixStartStatePathConstraints",
)
JAZZY_REQUEST_ADAPTERS = (
    "default_planning_request_adapters/ResolveConstraintFrames",
    "default_planning_request_adapters/ValidateWorkspaceBounds",
    "default_planning_request_adapters/CheckStartStateBounds",
    "default_planning_request_adapters/CheckStartStateCollision",
)
JAZZY_RESPONSE_ADAPTERS = (
    "default_planning_response_adapters/AddTimeOptimalParameterization",
    "default_planning_response_adapters/ValidateSolution",
    "default_planning_response_adapters/DisplayMotionPath",
)


def ompl_context(inp: PackageInputs) -> dict[str, Any]:
    """Pipeline block for the distro, every planner config, and per-group settings."""
    spec = inp.spec
    planners = spec.planners or OMPL_PLANNERS
    pg = {p.group: p for p in spec.planner_groups}
    for g, p in pg.items():
        if g not in inp.semantics.groups:
            raise SpecError(
                f"planning.groups: unknown group '{g}'; valid: {', '.join(inp.semantics.groups)}",
                path=spec.path,
                line=p.line,
            )
    groups = []
    for name, info in inp.semantics.groups.items():
        if not info.variables:
            continue
        p = pg.get(name)
        default = (p.default_planner if p and p.default_planner else None) or spec.default_planner or DEFAULT_PLANNER
        listed = (p.planners if p and p.planners else None) or planners
        if default not in listed:
            listed = (default, *listed)
        proj = p.projection_evaluator if p and p.projection_evaluator else f"joints({','.join(info.variables[:2])})"
        lvsf = (
            p.longest_valid_segment_fraction
            if p and p.longest_valid_segment_fraction
            else LONGEST_VALID_SEGMENT_FRACTION
        )
        groups.append(
            {
                "name": name,
                "default_planner": default,
                "planners": list(listed),
                "projection_evaluator": yaml_scalar(proj),
                "longest_valid_segment_fraction": yaml_float(lvsf),
            }
        )
    return {
        "distro": inp.ros_distro,
        "humble_request_adapters": HUMBLE_REQUEST_ADAPTERS,
        "request_adapters": JAZZY_REQUEST_ADAPTERS,
        "response_adapters": JAZZY_RESPONSE_ADAPTERS,
        "planner_configs": [(n, PLANNER_PARAMS[n]) for n in OMPL_PLANNERS],
        "groups": groups,
    }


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


def urdf_xacro_context(inp: PackageInputs) -> dict[str, Any]:
    """``config/<robot>.urdf.xacro`` (the modified URDF moveit_configs_utils loads first)."""
    return {
        "robot_name": inp.robot_name,
        "macro_name": ros2_control_macro_name(inp.robot_name),
        "urdf_location": inp.urdf.location,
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
    if inp.urdf.package:
        deps.add(inp.urdf.package)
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
        "urdf_package": yaml_scalar(inp.urdf.package or ""),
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
    return {"package_name": inp.package_name}
