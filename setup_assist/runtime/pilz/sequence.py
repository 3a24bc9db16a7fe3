"""Pilz motion sequences, as ``MoveGroupSequenceAction`` / ``CommandListManager::solve``.

Order of the checks, as Pilz:

1. every ``blend_radius`` >= 0 (``NegativeBlendRadiusException``), the last one 0
   (``LastBlendRadiusNotZeroException``), only the first item of a group has a start state
   (``StartStateSetException``): before anything is planned;
2. every item planned by the Pilz pipeline, each from the previous item's end state
   (``PlanningPipelineException`` names the item);
3. the radii of consecutive items must not overlap: the distance of the tip between the goals
   of items ``i`` and ``i + 1`` must exceed ``r_i + r_{i+1}`` (``OverlappingBlendRadiiException``);
4. the blends (:mod:`.blend`): a radius larger than the segment before or after it fails
   ("Blend radius too large", ``BlendingFailedException``).

A radius between items of different groups, or of a group without a kinematics solver, is set
to 0 (Pilz warns and does the same). Items of one group in a row make one trajectory; a change
of group starts the next one (``planned_trajectories`` of the response).

Each refusal is its own ``status`` (``sequence-negative-blend-radius``,
``sequence-last-blend-radius-not-zero``, ``sequence-start-state-set``,
``sequence-overlapping-blend-radii``, ``sequence-blend-radius-too-large``, ``sequence-blend-failed``,
``sequence-item-failed``) with the item index and MoveIt's error code.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from setup_assist.runtime.pilz.blend import BlendContext, BlendError, Chunk, blend
from setup_assist.runtime.robot import state_from
from setup_assist.runtime.timing import JointTrajectory

#: moveit_msgs/MoveItErrorCodes
ERROR_CODES = {"SUCCESS": 1, "FAILURE": 99999, "PLANNING_FAILED": -1, "INVALID_MOTION_PLAN": -2, "INVALID_ROBOT_STATE": -17}
#: Pilz's ROBOT_STATE_EQUALITY_EPSILON (appendWithStrictTimeIncrease drops a repeated point).
STATE_EPSILON = 1e-4


@dataclass(frozen=True)
class SequenceResult:
    """Outcome of a sequence.

    Attributes:
        success: Every item planned and every blend made.
        status: ``success`` or the refusal (see the module).
        error_code: MoveIt's error code name (``moveit_msgs/MoveItErrorCodes``).
        message: Why it failed.
        item: Index of the item the refusal is about (None on success).
        trajectories: ``(group, JointTrajectory)`` per run of items of one group.
        items: Per item facts (planner, group, blend radius used, duration).
    """

    success: bool
    status: str
    error_code: str
    message: str = ""
    item: int | None = None
    trajectories: tuple = ()
    items: tuple = ()
    planning_time_s: float = 0.0
    notes: tuple[str, ...] = ()
    facts: dict = field(default_factory=dict)
    multi_dof: dict = field(default_factory=dict)  # {group: planar/floating joints} (runtime.multidof)

    def to_dict(self) -> dict:
        """JSON shaped like ``MotionSequenceResponse``: ``planned_trajectories`` of JointTrajectory shape."""
        out: dict = {
            "success": self.success,
            "pipeline": "pilz",
            "planner": "sequence",
            "status": self.status,
            "error_code": {"val": ERROR_CODES[self.error_code], "name": self.error_code},
            "message": self.message,
            "planning_time_s": round(self.planning_time_s, 6),
        }
        if self.item is not None:
            out["item"] = self.item
        if self.notes:
            out["notes"] = list(self.notes)
        out["items"] = list(self.items)
        out["planned_trajectories"] = [{"group": g, **t.to_dict()} for g, t in self.trajectories]
        if self.multi_dof:
            from setup_assist.runtime.multidof import split_trajectory_dict

            for d in out["planned_trajectories"]:
                split_trajectory_dict(d, self.multi_dof.get(d["group"], ()))
        return out


def _fail(status, code, msg, item, t0, items=(), notes=()):
    return SequenceResult(False, status, code, msg, item, (), tuple(items), time.perf_counter() - t0, tuple(notes))


def plan_sequence(pm, seq, validity=None, *, start=None, velocity_scaling=None, acceleration_scaling=None) -> SequenceResult:
    """Plan ``seq`` (a :class:`~.sequence_file.MotionSequence`) from the full configuration ``start``.

    ``start`` None: the first item's start state, else the package's start state. The scaling
    factors override the items' and the package's defaults when given.

    Raises:
        PlanningError: unknown groups, joints or named poses; missing limits files.
    """
    from setup_assist.runtime.ik import TipJacobian
    from setup_assist.runtime.pilz import PilzRequest, plan_pilz
    from setup_assist.runtime.pilz.generators import SAMPLING_TIME
    from setup_assist.runtime.pilz.limits import group_joint_limits, read_cartesian_limits
    from setup_assist.runtime.pilz.sequence_req import resolve_sequence

    t0 = time.perf_counter()
    seq = resolve_sequence(pm, seq)  # req items: goal, start, CIRC point against the model
    items = seq.items
    for it in items:
        pm.group(it.group)  # unknown group: PlanningError listing the groups
    neg = [it.index for it in items if it.blend_radius < 0]
    if neg:
        i = neg[0]
        return _fail(
            "sequence-negative-blend-radius", "INVALID_MOTION_PLAN",
            f"item {i}: blend_radius {items[i].blend_radius:g} is negative: all blending radii must be non negative",
            i, t0,
        )  # fmt: skip
    if items[-1].blend_radius != 0.0:
        return _fail(
            "sequence-last-blend-radius-not-zero", "INVALID_MOTION_PLAN",
            f"item {items[-1].index} (the last): blend_radius {items[-1].blend_radius:g}: the last blending radius must be zero",
            items[-1].index, t0,
        )  # fmt: skip
    seen: set[str] = set()
    for it in items:
        if it.group in seen and it.start is not None:
            return _fail(
                "sequence-start-state-set", "INVALID_ROBOT_STATE",
                f"item {it.index}: only the first request of group '{it.group}' may have a start state",
                it.index, t0,
            )  # fmt: skip
        seen.add(it.group)
    # radii as extractBlendRadii: 0 between groups and for groups without a solver
    notes: list[str] = []
    radii = [0.0] * len(items)
    for a, b in zip(items[:-1], items[1:]):
        if a.blend_radius == 0.0:
            continue
        if a.group != b.group:
            notes.append(f"items {a.index} and {b.index} are of different groups: blend radius set to zero (as Pilz)")
            continue
        if pm.kinematics.get(a.group) is None:
            notes.append(f"group '{a.group}' has no kinematics solver: blend radius of item {a.index} set to zero (as Pilz)")
            continue
        radii[a.index] = a.blend_radius
    # solve every item from the previous end state
    q = np.asarray(start, dtype=float).copy() if start is not None else None
    if q is None:
        q = state_from(pm, items[0].group, items[0].start, pm.start_state())
    results, facts = [], []
    for it in items:
        if it.start is not None and it.index > 0:
            q = state_from(pm, it.group, it.start, q)
        lim = pm.limits
        goal_q = state_from(pm, it.group, it.goal, q) if it.goal is not None else None
        req = PilzRequest(
            it.planner,
            goal_q=goal_q,
            goal_pose=it.pose,
            aux_point=it.aux_point,
            aux_kind=it.aux_kind,
            velocity_scaling=velocity_scaling or it.velocity_scaling or lim.velocity_scaling,
            acceleration_scaling=acceleration_scaling or it.acceleration_scaling or lim.acceleration_scaling,
            tip=it.ik_link,
        )
        res = plan_pilz(pm, it.group, q, req, validity)
        if not res.success:
            return _fail(
                "sequence-item-failed", "FAILURE",
                f"item {it.index} ({it.planner}, line {it.line}): could not solve request: {res.message} ({res.status})",
                it.index, t0, facts, notes,
            )  # fmt: skip
        g = pm.group(it.group)
        end = q.copy()
        end[g.indices] = res.trajectory.positions[-1]
        results.append((it, q.copy(), res.trajectory))
        facts.append(
            {"index": it.index, "planner": it.planner, "group": it.group, "blend_radius": radii[it.index],
             "duration_s": round(res.trajectory.duration, 9)}
        )  # fmt: skip
        q = end
    # overlapping radii (checkForOverlappingRadii: pairs i, i+1 for i < n - 2)
    tips: dict[str, TipJacobian] = {}

    def tip_of(group):
        if group not in tips:
            tips[group] = TipJacobian(pm, group)
        return tips[group]

    def end_tip(k):
        it, q0, tr = results[k]
        full = q0.copy()
        full[pm.group(it.group).indices] = tr.positions[-1]
        return tip_of(it.group).pose_and_jacobian(full[None])[0][0, :3, 3]

    for k in range(len(results) - 2):
        a, b = results[k][0], results[k + 1][0]
        if a.group != b.group or radii[k] + radii[k + 1] == 0.0:
            continue
        d = float(np.linalg.norm(end_tip(k) - end_tip(k + 1)))
        if d <= radii[k] + radii[k + 1]:
            return _fail(
                "sequence-overlapping-blend-radii", "INVALID_MOTION_PLAN",
                f"overlapping blend radii between command [{k}] and [{k + 1}]: {radii[k]:g} m + {radii[k + 1]:g} m "
                f">= {d:.4g} m between their goals",
                k, t0, facts, notes,
            )  # fmt: skip
    # blend and join (PlanComponentsBuilder)
    out: list[tuple[str, JointTrajectory]] = []
    done: list[Chunk] = []
    tail: Chunk | None = None
    group = None
    for k, (it, q0, tr) in enumerate(results):
        ch = Chunk.of(tr)
        if tail is None or it.group != group:
            if tail is not None:
                done.append(tail)
                out.append((group, _join(done, pm.group(group).variables)))
                done = []
            tail, group = ch, it.group
            continue
        r = radii[k - 1]
        if r <= 0.0:
            done.append(tail)
            tail = ch
            continue
        cl = read_cartesian_limits(pm.layout)
        ctx = BlendContext(pm, group, q0, tip_of(group), group_joint_limits(pm, group), cl.max_trans_vel, cl.max_trans_acc, validity)
        try:
            head, mid, tail = blend(ctx, tail, ch, r, SAMPLING_TIME)
        except BlendError as e:
            if e.reason == "radius":
                seg = k - 1 + (e.segment or 0)
                return _fail(
                    "sequence-blend-radius-too-large", "FAILURE",
                    f"item {k - 1}: {e.message} (segment of item {seg}): blend radius too large", k - 1, t0, facts, notes,
                )  # fmt: skip
            return _fail("sequence-blend-failed", "FAILURE", f"item {k - 1}: blending failed: {e.message}", k - 1, t0, facts, notes)
        done += [head, mid]
    done.append(tail)
    out.append((group, _join(done, pm.group(group).variables)))
    multi = {}
    if getattr(pm.model, "multi_dof", ()):
        from setup_assist.runtime.multidof import group_multi_dof

        multi = {grp: group_multi_dof(pm, grp) for grp, _ in out}
    return SequenceResult(
        True, "success", "SUCCESS", "", None, tuple(out), tuple(facts), time.perf_counter() - t0, tuple(notes),
        {"blend_radii": radii}, multi,
    )  # fmt: skip


def _join(chunks: list[Chunk], names) -> JointTrajectory:
    """``appendWithStrictTimeIncrease``: a point equal to the previous one (the joint between two
    unblended items) is dropped; times accumulate the durations from the previous points."""
    keep = []
    last = None
    for c in chunks:
        if last is not None and len(c) and np.max(np.abs(c.q[0] - last)) <= STATE_EPSILON:
            c = c.slice(1)
        if len(c):
            keep.append(c)
            last = c.q[-1]
    allc = Chunk.cat(keep)
    dt = allc.dt.copy()
    dt[0] = 0.0
    return JointTrajectory(tuple(names), np.cumsum(dt), allc.q, allc.qd, allc.qdd)
