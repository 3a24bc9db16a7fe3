"""Reading the spec file's sections: typed access with located messages, one reader per section.

:func:`~setup_assist.emit.spec.parse_spec` calls these; each checks keys, types and values and
raises a :class:`~setup_assist.errors.SpecError` with the file and line, saying what is valid.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

from setup_assist.emit.spec_types import (
    CONTROLLER_TYPES,
    INTERFACES,
    OMPL_PLANNERS,
    SENSOR_TYPES,
    VIRTUAL_JOINT_TYPES,
    ControllerSpec,
    EndEffectorSpec,
    GroupSpec,
    KinematicsSpec,
    PlannerGroupSpec,
    PoseSpec,
    SensorSpec,
    VirtualJointSpec,
)
from setup_assist.emit.spec_yaml import _line, _Map, _Seq
from setup_assist.errors import SpecError

# ---------------------------------------------------------------------------------------------
# helpers producing good messages


def valid_list(names: Iterable[str], limit: int = 30) -> str:
    """``a, b, c`` (at most ``limit`` names, then ``... (N more)``)."""
    names = list(names)
    if not names:
        return "(none)"
    head = ", ".join(names[:limit])
    return head + (f", ... ({len(names) - limit} more)" if len(names) > limit else "")


def unknown_name_message(kind: str, name: str, valid: Iterable[str]) -> str:
    """``unknown joint 'x' (did you mean 'y'?); valid: ...``."""
    valid = list(valid)
    close = difflib.get_close_matches(str(name), valid, n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return f"unknown {kind} '{name}'{hint}; valid: {valid_list(valid)}"


class _Reader:
    """Typed access to the parsed YAML, raising located :class:`SpecError`."""

    def __init__(self, path: str | None):
        self.path = path

    def err(self, msg: str, line: int | None) -> SpecError:
        return SpecError(msg, path=self.path, line=line)

    def mapping(self, v: Any, where: str, line: int | None) -> Mapping:
        if v is None:
            return _Map()
        if not isinstance(v, dict):
            raise self.err(f"{where} must be a mapping, got {type(v).__name__}", line)
        return v

    def keys(self, m: Mapping, valid: tuple[str, ...], where: str) -> None:
        for k in m:
            if k not in valid:
                raise self.err(f"{where}: {unknown_name_message('key', k, valid)}", _line(m, k))

    def string(self, v: Any, where: str, line: int | None, *, allow_none: bool = False) -> str | None:
        if v is None and allow_none:
            return None
        if isinstance(v, bool) or not isinstance(v, (str, int, float)) or v == "":
            raise self.err(f"{where} must be a non-empty string, got {v!r}", line)
        return str(v)

    def number(
        self,
        v: Any,
        where: str,
        line: int | None,
        *,
        positive: bool = False,
        lo: float | None = None,
        hi: float | None = None,
    ) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.err(f"{where} must be a number, got {v!r}", line)
        x = float(v)
        if x != x or x in (float("inf"), float("-inf")):
            raise self.err(f"{where} must be finite, got {v!r}", line)
        if positive and x <= 0:
            raise self.err(f"{where} must be > 0, got {v!r}", line)
        if lo is not None and x < lo or hi is not None and x > hi:
            raise self.err(f"{where} must be within [{lo}, {hi}], got {v!r}", line)
        return x

    def boolean(self, v: Any, where: str, line: int | None) -> bool:
        if not isinstance(v, bool):
            raise self.err(f"{where} must be true or false, got {v!r}", line)
        return v

    def strings(self, v: Any, where: str, line: int | None) -> tuple[str, ...]:
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list):
            raise self.err(f"{where} must be a list of names, got {type(v).__name__}", line)
        lines = getattr(v, "item_lines", [line] * len(v))
        out = tuple(self.string(x, f"{where}[{i}]", ln) for i, (x, ln) in enumerate(zip(v, lines)))
        dup = {x for x in out if out.count(x) > 1}
        if dup:
            raise self.err(f"{where}: duplicate entries {sorted(dup)}", line)
        return out  # type: ignore[return-value]

    def choice(self, v: Any, where: str, line: int | None, valid: tuple[str, ...]) -> str:
        s = self.string(v, where, line)
        if s not in valid:
            raise self.err(f"{where}: {unknown_name_message('value', s, valid)}", line)
        return s  # type: ignore[return-value]

    def named_entries(self, v: Any, where: str, line: int | None) -> list[tuple[str, Mapping, int | None]]:
        """A mapping ``name: {...}`` (or a list of mappings with ``name``) → [(name, body, line)]."""
        out: list[tuple[str, Mapping, int | None]] = []
        if v is None:
            return out
        if isinstance(v, list):
            for i, item in enumerate(v):
                ln = v.item_lines[i] if isinstance(v, _Seq) else line
                item = self.mapping(item, f"{where}[{i}]", ln)
                if "name" not in item:
                    raise self.err(f"{where}[{i}] needs a 'name'", ln)
                name = self.string(item["name"], f"{where}[{i}].name", ln)
                body = _Map({k: x for k, x in item.items() if k != "name"})
                body.line = _line(item)
                body.key_lines = getattr(item, "key_lines", {})
                out.append((name, body, ln))  # type: ignore[arg-type]
        elif isinstance(v, dict):
            for k, body in v.items():
                name = self.string(k, f"{where} name", _line(v, k))
                out.append((name, self.mapping(body, f"{where}.{k}", _line(v, k)), _line(v, k)))  # type: ignore[arg-type]
        else:
            raise self.err(f"{where} must be a mapping of name → settings, got {type(v).__name__}", line)
        names = [n for n, _, _ in out]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise self.err(f"{where}: duplicate names {dup}", line)
        return out


def _check_package_name(r: _Reader, name: str, line: int | None) -> None:
    import re

    if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise r.err(
            f"package.name {name!r} is not a valid ROS package name (REP 144: lower-case letters, digits and '_', starting with a letter)",
            line,
        )


def _groups(r: _Reader, top: Mapping) -> Iterable[GroupSpec]:
    for name, body, ln in r.named_entries(top.get("groups"), "groups", _line(top, "groups")):
        r.keys(body, ("chain", "joints", "links", "subgroups"), f"groups.{name}")
        chain = None
        if "chain" in body:
            c = body["chain"]
            cl = _line(body, "chain")
            if isinstance(c, list) and len(c) == 2:
                chain = (r.string(c[0], f"groups.{name}.chain[0]", cl), r.string(c[1], f"groups.{name}.chain[1]", cl))
            else:
                cm = r.mapping(c, f"groups.{name}.chain", cl)
                r.keys(cm, ("base", "tip"), f"groups.{name}.chain")
                if "base" not in cm or "tip" not in cm:
                    raise r.err(f"groups.{name}.chain needs 'base' and 'tip' (link names)", cl)
                chain = (
                    r.string(cm["base"], f"groups.{name}.chain.base", cl),
                    r.string(cm["tip"], f"groups.{name}.chain.tip", cl),
                )
        g = GroupSpec(
            name=name,
            chain=chain,  # type: ignore[arg-type]
            joints=r.strings(body["joints"], f"groups.{name}.joints", _line(body, "joints"))
            if "joints" in body
            else (),
            links=r.strings(body["links"], f"groups.{name}.links", _line(body, "links")) if "links" in body else (),
            subgroups=r.strings(body["subgroups"], f"groups.{name}.subgroups", _line(body, "subgroups"))
            if "subgroups" in body
            else (),
            line=ln,
        )
        if not (g.chain or g.joints or g.links or g.subgroups):
            raise r.err(f"groups.{name} is empty: give a chain, joints, links or subgroups", ln)
        yield g


def _end_effectors(r: _Reader, top: Mapping) -> Iterable[EndEffectorSpec]:
    for name, body, ln in r.named_entries(top.get("end_effectors"), "end_effectors", _line(top, "end_effectors")):
        r.keys(body, ("parent_link", "group", "parent_group"), f"end_effectors.{name}")
        for req in ("parent_link", "group"):
            if req not in body:
                raise r.err(f"end_effectors.{name} needs '{req}'", ln)
        yield EndEffectorSpec(
            name,
            r.string(body["parent_link"], f"end_effectors.{name}.parent_link", _line(body, "parent_link")),  # type: ignore[arg-type]
            r.string(body["group"], f"end_effectors.{name}.group", _line(body, "group")),  # type: ignore[arg-type]
            r.string(
                body.get("parent_group"),
                f"end_effectors.{name}.parent_group",
                _line(body, "parent_group"),
                allow_none=True,
            ),
            ln,
        )


def _poses(r: _Reader, top: Mapping) -> Iterable[PoseSpec]:
    v = top.get("named_poses")
    # named_poses may repeat a name for different groups, so they are a list or a name → body map
    entries: list[tuple[str, Mapping, int | None]] = []
    if isinstance(v, list):
        for i, item in enumerate(v):
            ln = v.item_lines[i] if isinstance(v, _Seq) else None
            item = r.mapping(item, f"named_poses[{i}]", ln)
            if "name" not in item:
                raise r.err(f"named_poses[{i}] needs a 'name'", ln)
            body = _Map({k: x for k, x in item.items() if k != "name"})
            body.line, body.key_lines = _line(item), getattr(item, "key_lines", {})
            entries.append((r.string(item["name"], f"named_poses[{i}].name", ln), body, ln))  # type: ignore[arg-type]
    elif v is not None:
        entries = r.named_entries(v, "named_poses", _line(top, "named_poses"))
    seen: set[tuple[str, str]] = set()
    for name, body, ln in entries:
        r.keys(body, ("group", "joints"), f"named_poses.{name}")
        if "group" not in body:
            raise r.err(f"named_poses.{name} needs 'group'", ln)
        group = r.string(body["group"], f"named_poses.{name}.group", _line(body, "group"))
        jm = r.mapping(body.get("joints"), f"named_poses.{name}.joints", _line(body, "joints"))
        joints = tuple((str(j), r.number(val, f"named_poses.{name}.joints.{j}", _line(jm, j))) for j, val in jm.items())
        if (name, group) in seen:  # type: ignore[comparison-overlap]
            raise r.err(f"named pose '{name}' is defined twice for group '{group}'", ln)
        seen.add((name, group))  # type: ignore[arg-type]
        yield PoseSpec(name, group, joints, ln)  # type: ignore[arg-type]


def _virtual_joints(r: _Reader, top: Mapping) -> Iterable[VirtualJointSpec]:
    for name, body, ln in r.named_entries(top.get("virtual_joints"), "virtual_joints", _line(top, "virtual_joints")):
        r.keys(body, ("type", "parent_frame", "child_link"), f"virtual_joints.{name}")
        if "child_link" not in body:
            raise r.err(f"virtual_joints.{name} needs 'child_link'", ln)
        yield VirtualJointSpec(
            name,
            r.choice(
                body.get("type", "fixed"), f"virtual_joints.{name}.type", _line(body, "type"), VIRTUAL_JOINT_TYPES
            ),
            r.string(
                body.get("parent_frame", "world"), f"virtual_joints.{name}.parent_frame", _line(body, "parent_frame")
            ),  # type: ignore[arg-type]
            r.string(body["child_link"], f"virtual_joints.{name}.child_link", _line(body, "child_link")),  # type: ignore[arg-type]
            ln,
        )


def _kinematics(r: _Reader, top: Mapping) -> Iterable[KinematicsSpec]:
    for group, body, ln in r.named_entries(top.get("kinematics"), "kinematics", _line(top, "kinematics")):
        r.keys(body, ("solver", "search_resolution", "timeout", "attempts", "parameters"), f"kinematics.{group}")
        solver = body.get("solver", "kdl_kinematics_plugin/KDLKinematicsPlugin")
        params = r.mapping(body.get("parameters"), f"kinematics.{group}.parameters", _line(body, "parameters"))
        for k, val in params.items():
            if not isinstance(val, (str, int, float, bool)):
                raise r.err(f"kinematics.{group}.parameters.{k} must be a scalar", _line(params, k))
        attempts = None
        if "attempts" in body:
            a = body["attempts"]
            if isinstance(a, bool) or not isinstance(a, int) or a < 1:
                raise r.err(f"kinematics.{group}.attempts must be an integer >= 1, got {a!r}", _line(body, "attempts"))
            attempts = a
        yield KinematicsSpec(
            group,
            r.string(solver, f"kinematics.{group}.solver", _line(body, "solver"), allow_none=True),
            r.number(
                body["search_resolution"],
                f"kinematics.{group}.search_resolution",
                _line(body, "search_resolution"),
                positive=True,
            )
            if "search_resolution" in body
            else None,
            r.number(body["timeout"], f"kinematics.{group}.timeout", _line(body, "timeout"), positive=True)
            if "timeout" in body
            else None,
            attempts,
            tuple(sorted((str(k), val) for k, val in params.items())),
            ln,
        )


def _controllers(r: _Reader, top: Mapping) -> Iterable[ControllerSpec]:
    valid = ("type", "group", "joints", "action_ns", "default", "ros2_type", "command_interfaces", "state_interfaces")
    for name, body, ln in r.named_entries(top.get("controllers"), "controllers", _line(top, "controllers")):
        r.keys(body, valid, f"controllers.{name}")
        if ("group" in body) == ("joints" in body):
            raise r.err(f"controllers.{name} needs exactly one of 'group' or 'joints'", ln)
        ifaces: dict[str, tuple[str, ...] | None] = {}
        for key in ("command_interfaces", "state_interfaces"):
            if key in body:
                vals = r.strings(body[key], f"controllers.{name}.{key}", _line(body, key))
                for x in vals:
                    if x not in INTERFACES:
                        raise r.err(
                            f"controllers.{name}.{key}: {unknown_name_message('interface', x, INTERFACES)}",
                            _line(body, key),
                        )
                ifaces[key] = vals
        yield ControllerSpec(
            name=name,
            type=r.choice(
                body.get("type", "FollowJointTrajectory"),
                f"controllers.{name}.type",
                _line(body, "type"),
                CONTROLLER_TYPES,
            ),
            group=r.string(body.get("group"), f"controllers.{name}.group", _line(body, "group"), allow_none=True),
            joints=r.strings(body["joints"], f"controllers.{name}.joints", _line(body, "joints"))
            if "joints" in body
            else (),
            action_ns=r.string(
                body.get("action_ns"), f"controllers.{name}.action_ns", _line(body, "action_ns"), allow_none=True
            ),
            default=r.boolean(body["default"], f"controllers.{name}.default", _line(body, "default"))
            if "default" in body
            else True,
            ros2_type=r.string(
                body.get("ros2_type"), f"controllers.{name}.ros2_type", _line(body, "ros2_type"), allow_none=True
            ),
            command_interfaces=ifaces.get("command_interfaces"),
            state_interfaces=ifaces.get("state_interfaces"),
            line=ln,
        )


def _planner_name(r: _Reader, v: Any, where: str, line: int | None) -> str:
    return r.choice(v, where, line, OMPL_PLANNERS)


def _planning(r: _Reader, top: Mapping, kw: dict[str, Any]) -> None:
    if "planning" not in top:
        return
    pl = r.mapping(top["planning"], "planning", _line(top, "planning"))
    r.keys(pl, ("default_planner", "planners", "groups"), "planning")
    if "default_planner" in pl:
        kw["default_planner"] = _planner_name(
            r, pl["default_planner"], "planning.default_planner", _line(pl, "default_planner")
        )
    if "planners" in pl:
        names = r.strings(pl["planners"], "planning.planners", _line(pl, "planners"))
        for n in names:
            _planner_name(r, n, "planning.planners", _line(pl, "planners"))
        kw["planners"] = names
    groups = []
    for g, body, ln in r.named_entries(pl.get("groups"), "planning.groups", _line(pl, "groups")):
        where = f"planning.groups.{g}"
        r.keys(body, ("default_planner", "planners", "projection_evaluator", "longest_valid_segment_fraction"), where)
        planners = None
        if "planners" in body:
            planners = r.strings(body["planners"], f"{where}.planners", _line(body, "planners"))
            for n in planners:
                _planner_name(r, n, f"{where}.planners", _line(body, "planners"))
        groups.append(
            PlannerGroupSpec(
                g,
                _planner_name(r, body["default_planner"], f"{where}.default_planner", _line(body, "default_planner"))
                if "default_planner" in body
                else None,
                planners,
                r.string(
                    body.get("projection_evaluator"),
                    f"{where}.projection_evaluator",
                    _line(body, "projection_evaluator"),
                    allow_none=True,
                ),
                r.number(
                    body["longest_valid_segment_fraction"],
                    f"{where}.longest_valid_segment_fraction",
                    _line(body, "longest_valid_segment_fraction"),
                    positive=True,
                    hi=1.0,
                )
                if "longest_valid_segment_fraction" in body
                else None,
                ln,
            )
        )
    kw["planner_groups"] = tuple(groups)


def _joint_limits(r: _Reader, top: Mapping, kw: dict[str, Any]) -> None:
    if "joint_limits" not in top:
        return
    jl = r.mapping(top["joint_limits"], "joint_limits", _line(top, "joint_limits"))
    r.keys(
        jl,
        ("velocity_scaling", "acceleration_scaling", "default_max_acceleration", "max_acceleration", "max_velocity"),
        "joint_limits",
    )
    for key, dest in (("velocity_scaling", "velocity_scaling"), ("acceleration_scaling", "acceleration_scaling")):
        if key in jl:
            x = r.number(jl[key], f"joint_limits.{key}", _line(jl, key), positive=True)
            if x > 1.0:
                raise r.err(f"joint_limits.{key} must be in (0, 1], got {x}", _line(jl, key))
            kw[dest] = x
    if "default_max_acceleration" in jl:
        kw["default_max_acceleration"] = r.number(
            jl["default_max_acceleration"],
            "joint_limits.default_max_acceleration",
            _line(jl, "default_max_acceleration"),
            positive=True,
        )
    for key in ("max_acceleration", "max_velocity"):
        if key in jl:
            m = r.mapping(jl[key], f"joint_limits.{key}", _line(jl, key))
            kw[key] = tuple(
                (str(j), r.number(val, f"joint_limits.{key}.{j}", _line(m, j), positive=True)) for j, val in m.items()
            )


#: MoveIt Setup Assistant's defaults per sensor type (``templates/config/sensors_3d.yaml`` of MSA),
#: plus the depth image's two skip keys (see the comment there).
SENSOR_DEFAULTS: dict[str, tuple[tuple[str, Any], ...]] = {
    "point_cloud": (
        ("sensor_plugin", "occupancy_map_monitor/PointCloudOctomapUpdater"),
        ("point_cloud_topic", "/head_mount_kinect/depth_registered/points"),
        ("max_range", 5.0),
        ("point_subsample", 1),
        ("padding_offset", 0.1),
        ("padding_scale", 1.0),
        ("max_update_rate", 1.0),
        ("filtered_cloud_topic", "filtered_cloud"),
    ),
    "depth_image": (
        ("sensor_plugin", "occupancy_map_monitor/DepthImageOctomapUpdater"),
        ("image_topic", "/head_mount_kinect/depth_registered/image_raw"),
        ("queue_size", 5),
        ("near_clipping_plane_distance", 0.3),
        ("far_clipping_plane_distance", 5.0),
        ("shadow_threshold", 0.2),
        ("padding_scale", 4.0),
        ("padding_offset", 0.03),
        ("max_update_rate", 1.0),
        # Not in MSA's file: MoveIt's own defaults (DepthImageOctomapUpdater's constructor). Its
        # setParams reads the keys in one a && b && ... chain that stops at the first missing key,
        # and these two come before filtered_cloud_topic: without them it is never read.
        ("skip_vertical_pixels", 4),
        ("skip_horizontal_pixels", 6),
        ("filtered_cloud_topic", "filtered_cloud"),
    ),
}


def _sensors(r: _Reader, top: Mapping) -> Iterable[SensorSpec]:
    for name, body, ln in r.named_entries(top.get("sensors"), "sensors", _line(top, "sensors")):
        if "type" not in body:
            raise r.err(f"sensors.{name} needs 'type' ({', '.join(SENSOR_TYPES)})", ln)
        typ = r.choice(body["type"], f"sensors.{name}.type", _line(body, "type"), SENSOR_TYPES)
        defaults = dict(SENSOR_DEFAULTS[typ])
        valid = ("type", *[k for k in defaults if k != "sensor_plugin"])
        r.keys(body, valid, f"sensors.{name}")
        params = []
        for k, dv in defaults.items():
            if k == "sensor_plugin" or k not in body:
                params.append((k, dv))
            elif isinstance(dv, str):
                params.append((k, r.string(body[k], f"sensors.{name}.{k}", _line(body, k))))
            elif isinstance(dv, int):
                val = body[k]
                if isinstance(val, bool) or not isinstance(val, int) or val < 1:
                    raise r.err(f"sensors.{name}.{k} must be an integer >= 1, got {val!r}", _line(body, k))
                params.append((k, val))
            else:
                params.append((k, r.number(body[k], f"sensors.{name}.{k}", _line(body, k), lo=0.0)))
        yield SensorSpec(name, typ, tuple(params), ln)
