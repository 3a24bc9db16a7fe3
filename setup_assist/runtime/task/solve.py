"""Solve a pick-and-place task in MoveIt Task Constructor's demo shape.

Order of computation (MTC searches from the grasp outwards; so does this): for each grasp candidate
(top grasps first, least wrist turn first) the grasp pose's IK with the hand open, the approach
planned backwards from the grasp along the hand's approach axis, the hand closed with hand–object
collisions allowed, the object attached to the IK link (touch links: the end effector's links), the
lift with object–support collisions allowed, the place pose's IK with the same grasp, the lowering
planned backwards from it, the release, the detach and the retreat; only a candidate that passes
all of these gets the three OMPL motions (to pick, to place, home). The first candidate that passes
everything is the solution. When none does, the failure is the furthest stage any candidate
reached, with a tally of what happened to every candidate.
"""

from __future__ import annotations

import logging
import re
import time
from dataclasses import dataclass, field, replace

import numpy as np

from setup_assist.runtime.ik import IKOptions, solve_ik
from setup_assist.runtime.robot import state_from, with_values
from setup_assist.runtime.task.failures import TaskFailure
from setup_assist.runtime.task.grasps import UP, Grasp, grasp_candidates, order_by_wrist_turn
from setup_assist.runtime.task.hand import Hand, resolve_hand
from setup_assist.runtime.task.spec import TaskSpec
from setup_assist.runtime.task.stages import (
    STAGES,
    StageResult,
    connect,
    hand_stage,
    relative_move,
    time_path,
    tip_pose,
)

log = logging.getLogger(__name__)

#: Which failure id a grasp candidate's furthest failed stage maps to, in the order a candidate goes through them.
_STAGE_CODE = {
    "generate grasp pose": "task-grasp-too-wide",
    "grasp pose IK": "task-grasp-ik",
    "approach object": "task-approach",
    "close hand": "task-close-hand",
    "lift object": "task-lift",
    "place pose IK": "task-place-ik",
    "lower object": "task-lower",
    "release object": "task-release",
    "retreat": "task-retreat",
    "move to pick": "task-move-to-pick",
    "move to place": "task-move-to-place",
    "return home": "task-home",
}
#: The order a grasp candidate goes through the stages (MTC's search order: from the grasp
#: outwards, the Connects last); the furthest stage any candidate reached is the failure's.
SEARCH_ORDER = {n: i for i, n in enumerate(_STAGE_CODE)}
#: An IK failure whose closest solution is farther than this [m] is "out of reach" (else a solver timeout).
OUT_OF_REACH = 0.01
#: OMPL-stage failures tolerated before giving up (each costs up to the planning time).
MAX_OMPL_FAILURES = 3


@dataclass
class TaskSolution:
    """The outcome of :func:`solve_task`.

    Attributes:
        success: Every stage solved.
        stages: The stages solved, in MTC order (on failure: the ones before the failed stage that
            do not depend on a grasp).
        failure: Why it failed (None on success).
        hand: The hand's configuration as read from the package; ``grasp``: the grasp used.
        tried: ``{reason: count}`` over the grasp candidates.
        time_s: Wall time of the whole task [s].
    """

    success: bool
    stages: list[StageResult]
    failure: TaskFailure | None = None
    hand: Hand | None = None
    grasp: Grasp | None = None
    tried: dict = field(default_factory=dict)
    time_s: float = 0.0
    spec: TaskSpec | None = None
    support: tuple[str, ...] = ()
    world: tuple = ()
    held: np.ndarray | None = None

    def stage(self, name: str) -> StageResult:
        return next(s for s in self.stages if s.name == name)

    def to_dict(self, pm) -> dict:
        """The whole solution as JSON."""
        names = pm.model.active_joint_names
        return {
            "success": self.success,
            "time_s": round(self.time_s, 6),
            "task": self.spec.to_dict() if self.spec else None,
            "hand": self.hand.to_dict() if self.hand else None,
            "grasp": None if self.grasp is None else {"label": self.grasp.label, "width_m": round(self.grasp.width, 6), "engage_m": round(self.grasp.engage, 6)},
            "support": list(self.support),
            "world": [_shape_json(o) for o in self.world],
            "held_pose_in_link": None if self.held is None else [round(float(x), 9) for x in self.held.ravel()],
            "tried": dict(self.tried),
            "failure": self.failure.to_dict() if self.failure else None,
            "joint_names": list(names),
            "stages": [s.to_dict(names) for s in self.stages],
        }


