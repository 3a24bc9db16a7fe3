"""``plan --sequence FILE.yaml``: a Pilz motion sequence (``moveit_msgs/MotionSequenceRequest``), simple form.

MoveIt's message is ``items: [{req: MotionPlanRequest, blend_radius: float}]``. This file takes
each item in a short form of its own (what a MotionPlanRequest for Pilz carries)::

    group: arm                    # default group of every item (optional)
    start: ready                  # start of the first item: named pose or {joint: value} (optional)
    velocity_scaling: 0.2         # defaults of every item (optional; else joint_limits.yaml's)
    acceleration_scaling: 0.2
    items:
      - planner_id: LIN           # PTP | LIN | CIRC
        pose: [0.4, 0.1, 0.5, 1, 0, 0, 0]    # goal: tip pose x y z qx qy qz qw (planning frame)
        blend_radius: 0.05        # [m], default 0; the last item's must be 0
      - planner_id: PTP
        goal: extended            # goal: named pose, or {joint: value, ...}
      - planner_id: CIRC
        pose: [0.4, 0.3, 0.5, 1, 0, 0, 0]
        interim: [0.45, 0.2, 0.5] # or center: [x, y, z]
        group: arm                # per item: group (or group_name), ik_link, velocity_scaling
                                  # (or max_velocity_scaling_factor), acceleration_scaling
                                  # (or max_acceleration_scaling_factor), start (first item only)

A top-level list is taken as the items. Unknown keys and wrong types are errors naming the file,
line and field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from setup_assist.errors import SetupAssistError, UsageError
from setup_assist.runtime.request_msg import field_name

ITEM_KEYS = {
    "planner_id", "group", "group_name", "goal", "pose", "interim", "center", "blend_radius",
    "velocity_scaling", "max_velocity_scaling_factor", "acceleration_scaling",
    "max_acceleration_scaling_factor", "ik_link", "start",
}  # fmt: skip
TOP_KEYS = {"items", "group", "start", "velocity_scaling", "acceleration_scaling"}


@dataclass(frozen=True)
class SequenceItem:
    """One ``MotionSequenceItem``.

    Attributes:
        index: Position in the sequence (0-based, as Pilz's messages count).
        planner: ``PTP``, ``LIN`` or ``CIRC``.
        group: Planning group.
        goal: Named pose or ``{joint: value}`` (None: ``pose``).
        pose: ``(4, 4)`` tip pose goal in the planning frame.
        aux_point / aux_kind: CIRC's ``interim`` or ``center`` point.
        blend_radius: [m].
        velocity_scaling / acceleration_scaling: None: the package's defaults.
        ik_link: Link the pose is for (default: the group's tip).
        start: The item's start state (only the first item of a group may have one).
        line: Line of the item in the file.
        req: The checked ``MotionPlanRequest`` of a ``req`` item until
            :func:`~.sequence_req.resolve_sequence` turns it into the fields above.
    """

    index: int
    planner: str
    group: str
    goal: str | dict | None = None
    pose: np.ndarray | None = None
    aux_point: np.ndarray | None = None
    aux_kind: str = "interim"
    blend_radius: float = 0.0
    velocity_scaling: float | None = None
    acceleration_scaling: float | None = None
    ik_link: str | None = None
    start: str | dict | None = None
    line: int | None = None
    req: object | None = field(default=None, repr=False, compare=False)  # a req item before resolve_sequence


@dataclass(frozen=True)
class MotionSequence:
    path: str
    items: tuple[SequenceItem, ...]


def load_sequence(path: str | Path) -> MotionSequence:
    """Read a sequence file.

    Raises:
        UsageError: unreadable file, invalid YAML, unknown keys, wrong types, missing goal.
    """
    from setup_assist.readers import read_capped
    from setup_assist.runtime.yamlsrc import parse_yaml_text

    p = Path(path)
    text = read_capped(p, what="sequence file", kind="yaml", error=UsageError, named=True).decode("utf-8", "replace")
    try:
        doc = parse_yaml_text(text, str(p))
    except SetupAssistError as e:
        raise UsageError(e.message, path=e.path, line=e.line) from e
    return parse_sequence(doc)


def parse_sequence(doc) -> MotionSequence:
    """A :class:`MotionSequence` from a parsed :class:`~setup_assist.runtime.yamlsrc.YamlDoc`."""
    data = doc.data

    def err(msg, *keys):
        return UsageError(msg, path=doc.path, line=doc.line(*keys) or 1)

    top: dict = {}
    prefix: tuple = ()
    wrapped = isinstance(data, dict) and "request" in data and set(map(str, data)) <= {"request", "planning_options"}
    if wrapped:  # a MoveGroupSequence action goal: {request: MotionSequenceRequest, planning_options}
        _check_planning_options(doc, data)
        req = data["request"]
        if not isinstance(req, dict) or set(map(str, req)) != {"items"}:
            raise err("request: a moveit_msgs/MotionSequenceRequest has one field, 'items'", "request")
        items, prefix = req["items"], ("request", "items")
    elif isinstance(data, dict):
        unknown = sorted(set(map(str, data)) - TOP_KEYS)
        if unknown:
            raise err(f"unknown key '{unknown[0]}' in the sequence; keys: {', '.join(sorted(TOP_KEYS))}", unknown[0])
        top, items, prefix = data, data.get("items"), ("items",)
    else:
        items = data
    for k, ln in doc.duplicates:
        raise UsageError(f"'{'.'.join(map(str, k))}' is given twice (the last one would silently win)", path=doc.path, line=ln)
    if not isinstance(items, list):
        raise err("a sequence file has an 'items' list (or is a list of items)", *prefix)
    if not items:
        raise err("the sequence has no items", *prefix)
    for k in ("group",):
        if k in top and not isinstance(top[k], str):
            raise err(f"'{k}' must be a string", k)
    out = []
    for i, it in enumerate(items):
        if wrapped and isinstance(it, dict) and "req" not in it:
            raise err(f"{field_name((*prefix, i))}: an item of a MoveGroupSequence goal is {{req: MotionPlanRequest, blend_radius}}", *prefix, i)
        out.append(_item(it, i, top, prefix, doc, err))
    return MotionSequence(doc.path, tuple(out))


def _check_planning_options(doc, data) -> None:
    from setup_assist.runtime.request_msg import PLANNING_OPTIONS, RequestFile, _check

    if "planning_options" in data:
        tmp = RequestFile(path=doc.path, msg={}, lines=dict(doc.lines))
        try:
            _check(doc, data["planning_options"], PLANNING_OPTIONS, ("planning_options",), tmp)
        except SetupAssistError as e:
            raise UsageError(e.message, path=e.path, line=e.line) from None


def _number(v, what, err, keys, *, lo=None, hi=None, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise err(f"{what} must be a number, got {v!r}", *keys)
    v = float(v)
    if lo is not None and (v < lo or (lo_open and v <= lo)) or hi is not None and v > hi:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]" if hi is not None else f">= {lo:g}"
        raise err(f"{what} must be in {rng}, got {v:g}", *keys)
    return v


def _vector(v, n, what, err, keys):
    if not isinstance(v, list) or len(v) not in n:
        raise err(f"{what} must be a list of {' or '.join(map(str, n))} numbers, got {v!r}", *keys)
    return np.array([_number(x, f"{what}[{j}]", err, (*keys, j)) for j, x in enumerate(v)])


def _state(v, what, err, keys):
    if isinstance(v, str):
        return v
    if isinstance(v, dict) and v and all(isinstance(k, str) for k in v):
        return {k: _number(x, f"{what}.{k}", err, (*keys, k)) for k, x in v.items()}
    raise err(f"{what} must be a named pose or a mapping {{joint: value}}, got {v!r}", *keys)


def _item(it, i, top, prefix, doc, err) -> SequenceItem:
    from setup_assist.runtime.ik import pose_from_xyzq
    from setup_assist.runtime.pilz.generators import PLANNERS

    at = (*prefix, i)
    name = f"items[{i}]"
    if not isinstance(it, dict):
        raise err(f"{name} must be a mapping (planner_id, goal or pose, blend_radius, ...), got {it!r}", *at)
    if "req" in it:  # MoveIt's form: {req: MotionPlanRequest, blend_radius}
        from setup_assist.runtime.pilz.sequence_req import read_req_item

        if i == 0 and "start" in top:
            raise err(f"{name} is a 'req' item: its start is req.start_state, not the file's 'start'", "start")
        return SequenceItem(i, goal=None, line=doc.line(*at), **read_req_item(doc, it, i, at))
    unknown = sorted(set(map(str, it)) - ITEM_KEYS)
    if unknown:
        raise err(f"{name}: unknown key '{unknown[0]}'; keys: {', '.join(sorted(ITEM_KEYS))}", *at, unknown[0])
    planner = it.get("planner_id")
    if not isinstance(planner, str) or planner.upper() not in PLANNERS:
        raise err(f"{name}.planner_id must be one of {', '.join(PLANNERS)}, got {planner!r}", *at, "planner_id")
    planner = planner.upper()
    if "group" in it and "group_name" in it:
        raise err(f"{name}: give 'group' or 'group_name', not both", *at, "group_name")
    group = it.get("group", it.get("group_name", top.get("group")))
    if not isinstance(group, str) or not group:
        raise err(f"{name}: no group (set 'group' on the item or at the top of the file)", *at)
    if ("goal" in it) == ("pose" in it):
        raise err(f"{name}: give exactly one goal: 'goal' (named pose or {{joint: value}}) or 'pose' (tip pose)", *at)
    goal = _state(it["goal"], f"{name}.goal", err, (*at, "goal")) if "goal" in it else None
    pose = None
    if "pose" in it:
        vals = _vector(it["pose"], (7,), f"{name}.pose", err, (*at, "pose"))
        try:
            pose = pose_from_xyzq(vals)
        except Exception as e:  # noqa: BLE001 - a zero quaternion: say which field
            raise err(f"{name}.pose: {getattr(e, 'message', e)}", *at, "pose") from None
    if "interim" in it and "center" in it:
        raise err(f"{name}: give 'interim' or 'center', not both", *at, "center")
    aux, kind = None, "interim"
    for k in ("interim", "center"):
        if k in it:
            if planner != "CIRC":
                raise err(f"{name}.{k} is for planner_id CIRC", *at, k)
            aux, kind = _vector(it[k], (3, 7), f"{name}.{k}", err, (*at, k))[:3], k
    if planner == "CIRC" and aux is None:
        raise err(f"{name}: CIRC needs 'interim' or 'center' (a point [x, y, z])", *at)
    r = _number(it.get("blend_radius", 0.0), f"{name}.blend_radius", err, (*at, "blend_radius"))

    def scaling(short, long):
        if short in it and long in it:
            raise err(f"{name}: give '{short}' or '{long}', not both", *at, long)
        key = short if short in it else long if long in it else None
        if key is None:
            if short in top:
                return _number(top[short], short, err, (short,), lo=0.0, hi=1.0, lo_open=True)
            return None
        return _number(it[key], f"{name}.{key}", err, (*at, key), lo=0.0, hi=1.0, lo_open=True)

    vs = scaling("velocity_scaling", "max_velocity_scaling_factor")
    acs = scaling("acceleration_scaling", "max_acceleration_scaling_factor")
    ik_link = it.get("ik_link")
    if ik_link is not None and not isinstance(ik_link, str):
        raise err(f"{name}.ik_link must be a link name", *at, "ik_link")
    start = None
    if "start" in it:
        start = _state(it["start"], f"{name}.start", err, (*at, "start"))
    elif i == 0 and "start" in top:
        start = _state(top["start"], "start", err, ("start",))
    return SequenceItem(i, planner, group, goal, pose, aux, kind, r, vs, acs, ik_link, start, doc.line(*at))
