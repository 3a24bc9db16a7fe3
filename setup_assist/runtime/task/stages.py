"""Stage results of a pick-and-place task and the motions of its stages.

Stages are MTC's demo stages, in its order; each is one of its stage types:
``CurrentState``, ``MoveTo`` (the hand, joint interpolation), ``Connect`` (OMPL, through
:func:`setup_assist.runtime.planner.plan`), ``MoveRelative`` (a Cartesian line of the IK link,
:func:`setup_assist.runtime.cartesian.cartesian_path`), ``GenerateGraspPose``/``ComputeIK`` and
``ModifyPlanningScene`` (no motion: a change of the planning scene).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from setup_assist.runtime.timing import JointTrajectory, densify
from setup_assist.runtime.totg import totg

#: Least wall time [s] for each Cartesian waypoint's IK. Seeded from the previous waypoint it
#: converges in a few iterations; kinematics.yaml's timeout (MSA writes 0.005 s) made the outcome
#: depend on the machine's load.
CARTESIAN_IK_TIMEOUT = 0.05

#: The stages, in MTC demo order: ``(name, MTC stage type)``.
STAGES = (
    ("current state", "CurrentState"),
    ("open hand", "MoveTo"),
    ("move to pick", "Connect"),
    ("approach object", "MoveRelative"),
    ("generate grasp pose", "GenerateGraspPose"),
    ("grasp pose IK", "ComputeIK"),
    ("allow collision (hand,object)", "ModifyPlanningScene"),
    ("close hand", "MoveTo"),
    ("attach object", "ModifyPlanningScene"),
    ("allow collision (object,support)", "ModifyPlanningScene"),
    ("lift object", "MoveRelative"),
    ("forbid collision (object,support)", "ModifyPlanningScene"),
    ("move to place", "Connect"),
    ("lower object", "MoveRelative"),
    ("place pose IK", "ComputeIK"),
    ("release object", "MoveTo"),
    ("forbid collision (hand,object)", "ModifyPlanningScene"),
    ("detach object", "ModifyPlanningScene"),
    ("retreat", "MoveRelative"),
    ("return home", "Connect"),
)
STAGE_INDEX = {n: i for i, (n, _) in enumerate(STAGES)}
STAGE_KIND = dict(STAGES)


@dataclass
class StageResult:
    """One stage of the solution.

    Attributes:
        name: MTC's stage name; ``kind``: its stage type.
        planner: ``OMPL <config>``, ``cartesian``, ``joint interpolation``, or ``""`` (no motion).
        group: The group that moves (None: no motion).
        start, end: ``(n_dof,)`` full configurations before and after.
        path: ``(m, n_vars)`` waypoints of ``group``'s variables (start and end included).
        trajectory: The timed trajectory of ``path``.
        attached: Objects attached to the robot during the stage; ``allowed``: extra allowed pairs.
        time_s: Planning time of the stage [s].
        facts: Stage details (distance travelled, grasp chosen, scene change, ...).
    """

    name: str
    start: np.ndarray
    end: np.ndarray
    planner: str = ""
    group: str | None = None
    joint_names: tuple[str, ...] = ()
    path: np.ndarray | None = None
    trajectory: JointTrajectory | None = None
    attached: tuple[str, ...] = ()
    allowed: tuple[tuple[str, str], ...] = ()
    time_s: float = 0.0
    facts: dict = field(default_factory=dict)

    @property
    def kind(self) -> str:
        return STAGE_KIND[self.name]

    def to_dict(self, joint_names: tuple[str, ...]) -> dict:
        """JSON of the stage (positions rounded to 1e-9)."""
        r = lambda q: {n: round(float(v), 9) for n, v in zip(joint_names, q)}  # noqa: E731
        out = {
            "name": self.name,
            "stage_type": self.kind,
            "planner": self.planner,
            "group": self.group,
            "time_s": round(self.time_s, 6),
            "attached": list(self.attached),
            "allowed": [list(p) for p in self.allowed],
            "start_state": r(self.start),
            "end_state": r(self.end),
            "facts": self.facts,
        }
        if self.trajectory is not None:
            out["trajectory"] = self.trajectory.to_dict()
            out["duration_s"] = round(self.trajectory.duration, 6)
        elif self.path is not None:
            out["trajectory"] = {"joint_names": list(self.joint_names), "points": [{"positions": [round(float(x), 9) for x in p]} for p in self.path]}
        return out


def time_path(pm, group: str, P: np.ndarray) -> JointTrajectory | None:
    """TOTG of a group's path (None for a path that does not move)."""
    g = pm.group(group)
    if len(P) < 2 or float(np.max(np.abs(P[-1] - P[0]))) < 1e-12 and len(P) == 2:
        return None
    lim = pm.limits
    return totg(P, g.variables, lim.velocity[g.indices], lim.acceleration[g.indices], velocity_scaling=lim.velocity_scaling, acceleration_scaling=lim.acceleration_scaling)