class _Validities:
    """One :class:`StateValidity` per planning scene (built once each)."""

    def __init__(self, pm, options):
        self.pm, self.options, self._cache = pm, options, {}

    def __call__(self, scene):
        from setup_assist.runtime.validity import StateValidity

        key = (tuple(o.name for o in scene.world), tuple((a.name, a.link, tuple(np.round(a.shapes[0].pose, 9).ravel())) for a in scene.attached), scene.allowed)
        v = self._cache.get(key)
        if v is None:
            v = self._cache[key] = StateValidity(self.pm, scene, self.options)
        return v


class _Reject(Exception):
    """A grasp candidate fails at ``stage`` for ``reason`` (tallied)."""

    def __init__(self, stage: str, reason: str, detail: str = "", dist: float | None = None):
        self.stage, self.reason, self.detail, self.dist = stage, reason, detail, dist
        super().__init__(reason)


def _objects_named(text: str) -> list[str]:
    return list(dict.fromkeys(re.findall(r"(?:world object|octomap|object) '([^']+)'", text or "")))


def _collision_reason(what: str, text: str) -> str:
    objs = sorted(_objects_named(text))
    if (text or "").startswith("no collision-free IK solution") and not objs and "links " not in text:
        return f"{what}: no IK along the line (out of reach or a singularity)"
    if (text or "").startswith("joint-space jump"):
        return f"{what}: a joint-space jump on the line"
    if objs:
        return f"{what} collides with {', '.join(repr(o) for o in objs)}"
    m = re.search(r"links (\S+) and (\S+) collide", text or "")
    if m:
        return f"{what}: links {m.group(1)} and {m.group(2)} collide"
    return f"{what} is blocked ({text})" if text else f"{what} is blocked"


def touching(obj, world, tol: float = 0.002) -> tuple[str, ...]:
    """World objects whose bounding boxes touch ``obj``'s (its supports), by geometry alone."""
    from setup_assist.runtime.scene import object_id

    def aabb(o):
        T = np.asarray(o.pose, dtype=float)
        if o.kind == "box":
            h = np.asarray(o.size, dtype=float) / 2
        elif o.kind == "cylinder":
            h = np.array([o.size[0], o.size[0], o.size[1] / 2])
        elif o.kind == "sphere":
            h = np.full(3, o.size[0])
        elif o.vertices is not None:
            V = np.asarray(o.vertices) @ T[:3, :3].T + T[:3, 3]
            return V.min(axis=0), V.max(axis=0)
        else:
            return None
        e = np.abs(T[:3, :3]) @ h
        return T[:3, 3] - e, T[:3, 3] + e

    a = aabb(obj)
    out = []
    for o in world:
        if object_id(o.name) == object_id(obj.name):
            continue
        b = aabb(o)
        if a is not None and b is not None and np.all(a[0] <= b[1] + tol) and np.all(b[0] <= a[1] + tol):
            out.append(object_id(o.name))
    return tuple(dict.fromkeys(out))


def task_world(pm, spec: TaskSpec) -> list:
    """The task's world: its scene file's objects, frames resolved at the task's start state."""
    from setup_assist.runtime.scene import load_scene, resolve_frames

    if not spec.scene:
        return []
    arm = spec.group or next((e.parent_group for e in pm.srdf.end_effectors if e.parent_group in pm.groups), None)
    q0 = state_from(pm, arm, spec.start, pm.start_state()) if spec.start and arm else pm.start_state()
    frames = tuple({v.parent_frame for v in pm.srdf.virtual_joints} | {pm.model.root_link, "world"})
    return resolve_frames(load_scene(spec.scene), pm.model, q0, frames)


