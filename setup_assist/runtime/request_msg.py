"""Request files: a ``moveit_msgs/MotionPlanRequest`` in the YAML form ``ros2 action send_goal`` takes.

:func:`read_request_file` reads the file (a bare MotionPlanRequest, or a MoveGroup action goal
``{request: ..., planning_options: ...}``), checks every field against the message definitions
(unknown fields and wrong types are errors naming the field's path and line, as
``rosidl_runtime_py.set_message_fields`` refuses them), fills what is absent with the message
defaults (zeros, empty strings and lists), and turns the message into what the runtime plans
(:func:`to_plan_spec`): the start state, the goal (joint values, or a link pose from a position and
an orientation constraint), the path constraints, the pipeline, planner, time and scaling factors.

Semantics follow move_group: fields left at their defaults mean what they mean there
(``max_velocity_scaling_factor: 0`` is 1.0 in MoveIt's time parameterization, an
``allowed_planning_time`` of 0 gives the planner no time, an empty ``pipeline_id`` is the default
pipeline, ``ompl``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from setup_assist.errors import PlanningError, SetupAssistError
from setup_assist.runtime.constraints import UnsupportedRequest

F, I32, U8, U32, S, B, F32 = "float64", "int32", "uint8", "uint32", "string", "bool", "float32"
ANY = "any"  # a mapping whose content is not checked (messages the runtime ignores or refuses whole)
TIME = {"sec": I32, "nanosec": U32}
HEADER = {"stamp": TIME, "frame_id": S}
VEC3 = {"x": F, "y": F, "z": F}
QUAT = {"x": F, "y": F, "z": F, "w": F}
POSE = {"position": VEC3, "orientation": QUAT}
POSE_STAMPED = {"header": HEADER, "pose": POSE}
SOLID = {"type": U8, "dimensions": [F], "polygon": {"points": [{"x": F32, "y": F32, "z": F32}]}}
MESH = {"triangles": [{"vertex_indices": [U32]}], "vertices": [VEC3]}
BOUNDING = {"primitives": [SOLID], "primitive_poses": [POSE], "meshes": [MESH], "mesh_poses": [POSE]}
JOINT_C = {"joint_name": S, "position": F, "tolerance_above": F, "tolerance_below": F, "weight": F}
POSITION_C = {"header": HEADER, "link_name": S, "target_point_offset": VEC3, "constraint_region": BOUNDING, "weight": F}
ORIENTATION_C = {
    "header": HEADER,
    "orientation": QUAT,
    "link_name": S,
    "absolute_x_axis_tolerance": F,
    "absolute_y_axis_tolerance": F,
    "absolute_z_axis_tolerance": F,
    "parameterization": U8,
    "weight": F,
}
VISIBILITY_C = {
    "target_radius": F,
    "target_pose": POSE_STAMPED,
    "cone_sides": I32,
    "sensor_pose": POSE_STAMPED,
    "max_view_angle": F,
    "max_range_angle": F,
    "sensor_view_direction": U8,
    "weight": F,
}
CONSTRAINTS = {
    "name": S,
    "joint_constraints": [JOINT_C],
    "position_constraints": [POSITION_C],
    "orientation_constraints": [ORIENTATION_C],
    "visibility_constraints": [VISIBILITY_C],
}
JOINT_STATE = {"header": HEADER, "name": [S], "position": [F], "velocity": [F], "effort": [F]}
MULTI_DOF = {
    "header": HEADER,
    "joint_names": [S],
    "transforms": [{"translation": VEC3, "rotation": QUAT}],
    "twist": [{"linear": VEC3, "angular": VEC3}],
    "wrench": [{"force": VEC3, "torque": VEC3}],
}
ROBOT_STATE = {"joint_state": JOINT_STATE, "multi_dof_joint_state": MULTI_DOF, "attached_collision_objects": [ANY], "is_diff": B}
MOTION_PLAN_REQUEST = {
    "workspace_parameters": {"header": HEADER, "min_corner": VEC3, "max_corner": VEC3},
    "start_state": ROBOT_STATE,
    "goal_constraints": [CONSTRAINTS],
    "path_constraints": CONSTRAINTS,
    "trajectory_constraints": {"constraints": [CONSTRAINTS]},
    "reference_trajectories": [ANY],
    "pipeline_id": S,
    "planner_id": S,
    "group_name": S,
    "num_planning_attempts": I32,
    "allowed_planning_time": F,
    "max_velocity_scaling_factor": F,
    "max_acceleration_scaling_factor": F,
    "cartesian_speed_limited_link": S,
    "max_cartesian_speed": F,
}
PLANNING_OPTIONS = {
    "planning_scene_diff": ANY,
    "plan_only": B,
    "look_around": B,
    "look_around_attempts": I32,
    "max_safe_execution_cost": F,
    "replan": B,
    "replan_attempts": I32,
    "replan_delay": F,
}
MOVE_GROUP_GOAL = {"request": MOTION_PLAN_REQUEST, "planning_options": PLANNING_OPTIONS}

_INT_RANGE = {I32: (-(2**31), 2**31 - 1), U8: (0, 255), U32: (0, 2**32 - 1)}
#: pipeline_id → the runtime's pipeline
PIPELINES = {"": "ompl", "ompl": "ompl", "pilz_industrial_motion_planner": "pilz"}


def default_of(schema):
    """The message default of a schema (ROS 2: zeros, empty strings and lists, nested defaults)."""
    if isinstance(schema, dict):
        return {k: default_of(v) for k, v in schema.items()}
    if isinstance(schema, list):
        return []
    if schema == ANY:
        return {}
    return {S: "", B: False}.get(schema, 0.0 if schema in (F, F32) else 0)


def field_name(path: tuple) -> str:
    """``("goal_constraints", 0, "joint_constraints", 1, "position")`` → ``goal_constraints[0].joint_constraints[1].position``."""
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out


def _path_of(name: str) -> tuple:
    out: list = []
    for part, idx in re.findall(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]", name):
        out.append(part if part else int(idx))
    return tuple(out)


@dataclass
class RequestFile:
    """A parsed request file.

    Attributes:
        path: The file.
        msg: The MotionPlanRequest, every field present (message defaults filled in).
        prefix: ``("request",)`` when the file is a MoveGroup goal, else ``()``.
        given: Field paths the file sets (relative to ``msg``).
    """

    path: str
    msg: dict
    prefix: tuple = ()
    lines: dict = field(default_factory=dict, repr=False)
    given: set = field(default_factory=set, repr=False)

    def line(self, path: tuple) -> int | None:
        full = self.prefix + tuple(path)
        for n in range(len(full), 0, -1):
            ln = self.lines.get(full[:n])
            if ln is not None:
                return ln
        return None

    def error(self, path: tuple | str, message: str, unsupported: bool = False) -> PlanningError:
        p = _path_of(path) if isinstance(path, str) else tuple(path)
        cls = UnsupportedRequest if unsupported else PlanningError
        return cls(f"{field_name(self.prefix + p)}: {message}", path=self.path, line=self.line(p))

    def located(self, e: SetupAssistError) -> PlanningError:
        """``e`` (whose message starts with a field path) with this file and that field's line."""
        head = e.message.split(":", 1)[0]
        p = _path_of(head) if re.fullmatch(r"[A-Za-z0-9_.\[\]]+", head) else ()
        msg = f"{field_name(self.prefix)}.{e.message}" if self.prefix and p else e.message
        cls = UnsupportedRequest if isinstance(e, UnsupportedRequest) else PlanningError
        return cls(msg, path=self.path, line=self.line(p) if p else None)