def interpolate(pm, group: str, q_from: np.ndarray, q_to: np.ndarray, validity, step: float = 0.002):
    """MTC's JointInterpolationPlanner: a straight joint-space line of ``group``, checked every
    ``step`` (rad or m). Returns ``(path (m, n_vars), full states (k, n_dof), first bad state or None)``."""
    g = pm.group(group)
    a, b = q_from[g.indices], q_to[g.indices]
    seg = densify(np.stack([a, b]), step) if float(np.max(np.abs(b - a), initial=0)) > 0 else np.stack([a, b])
    Q = np.repeat(q_from[None], len(seg), axis=0)
    Q[:, g.indices] = seg
    bad = validity.first_invalid(Q)
    return np.stack([a, b]), Q, (Q[bad] if bad >= 0 else None)


def hand_stage(pm, name: str, group: str, q_from, q_to, validity, attached, allowed) -> tuple[StageResult, np.ndarray | None]:
    """A ``MoveTo`` of the hand; the first invalid state (or None)."""
    t0 = time.perf_counter()
    P, _, bad = interpolate(pm, group, q_from, q_to, validity)
    res = StageResult(
        name,
        q_from.copy(),
        q_to.copy(),
        planner="joint interpolation",
        group=group,
        joint_names=pm.group(group).variables,
        path=P,
        trajectory=time_path(pm, group, P) if bad is None else None,
        attached=attached,
        allowed=allowed,
    )
    res.time_s = time.perf_counter() - t0
    return res, bad


def full_path(pm, group: str, base: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``(m, n_dof)`` full states of a group path over ``base``."""
    g = pm.group(group)
    Q = np.repeat(np.asarray(base, dtype=float)[None], len(P), axis=0)
    Q[:, g.indices] = P
    return Q


def tip_pose(pm, link: str, q: np.ndarray) -> np.ndarray:
    """``(4, 4)`` world pose of ``link`` at ``q``."""
    return pm.kin.forward(np.asarray(q, dtype=float)[None])[0][pm.model.link_index(link)]


def relative_move(pm, group: str, link: str, q: np.ndarray, direction: np.ndarray, dmax: float, validity, *, backward: bool = False):
    """MTC's ``MoveRelative``: the IK link along the world ``direction`` by up to ``dmax``, in a
    straight line. ``backward``: computed from the end state ``q`` backwards (MTC's generator-side
    stages such as the approach: the line is planned from the grasp, then reversed).

    Returns:
        ``(path (m, n_vars) in motion order, distance reached [m], message, end state (n_dof,))``.
    """
    from setup_assist.errors import PlanningError
    from setup_assist.runtime.cartesian import cartesian_path

    T = tip_pose(pm, link, q)
    W = T.copy()
    W[:3, 3] = T[:3, 3] + (-1 if backward else 1) * dmax * np.asarray(direction, dtype=float)
    ks = pm.kinematics.get(group)
    timeout = max(CARTESIAN_IK_TIMEOUT, ks.timeout if ks else 0.0)
    try:
        r = cartesian_path(pm, group, q, [W], eef_step=0.005, jump_threshold=4.0, validity=validity, tip=link, parameterize=False, ik_timeout=timeout)
    except PlanningError as e:  # its start state is invalid in this stage's scene
        g = pm.group(group)
        return np.asarray(q, dtype=float)[g.indices][None], 0.0, e.message, np.asarray(q, dtype=float)
    P = r.path
    dist = r.fraction * dmax
    far = full_path(pm, group, q, P[-1:])[0]
    if backward:
        P = P[::-1]
    return P, dist, r.message, far


def connect(pm, group: str, q_from: np.ndarray, q_to: np.ndarray, validity, spec, seed: int):
    """MTC's ``Connect``: an OMPL plan of ``group`` (the package's planner config)."""
    from setup_assist.errors import PlanningError
    from setup_assist.runtime.planner import PlanOptions, plan

    try:
        r = plan(pm, group, q_from, q_to, validity, PlanOptions(planner=spec.planner, time=spec.time, seed=seed))
    except PlanningError as e:
        return None, e.message
    if not r.success:
        return None, f"{r.status}: {r.message}"
    return r, ""