def solve_task(pm, spec: TaskSpec, world, *, validity_options=None) -> TaskSolution:
    """Solve ``spec`` in the world ``world`` (resolved :class:`SceneObject` list or a PlanningScene).

    Never raises for a task that cannot be solved: the :class:`TaskSolution` says why.
    """
    t0 = time.perf_counter()
    sol = TaskSolution(False, [], spec=spec)
    try:
        _solve(pm, spec, world, validity_options, sol)
        sol.success = True
    except TaskFailure as f:
        sol.failure = f
    sol.time_s = time.perf_counter() - t0
    return sol


def _solve(pm, spec: TaskSpec, world, validity_options, sol: TaskSolution) -> None:
    from setup_assist.errors import PlanningError
    from setup_assist.runtime.scene import PlanningScene, object_id
    from setup_assist.runtime.validity import ValidityOptions

    scene0 = PlanningScene.of(world, pm) if not isinstance(world, PlanningScene) else world
    if any(a.name == spec.pick for a in scene0.attached):
        raise TaskFailure("task-object-attached", "current state", f"object '{spec.pick}' is already attached and cannot be picked")
    shapes = [o for o in scene0.world if object_id(o.name) == spec.pick]
    if not shapes:
        ids = ", ".join(scene0.object_ids()) or "(none)"
        raise TaskFailure("task-file", "current state", f"no object '{spec.pick}' in the scene to pick; objects: {ids}", path=spec.source)
    if len(shapes) != 1 or shapes[0].kind not in ("box", "cylinder", "sphere"):
        raise TaskFailure("task-object-unsupported", "generate grasp pose", f"object '{spec.pick}' is {len(shapes)} shape(s) of kind {', '.join(s.kind for s in shapes)}: grasps are generated for one box, cylinder or sphere")
    obj = shapes[0]
    vals = _Validities(pm, validity_options or ValidityOptions(geometry=spec.geometry))
    hand = resolve_hand(pm, spec.group, spec.eef, open_pose=spec.open_pose, close_pose=spec.close_pose, ik_link=spec.ik_link, approach_axis=spec.approach_axis, grasp_link=spec.grasp_link)
    sol.hand = hand
    sol.world = tuple(scene0.world)
    arm, hg, link = hand.arm, hand.hand_group, hand.ik_link
    try:
        q0 = state_from(pm, arm, spec.start, pm.start_state())
        q_home = state_from(pm, arm, spec.home, q0) if spec.home else q0
    except PlanningError as e:
        raise TaskFailure("task-file", "current state", e.message, path=spec.source) from None
    V0 = vals(scene0)
    t = time.perf_counter()
    _check_hand_acm(pm, hand, vals(PlanningScene()), q0)
    if not bool(V0.valid(q0[None])[0]):
        raise TaskFailure("task-start-invalid", "current state", f"the start state is invalid: {V0.explain(q0)}")
    sol.stages.append(StageResult("current state", q0, q0, time_s=time.perf_counter() - t))
    # open hand
    q_open = with_values(pm, q0, hand.open_q)
    st, bad = hand_stage(pm, "open hand", hg, q0, q_open, V0, (), ())
    st.facts = {"pose": hand.open_pose, "why": hand.open_reason}
    if bad is not None:
        why = V0.explain(bad)
        robot_only = not _objects_named(why)
        raise TaskFailure(
            "task-hand-open-collides",
            "open hand",
            f"opening the hand to '{hand.open_pose}' collides: {why}",
            path=pm.layout.srdf_path if robot_only else None,
            line=pm.groups[hg].line if robot_only else None,
            hint="the SRDF's disabled collisions (ACM) or the open pose's values" if robot_only else "",
        )
    sol.stages.append(st)
    support = tuple(spec.support) if spec.support is not None else touching(obj, scene0.world)
    sol.support = support
    unknown = [s for s in support if s not in scene0.object_ids()]
    if unknown:
        raise TaskFailure("task-file", "current state", f"support object(s) {', '.join(unknown)} not in the scene; objects: {', '.join(scene0.object_ids())}", path=spec.source)
    grasps = grasp_candidates(obj, np.radians(spec.angle_step))
    R_now = tip_pose(pm, link, q_open)[:3, :3]
    grasps = order_by_wrist_turn(grasps, R_now @ hand.closing)
    tried: dict[str, int] = {}
    nearest: dict[str, float] = {}
    furthest = (-1, "", "")
    ompl_failures = 0
    ctx = _Ctx(pm, spec, hand, obj, scene0, vals, support, q_open, q_home)
    for k, g in enumerate(grasps):
        try:
            stages = ctx.try_grasp(g, k)
        except _Reject as r:
            tried[r.reason] = tried.get(r.reason, 0) + 1
            if r.dist is not None:
                nearest[r.reason] = min(nearest.get(r.reason, np.inf), r.dist)
            i = SEARCH_ORDER[r.stage]
            if i > furthest[0]:
                furthest = (i, r.stage, f"{g.label}: {r.detail or r.reason}")
            if r.stage in ("move to pick", "move to place", "return home"):
                ompl_failures += 1
                if ompl_failures >= MAX_OMPL_FAILURES:
                    break
            continue
        sol.stages += stages
        sol.grasp = g
        q_c = next(x for x in stages if x.name == "close hand").end
        sol.held = np.linalg.inv(tip_pose(pm, link, q_c)) @ np.asarray(obj.pose, dtype=float)
        tried["solved"] = 1
        sol.tried = _tally_text(tried, nearest)
        return
    sol.tried = _tally_text(tried, nearest)
    n = sum(tried.values())
    summary = f"{n} grasp poses: " + ", ".join(f"{c} {r}" + (f" at {nearest[r] * 100:.1f} cm" if r in nearest else "") for r, c in tried.items())
    stage = furthest[1] or "generate grasp pose"
    code = _STAGE_CODE.get(stage, "task-grasp-ik")
    raise TaskFailure(code, stage, f"{summary} (furthest: {stage}: {furthest[2]})", tried=sol.tried, **_look_at(pm, code, hand, tried))