def _check(doc, value, schema, path: tuple, rf: RequestFile):
    """``value`` checked against ``schema`` and completed with defaults (raises at the first error)."""
    where = field_name(rf.prefix + path)

    def err(msg: str) -> PlanningError:
        return PlanningError(f"{where}: {msg}", path=rf.path, line=rf.line(path))

    if schema == ANY:
        if not isinstance(value, dict):
            raise err("expected a mapping")
        return value
    if isinstance(schema, dict):
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise err(f"expected a mapping (a message with fields {', '.join(schema)}), got {_kind(value)}")
        out = {}
        for k, v in value.items():
            if k not in schema:
                from difflib import get_close_matches

                near = get_close_matches(str(k), list(schema), n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else f"; fields: {', '.join(schema)}"
                raise PlanningError(
                    f"{field_name(rf.prefix + path + (k,))}: unknown field{hint}", path=rf.path, line=rf.line(path + (k,))
                )
            rf.given.add(path + (k,))
            out[k] = _check(doc, v, schema[k], path + (k,), rf)
        for k, sub in schema.items():
            if k not in out:
                out[k] = default_of(sub)
        return out
    if isinstance(schema, list):
        if not isinstance(value, list):
            raise err(f"expected a list, got {_kind(value)}")
        return [_check(doc, v, schema[0], path + (i,), rf) for i, v in enumerate(value)]
    if schema in (F, F32):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise err(f"expected a number, got {_kind(value)}")
        if not np.isfinite(value):
            raise err(f"expected a finite number, got {value}")
        return float(value)
    if schema in _INT_RANGE:
        if isinstance(value, bool) or not isinstance(value, int):
            raise err(f"expected an integer, got {_kind(value)}")
        lo, hi = _INT_RANGE[schema]
        if not lo <= value <= hi:
            raise err(f"{value} is out of the range of {schema} [{lo}, {hi}]")
        return value
    if schema == S:
        if not isinstance(value, str):
            raise err(f"expected a string, got {_kind(value)}")
        return value
    if schema == B:
        if not isinstance(value, bool):
            raise err(f"expected true or false, got {_kind(value)}")
        return value
    raise AssertionError(schema)


def _kind(v) -> str:
    if v is None:
        return "nothing (null)"
    if isinstance(v, bool):
        return f"a boolean ({v})"
    if isinstance(v, (int, float)):
        return f"a number ({v})"
    if isinstance(v, str):
        return f"a string ({v!r})" if len(v) < 40 else "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


def parse_request_text(text: str, path: str) -> RequestFile:
    """Parse a request file's text (``path`` is used in messages).

    Raises:
        PlanningError: invalid YAML, unknown field, wrong type (with the field's path and line).
    """
    from setup_assist.runtime.yamlsrc import parse_yaml_text

    try:
        doc = parse_yaml_text(text, path)
    except SetupAssistError as e:
        raise PlanningError(f"not a valid YAML request file: {e.message}", path=path, line=e.line) from None
    data = doc.data
    rf = RequestFile(path=path, msg={}, lines=dict(doc.lines))
    if data is None:
        raise PlanningError("the request file is empty (expected a moveit_msgs/MotionPlanRequest)", path=path)
    if not isinstance(data, dict):
        raise PlanningError(f"expected a moveit_msgs/MotionPlanRequest mapping, got {_kind(data)}", path=path, line=1)
    if "request" in data and set(data) <= set(MOVE_GROUP_GOAL):  # a MoveGroup action goal
        rf.prefix = ("request",)
        if "planning_options" in data:
            tmp = RequestFile(path=path, msg={}, lines=rf.lines)
            _check(doc, data["planning_options"], PLANNING_OPTIONS, ("planning_options",), tmp)
        data = data["request"]
    rf.msg = _check(doc, data, MOTION_PLAN_REQUEST, (), rf)
    for k, v in doc.duplicates:
        raise PlanningError(f"{field_name(k)}: given twice (the last one would silently win)", path=path, line=v)
    return rf


def read_request_file(path: str | Path) -> RequestFile:
    """Read a request file (see :func:`parse_request_text`)."""
    from setup_assist.readers import read_text_capped

    p = Path(path)
    if not p.is_file():
        raise PlanningError("request file not found", path=str(p))
    text = read_text_capped(p, what="request file", kind="yaml", error=PlanningError, errors="strict")
    return parse_request_text(text, str(p))


# ---------------------------------------------------------------------------------------------
# the message → what the runtime plans


@dataclass(frozen=True)
class PlanSpec:
    """What a request file asks for, resolved against a planning model.

    Attributes:
        request: The :class:`~setup_assist.runtime.request.PlanRequest`.
        pipeline: ``ompl`` or ``pilz``; ``planner``: the planner id (None: the pipeline's default).
        time: Allowed planning time [s]; ``attempts``: num_planning_attempts (at least 1).
        velocity_scaling, acceleration_scaling: As MoveIt applies them (1.0 for 0 or out of (0, 1]).
        notes: What was read differently from the file's literal values, as MoveIt does.
    """

    request: object
    pipeline: str
    planner: str | None
    time: float
    attempts: int
    velocity_scaling: float
    acceleration_scaling: float
    notes: tuple[str, ...] = ()
    file: str = ""


def to_plan_spec(pm, rf: RequestFile) -> PlanSpec:
    """Resolve a parsed request against ``pm``.

    Raises:
        PlanningError: what move_group would refuse (unknown group, joint, link or frame; no goal;
            a planning time of 0; an unsupported pipeline) and what the bundled runtime does not
            support, each with the file, line and field.
    """
    try:
        return _to_plan_spec(pm, rf)
    except PlanningError as e:
        if e.path is not None:
            raise
        raise rf.located(e) from None


def _to_plan_spec(pm, rf: RequestFile) -> PlanSpec:
    from setup_assist.runtime.constraints import configure_constraints
    from setup_assist.runtime.request import PlanRequest

    m = rf.msg
    notes: list[str] = []
    group = m["group_name"]
    if not group:
        raise rf.error("group_name", "empty: move_group cannot plan without a planning group")
    if group not in pm.groups:
        raise rf.error("group_name", f"unknown planning group '{group}'; groups: {', '.join(sorted(pm.groups)) or '(none)'}")
    pid = m["pipeline_id"]
    if pid not in PIPELINES:
        raise rf.error(
            "pipeline_id",
            f"'{pid}': the bundled runtime plans with 'ompl' and 'pilz_industrial_motion_planner' only",
            unsupported=True,
        )
    pipeline = PIPELINES[pid]
    planner = m["planner_id"] or None
    if planner and planner.startswith(f"{group}[") and planner.endswith("]"):
        planner = planner[len(group) + 1 : -1]  # MoveIt's "group[config]" form
    t = m["allowed_planning_time"]
    if t <= 0:
        raise rf.error(
            "allowed_planning_time",
            f"{t:g} (the message default when the field is left out): move_group's planner gets no time and "
            "fails; set it (MoveGroupInterface sends 5.0)",
        )
    attempts = max(1, int(m["num_planning_attempts"]))
    scal = []
    for k in ("max_velocity_scaling_factor", "max_acceleration_scaling_factor"):
        v = m[k]
        if not 0.0 < v <= 1.0:
            notes.append(f"{k} {v:g} is outside (0, 1]: MoveIt's time parameterization uses 1.0")
            v = 1.0
        scal.append(v)
    if m["trajectory_constraints"]["constraints"]:
        raise rf.error("trajectory_constraints", "trajectory constraints are not supported by the bundled runtime (OMPL ignores them; only CHOMP/STOMP read them)", unsupported=True)
    if m["max_cartesian_speed"] > 0:
        notes.append("max_cartesian_speed is applied only by the LimitMaxCartesianLinkSpeed adapter: ignored here")
    start = _start_state(pm, rf, group)
    goals = m["goal_constraints"]
    if not goals:
        raise rf.error("goal_constraints", "empty: a MotionPlanRequest needs at least one goal")
    if len(goals) > 1 and pipeline == "ompl":
        notes.append(f"goal_constraints has {len(goals)} entries: the first is planned to (MoveIt takes any of them)")
    if pipeline == "pilz" and len(goals) != 1:
        raise rf.error("goal_constraints", f"Exactly one goal constraint required, but {len(goals)} goal constraints given (Pilz)")
    goal_c = configure_constraints(pm, goals[0], "goal_constraints[0]")
    path_c = configure_constraints(pm, m["path_constraints"], "path_constraints")
    notes += list(goal_c.notes) + list(path_c.notes)
    goal, goal_pose, ik_link = _goal(pm, rf, group, goals[0], start)
    if goal is not None:  # the targets as MoveIt configures them (continuous wrapped, onto a bound)
        goal = {c.joint: c.position for c in goal_c.joint}
    aux, aux_kind = None, "interim"
    if pipeline == "pilz" and (planner or "").upper() == "CIRC":
        aux, aux_kind = _circ_aux(pm, rf, m["path_constraints"], start)
        path_c = None  # CIRC reads its interim/center point from the path constraints
    req = PlanRequest(
        group=group,
        start=start or None,
        goal=goal,
        goal_pose=goal_pose,
        ik_link=ik_link,
        aux_point=aux,
        aux_kind=aux_kind,
        path_constraints=path_c if path_c else None,
        goal_constraints=goal_c,
    )
    return PlanSpec(req, pipeline, planner, float(t), attempts, scal[0], scal[1], tuple(notes), rf.path)


def _start_state(pm, rf: RequestFile, group: str) -> dict:
    st = rf.msg["start_state"]
    js = st["joint_state"]
    if st["attached_collision_objects"]:
        raise rf.error("start_state.attached_collision_objects", "attached objects in a request file are not supported (use --scene)", unsupported=True)
    if st["multi_dof_joint_state"]["joint_names"]:
        raise rf.error("start_state.multi_dof_joint_state", "multi-DOF joint states are not supported by the bundled runtime", unsupported=True)
    names, pos = js["name"], js["position"]
    if len(names) != len(pos):
        raise rf.error("start_state.joint_state.position", f"{len(pos)} positions for {len(names)} names (MoveIt refuses the state)")
    active = set(pm.model.active_joint_names)
    out = {}
    for i, (n, v) in enumerate(zip(names, pos)):
        if n in active:
            out[n] = v
        elif not pm.model.has_joint(n):
            raise rf.error(("start_state", "joint_state", "name", i), f"the robot has no joint '{n}'")
    return out


def _goal(pm, rf: RequestFile, group: str, gc: dict, start: dict):
    """``(joint goal dict | None, pose (4, 4) | None, link | None)`` of one goal Constraints."""
    from setup_assist.runtime.constraints import pose_from_msg, resolve_frame

    jc, pc, oc = gc["joint_constraints"], gc["position_constraints"], gc["orientation_constraints"]
    g = pm.group(group)
    if jc and not (pc or oc):
        out = {}
        for i, c in enumerate(jc):
            if c["joint_name"] not in g.variables:
                raise rf.error(("goal_constraints", 0, "joint_constraints", i, "joint_name"), f"Joint \"{c['joint_name']}\" does not belong to group \"{group}\"")
            out[c["joint_name"]] = c["position"]
        return out, None, None
    if jc:
        raise rf.error("goal_constraints[0]", "joint constraints together with position/orientation constraints in one goal are not supported by the bundled runtime", unsupported=True)
    if len(pc) != 1 or len(oc) != 1 or pc[0]["link_name"] != oc[0]["link_name"]:
        raise rf.error(
            "goal_constraints[0]",
            "a pose goal needs one position and one orientation constraint on the same link (the bundled runtime's IK "
            "places a full pose; MoveIt also samples position-only or orientation-only goals)",
            unsupported=True,
        )
    p, o = pc[0], oc[0]
    link = p["link_name"]
    if not pm.model.has_link(link):
        raise rf.error("goal_constraints[0].position_constraints[0].link_name", f"the robot has no link '{link}'")
    prims = p["constraint_region"]["primitive_poses"]
    if not prims:
        raise rf.error("goal_constraints[0].position_constraints[0].constraint_region.primitive_poses", "Primitive pose in position constraints of goal missing")
    base = pm.start_state()
    names = pm.model.active_joint_names
    for j, v in start.items():
        base[names.index(j)] = v
    T_base = pm.kin.forward(base[None])[0]

    def frame_pose(c, where):
        fi, _ = resolve_frame(pm, c["header"]["frame_id"], where) if c["header"]["frame_id"] else (None, "")
        return np.eye(4) if fi is None else T_base[fi]

    Tp = frame_pose(p, "goal_constraints[0].position_constraints[0]") @ pose_from_msg(prims[0])
    q = o["orientation"]
    To = frame_pose(o, "goal_constraints[0].orientation_constraints[0]") @ pose_from_msg(
        {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": q}
    )
    T = np.eye(4)
    T[:3, :3] = To[:3, :3]
    off = p["target_point_offset"]
    T[:3, 3] = Tp[:3, 3] - T[:3, :3] @ np.array([off["x"], off["y"], off["z"]])
    return None, T, link


def _circ_aux(pm, rf: RequestFile, pc: dict, start: dict):
    """Pilz CIRC's interim or center point from ``path_constraints`` (in the planning frame)."""
    from setup_assist.runtime.constraints import resolve_frame

    name = pc["name"]
    if name not in ("interim", "center"):
        raise rf.error(
            "path_constraints.name",
            f"No path constraint named \"interim\" or \"center\" found (found \"req.path_constraints.name\": \"{name}\") (Pilz CIRC)",
        )
    if len(pc["position_constraints"]) != 1:
        raise rf.error("path_constraints.position_constraints", "Exactly one position constraint required (Pilz CIRC)")
    prims = pc["position_constraints"][0]["constraint_region"]["primitive_poses"]
    if len(prims) != 1:
        raise rf.error("path_constraints.position_constraints[0].constraint_region.primitive_poses", "Exactly one primitive pose required (Pilz CIRC)")
    p = prims[0]["position"]
    point = np.array([p["x"], p["y"], p["z"]])
    frame = pc["position_constraints"][0]["header"]["frame_id"]
    fi, _ = resolve_frame(pm, frame, "path_constraints.position_constraints[0]") if frame else (None, "")
    if fi is not None:  # a robot link: its pose at the start state
        q = pm.start_state()
        names = pm.model.active_joint_names
        for j, v in start.items():
            q[names.index(j)] = v
        T = pm.kin.forward(q[None])[0, fi]
        point = T[:3, :3] @ point + T[:3, 3]
    return point, name
