"""Sequence items in MoveIt's own form: ``{req: moveit_msgs/MotionPlanRequest, blend_radius}``.

:func:`read_req_item` checks an item's ``req`` against :mod:`setup_assist.runtime.request_msg`'s
MotionPlanRequest schema (unknown fields and wrong types name ``items[i].req.<field>`` and its
line) and reads what needs no robot model: planner, pipeline, group, scaling factors.
:func:`resolve_sequence` turns the rest (start state, goal constraints, CIRC's interim/center
path constraint) into the item's fields once the planning model is loaded, with the same code
``plan --request`` uses, so both read a request the same way.
"""

from __future__ import annotations

from dataclasses import replace

from setup_assist.errors import PlanningError, SetupAssistError, UsageError
from setup_assist.runtime.request_msg import MOTION_PLAN_REQUEST, RequestFile, _check, field_name

#: Pilz's MIN_SCALING_FACTOR / MAX_SCALING_FACTOR (TrajectoryGenerator::isScalingFactorValid)
SCALING_RANGE = (0.0001, 1.0)
PILZ_PIPELINE = "pilz_industrial_motion_planner"
ITEM_KEYS = ("req", "blend_radius")


def read_req_item(doc, it: dict, i: int, at: tuple) -> dict:
    """The model-free fields of a :class:`~.sequence_file.SequenceItem` from a ``req`` item.

    ``at``: the item's key path in ``doc`` (``("items", i)`` or ``("request", "items", i)``).

    Raises:
        UsageError: unknown fields, wrong types, a pipeline other than Pilz, a planner other
            than PTP/LIN/CIRC, no group, not exactly one goal, scaling factors Pilz refuses.
    """
    from setup_assist.runtime.pilz.generators import PLANNERS

    name = field_name(at)
    unknown = sorted(set(map(str, it)) - set(ITEM_KEYS))
    if unknown:
        raise UsageError(
            f"{name}: unknown field '{unknown[0]}' (a moveit_msgs/MotionSequenceItem has req and blend_radius)",
            path=doc.path, line=doc.line(*at, unknown[0]) or 1,
        )  # fmt: skip
    rf = RequestFile(path=doc.path, msg={}, prefix=(*at, "req"), lines=dict(doc.lines))
    try:
        rf.msg = _check(doc, it["req"], MOTION_PLAN_REQUEST, (), rf)
    except PlanningError as e:
        raise UsageError(e.message, path=e.path, line=e.line or doc.line(*at) or 1) from None
    m = rf.msg

    def err(key, msg):
        e = rf.error(key, msg)
        return UsageError(e.message, path=e.path, line=e.line or doc.line(*at) or 1)

    pid = m["pipeline_id"]
    if pid not in ("", PILZ_PIPELINE):
        raise err(
            "pipeline_id",
            f"'{pid}': a sequence is planned by Pilz only (MoveGroupSequenceAction); set pipeline_id to "
            f"'{PILZ_PIPELINE}' or leave it empty",
        )
    planner = m["planner_id"]
    if planner.upper() not in PLANNERS:
        raise err("planner_id", f"{planner!r}: a Pilz sequence item's planner_id is one of {', '.join(PLANNERS)}")
    if not m["group_name"]:
        raise err("group_name", "empty: every item of a sequence names its planning group")
    n = len(m["goal_constraints"])
    if n != 1:
        raise err("goal_constraints", f"Exactly one goal constraint required, but {n} goal constraints given (Pilz)")
    lo, hi = SCALING_RANGE
    scal = []
    for k in ("max_velocity_scaling_factor", "max_acceleration_scaling_factor"):
        v = m[k]
        if not lo <= v <= hi:
            absent = "" if (k,) in rf.given else " (the message default when the field is left out)"
            raise err(k, f"{v:g}{absent}: Pilz refuses scaling factors outside [{lo:g}, {hi:g}]; set it, e.g. 0.1")
        scal.append(v)
    r = it.get("blend_radius", 0.0)
    if isinstance(r, bool) or not isinstance(r, (int, float)):
        raise UsageError(f"{name}.blend_radius: expected a number, got {r!r}", path=doc.path, line=doc.line(*at, "blend_radius") or 1)
    st = m["start_state"]
    has_start = bool(st["joint_state"]["name"] or st["multi_dof_joint_state"]["joint_names"] or st["attached_collision_objects"])
    return {
        "planner": planner.upper(),
        "group": m["group_name"],
        "blend_radius": float(r),
        "velocity_scaling": scal[0],
        "acceleration_scaling": scal[1],
        # a placeholder until resolve_sequence: the start-state rule only asks whether there is one
        "start": {} if has_start else None,
        "req": rf,
    }


def resolve_sequence(pm, seq):
    """``seq`` with every ``req`` item's goal, start, ik_link and CIRC point resolved against ``pm``.

    Link frames (``header.frame_id`` a robot link) are taken at the item's own start state, else
    at the first item's (Pilz takes them at the previous item's end).

    Raises:
        PlanningError: unknown group, joint, link or frame; an unsupported goal; CIRC without an
            ``interim``/``center`` path constraint; each with the file, line and field.
    """
    from setup_assist.runtime.constraints import configure_constraints
    from setup_assist.runtime.request_msg import _circ_aux, _goal, _start_state

    if not any(it.req is not None for it in seq.items):
        return seq
    items = []
    first_start: dict = {}
    for it in seq.items:
        rf = it.req
        if rf is None:
            if it.index == 0 and isinstance(it.start, dict):
                first_start = dict(it.start)
            items.append(it)
            continue
        try:
            m = rf.msg
            if it.group not in pm.groups:
                raise rf.error("group_name", f"unknown planning group '{it.group}'; groups: {', '.join(sorted(pm.groups)) or '(none)'}")
            start = _start_state(pm, rf, it.group) if it.start is not None else None
            if it.index == 0 and start:
                first_start = start
            frames_at = start if start else first_start
            gc = m["goal_constraints"][0]
            goal_c = configure_constraints(pm, gc, "goal_constraints[0]")
            goal, pose, link = _goal(pm, rf, it.group, gc, frames_at)
            if goal is not None:  # the targets as MoveIt configures them (continuous wrapped)
                goal = {c.joint: c.position for c in goal_c.joint}
            aux, kind = None, "interim"
            if it.planner == "CIRC":
                aux, kind = _circ_aux(pm, rf, m["path_constraints"], frames_at)
        except SetupAssistError as e:
            if e.path is not None:
                raise
            raise rf.located(e) from None
        items.append(
            replace(it, goal=goal, pose=pose, ik_link=link, aux_point=aux, aux_kind=kind, start=start or None, req=None)
        )
    return replace(seq, items=tuple(items))