def _hand_pairs(pm, hand: Hand, V, q) -> list[tuple[str, str]]:
    """Colliding pairs of the hand's own links (and the link it hangs from) at ``q``."""
    own = set(pm.groups[hand.hand_group].links) | {hand.ik_link}
    why = V.explain(q) or ""
    return [(a, b) for a, b in re.findall(r"links (\S+) and (\S+) collide", why) if a in own and b in own]


def _check_hand_acm(pm, hand: Hand, Vself, q0) -> None:
    """The hand must not collide with itself at its close or open pose (the ACM lacks an entry the
    hand needs: MTC's close hand / open hand stage would fail for every grasp)."""
    at_close = _hand_pairs(pm, hand, Vself, with_values(pm, q0, hand.close_q))
    at_open = _hand_pairs(pm, hand, Vself, with_values(pm, q0, hand.open_q))
    if not at_close and not at_open:
        return
    code, stage, pose, pairs = ("task-hand-closed-collision", "close hand", hand.close_pose, at_close) if at_close else ("task-hand-open-collides", "open hand", hand.open_pose, at_open)
    also = " (also at the open pose)" if at_close and at_open else ""
    names = "; ".join(f"{a} and {b}" for a, b in pairs)
    raise TaskFailure(
        code,
        stage,
        f"at the hand's {stage.split()[0]} pose '{pose}' the hand collides with itself{also}: links {names}, and the ACM does not allow it; "
        f"MoveIt's '{stage}' stage fails for every grasp",
        path=pm.layout.srdf_path,
        line=pm.groups[hand.hand_group].line,
        hint="add " + ", ".join(f'<disable_collisions link1="{a}" link2="{b}" reason="Adjacent"/>' for a, b in pairs) + " to the SRDF (or regenerate its collision matrix)",
    )


def _shape_json(o) -> dict:
    """A world shape for the JSON (what ``report --task-json`` draws): meshes as their bounding box."""
    from setup_assist.runtime.scene import object_id

    size, kind, T = list(o.size), o.kind, np.asarray(o.pose, dtype=float)
    if kind not in ("box", "cylinder", "sphere"):
        V = np.asarray(o.vertices if o.vertices is not None else np.zeros((1, 3)), dtype=float)
        lo, hi = V.min(axis=0), V.max(axis=0)
        size, kind = list(np.maximum(hi - lo, 1e-4)), "box"
        C = np.eye(4)
        C[:3, 3] = (lo + hi) / 2
        T = T @ C
    return {"id": object_id(o.name), "name": o.name, "kind": kind, "size": [round(float(x), 9) for x in size], "pose": [round(float(x), 9) for x in T.ravel()]}


def _tally_text(tried: dict, nearest: dict) -> dict:
    return {(r + (f" at {nearest[r] * 100:.1f} cm" if r in nearest else "")): c for r, c in tried.items()}


def _look_at(pm, code: str, hand: Hand, tried: dict) -> dict:
    """The package file to look at for a failure after trying every grasp."""
    lay = pm.layout
    if code == "task-grasp-ik":
        at_ik = sum(c for r, c in tried.items() if r.startswith(("no IK", "the grasp pose")))
        timed_out = tried.get("no IK within the solver's time", 0)
        if 2 * timed_out < at_ik:  # mostly out of reach or in collision: the package is not at fault
            if tried.get("no IK (out of reach)", 0) + timed_out == at_ik:
                return {"path": None, "line": None, "hint": "the object is out of the arm's reach: move it (or the robot)"}
            return {"path": None, "line": None, "hint": "the arm collides at the grasp poses it can reach: the scene around the object, or the hand's open pose"}
        kin = lay.yaml.get("kinematics")
        return {"path": lay.paths.get("kinematics"), "line": kin.line(hand.arm) if kin is not None else None, "hint": f"IK for group '{hand.arm}' failed near the object: raise kinematics_solver_timeout / kinematics_solver_attempts"}
    if code == "task-grasp-too-wide":
        return {"path": lay.srdf_path, "line": pm.groups[hand.hand_group].line, "hint": f"the hand's open pose '{hand.open_pose}' opens {hand.open_gap * 100:.1f} cm"}
    if code in ("task-move-to-pick", "task-move-to-place", "task-home"):
        return {"path": lay.paths.get("ompl_planning"), "line": None, "hint": "the arm group's planner config and longest_valid_segment_fraction; or a longer --time"}
    if code == "task-close-hand":
        return {"path": lay.srdf_path, "line": pm.groups[hand.hand_group].line, "hint": f"the close pose '{hand.close_pose}' and the ACM of the hand's links"}
    return {"path": None, "line": None, "hint": "the task's distances (approach/lift/lower/retreat), the scene, or the place pose"}


@dataclass
class _Ctx:
    pm: object
    spec: TaskSpec
    hand: Hand
    obj: object
    scene0: object
    vals: _Validities
    support: tuple[str, ...]
    q_open: np.ndarray
    q_home: np.ndarray

    def ik(self, target, seed_q, validity, seed: int, *, full_budget: bool = True):
        ks = self.pm.kinematics.get(self.hand.arm)
        timeout = ks.timeout if ks else 0.005
        attempts = max(ks.attempts if ks else 1, int(np.ceil(0.1 / timeout))) if full_budget else max(1, ks.attempts if ks else 1)
        return solve_ik(self.pm, self.hand.arm, target, seed_q, validity=validity, options=IKOptions(timeout=timeout, attempts=attempts, seed=seed), tip=self.hand.ik_link)

    def line(self, name: str, q, direction, rng, V, *, backward: bool, attached=(), allowed=(), what: str) -> StageResult:
        """A ``MoveRelative`` stage of the IK link (planned backwards from ``q`` when ``backward``);
        :class:`_Reject` when it gets less than the minimum distance."""
        pm, arm, link = self.pm, self.hand.arm, self.hand.ik_link
        t = time.perf_counter()
        dmin, dmax = rng
        P, dist, msg, far = relative_move(pm, arm, link, q, direction, dmax, V, backward=backward)
        if dist < dmin - 1e-6:
            verb = {"approach object": "approach", "lift object": "lift", "lower object": "lowering", "retreat": "retreat"}[name]
            raise _Reject(name, _collision_reason(verb, msg), f"{dist * 100:.1f} cm of {dmin * 100:.1f} cm: {msg}", dist=dist)
        a, b = (far, q) if backward else (q, far)
        return StageResult(
            name, a, b, planner="cartesian", group=arm, joint_names=pm.groups[arm].variables, path=P,
            trajectory=time_path(pm, arm, P), attached=attached, allowed=allowed, time_s=time.perf_counter() - t,
            facts={"distance_m": round(float(dist), 6), "direction": what},
        )

    def try_grasp(self, g: Grasp, k: int) -> list[StageResult]:
        """The stages after "open hand" for grasp ``g`` (MTC order); :class:`_Reject` at the first
        stage that fails."""
        pm, spec, hand, obj = self.pm, self.spec, self.hand, self.obj
        arm, hg, link = hand.arm, hand.hand_group, hand.ik_link
        oid = spec.pick
        seed = spec.seed * 1000 + k
        st: dict[str, StageResult] = {}
        if g.width >= hand.open_gap - 0.002:
            raise _Reject("generate grasp pose", "too wide for the open hand", f"{g.width * 100:.1f} cm wide, the open hand {hand.open_gap * 100:.1f} cm")
        if g.width <= hand.closed_gap + 0.001:
            raise _Reject("generate grasp pose", "narrower than the closed hand", f"{g.width * 100:.1f} cm, the closed hand {hand.closed_gap * 100:.1f} cm")
        # grasp pose IK (hand open; it must not touch the object or the world)
        t = time.perf_counter()
        T_ik = g.frame @ np.linalg.inv(hand.grasp_frame(g.engage))
        Vw = self.vals(self.scene0)
        reach = self.ik(T_ik, self.q_open, None, seed)
        if not reach.success:
            far = reach.position_error > OUT_OF_REACH
            raise _Reject("grasp pose IK", "no IK (out of reach)" if far else "no IK within the solver's time", f"the closest IK solution is {reach.position_error * 1000:.1f} mm off")
        q_g = reach.q
        if not bool(Vw.valid(q_g[None])[0]):
            why = Vw.explain(q_g)
            r2 = self.ik(T_ik, q_g, Vw, seed + 1)
            if not r2.success:
                raise _Reject("grasp pose IK", _collision_reason("the grasp pose", why), why)
            q_g = r2.q
        st["generate grasp pose"] = StageResult("generate grasp pose", q_g, q_g, facts={"grasp": g.label, "width_m": round(g.width, 6), "object_point": [round(float(x), 6) for x in g.frame[:3, 3]]})
        st["grasp pose IK"] = StageResult("grasp pose IK", q_g, q_g, planner="IK", group=arm, time_s=time.perf_counter() - t, facts={"ik_link": link})
        a_world = tip_pose(pm, link, q_g)[:3, :3] @ hand.approach
        st["approach object"] = self.line("approach object", q_g, a_world, spec.approach, Vw, backward=True, what="along the hand's approach axis")
        q_pre = st["approach object"].start
        # allow (hand, object); close the hand
        allowed = tuple((ln, oid) for ln in hand.hand_links)
        sc_allow = self.scene0
        for ln in hand.hand_links:
            sc_allow = sc_allow.allow(ln, oid)
        st["allow collision (hand,object)"] = StageResult("allow collision (hand,object)", q_g, q_g, allowed=allowed, facts={"change": f"allow {', '.join(hand.hand_links)} to touch '{oid}'"})
        Va = self.vals(sc_allow)
        q_c = with_values(pm, q_g, hand.close_q)
        close, bad = hand_stage(pm, "close hand", hg, q_g, q_c, Va, (), allowed)
        if bad is not None:
            why = Va.explain(bad)
            raise _Reject("close hand", _collision_reason("hand when closed", why), why)
        close.facts = {"pose": hand.close_pose, "why": hand.close_reason}
        st["close hand"] = close
        # attach; allow (object, support); lift
        sc_att = sc_allow.attach(pm, oid, link, q_c)
        st["attach object"] = StageResult("attach object", q_c, q_c, attached=(oid,), allowed=allowed, facts={"change": f"attach '{oid}' to {link}"})
        sc_sup = sc_att
        for s in self.support:
            sc_sup = sc_sup.allow(oid, s)
        sup = allowed + tuple((oid, s) for s in self.support)
        st["allow collision (object,support)"] = StageResult("allow collision (object,support)", q_c, q_c, attached=(oid,), allowed=sup, facts={"change": f"allow '{oid}' to touch {', '.join(self.support) or '(nothing)'}"})
        Vs = self.vals(sc_sup)
        st["lift object"] = self.line("lift object", q_c, UP, spec.lift, Vs, backward=False, attached=(oid,), allowed=sup, what="world +z")
        q_lift = st["lift object"].end
        st["forbid collision (object,support)"] = StageResult("forbid collision (object,support)", q_lift, q_lift, attached=(oid,), allowed=allowed, facts={"change": "support collisions checked again"})
        # place pose IK with the same grasp; the lowering planned backwards from it
        t = time.perf_counter()
        G = np.linalg.inv(np.asarray(obj.pose, dtype=float)) @ tip_pose(pm, link, q_c)
        rp = self.ik(spec.place_pose(obj.pose) @ G, q_lift, Vs, seed + 2)
        if not rp.success:
            raise _Reject("place pose IK", "no IK at the place pose", f"{rp.position_error * 1000:.1f} mm off, {rp.rejected_in_collision} solutions in collision")
        q_place = rp.q
        st["place pose IK"] = StageResult("place pose IK", q_place, q_place, planner="IK", group=arm, attached=(oid,), allowed=sup, time_s=time.perf_counter() - t)
        st["lower object"] = self.line("lower object", q_place, -UP, spec.lower, Vs, backward=True, attached=(oid,), allowed=sup, what="world -z")
        q_pp = st["lower object"].start
        # release, forbid (hand, object), detach, retreat
        q_rel = with_values(pm, q_place, hand.open_q)
        rel, bad = hand_stage(pm, "release object", hg, q_place, q_rel, Vs, (oid,), sup)
        if bad is not None:
            why = Vs.explain(bad)
            raise _Reject("release object", _collision_reason("opening the hand", why), why)
        rel.facts = {"pose": hand.open_pose, "why": hand.open_reason}
        st["release object"] = rel
        st["forbid collision (hand,object)"] = StageResult("forbid collision (hand,object)", q_rel, q_rel, attached=(oid,), allowed=sup[len(allowed) :], facts={"change": "hand-object collisions checked again"})
        sc_det = replace(sc_att.detach(pm, oid, q_rel), allowed=self.scene0.allowed)
        st["detach object"] = StageResult("detach object", q_rel, q_rel, facts={"change": f"detach '{oid}' at its place pose"})
        Vd = self.vals(sc_det)
        a_place = tip_pose(pm, link, q_rel)[:3, :3] @ hand.approach
        st["retreat"] = self.line("retreat", q_rel, -a_place, spec.retreat, Vd, backward=False, what="against the hand's approach axis")
        q_ret = st["retreat"].end
        # the OMPL motions (Connect)
        Vatt = self.vals(sc_att)
        home = with_values(pm, self.q_home, {v: q_ret[pm.model.active_joint_names.index(v)] for v in pm.groups[hg].variables})
        for name, a, b, V, s, att, allow in (
            ("move to pick", self.q_open, q_pre, Vw, seed, (), ()),
            ("move to place", q_lift, q_pp, Vatt, seed + 3, (oid,), allowed),
            ("return home", q_ret, home, Vd, seed + 4, (), ()),
        ):
            r, why = connect(pm, arm, a, b, V, spec, s)
            if r is None:
                raise _Reject(name, f"no OMPL path ({name})", why)
            st[name] = StageResult(name, a, b, planner=f"OMPL {r.planner}", group=arm, joint_names=pm.groups[arm].variables, path=r.path, trajectory=r.trajectory, attached=att, allowed=allow, time_s=r.planning_time_s)
        order = [n for n, _ in STAGES]
        return [st[n] for n in order[order.index("move to pick") :]]
