"""Pilz's trajectory generators: PTP (joint space), LIN (straight line), CIRC (arc), deterministic.

Semantics of ``pilz_industrial_motion_planner``:

- **PTP**: a trapezoidal profile per joint under the group's *most strict* joint limits
  (smallest velocity, acceleration, deceleration × the scaling factors); the slowest joint leads
  and every other joint is fully synchronized to its three phase durations. Sampled every
  ``sampling_time`` (0.1 s) and at the end, velocities and accelerations analytic. A goal closer
  than 0.001 rad in every joint gives one point.
- **LIN**: the tool moves on a straight line, orientation by single-axis interpolation; the
  path length is ``max(translation, eqradius × rotation angle)`` with ``eqradius =
  max_trans_vel / max_rot_vel``; one trapezoidal profile over it (``max_trans_vel`` and
  ``max_trans_acc`` × the scaling factors). Each sample is solved by IK seeded with the previous
  solution; joint velocities and accelerations are finite differences, checked against the
  per-joint limits as ``verifySampleJointLimits`` does (unscaled).
- **CIRC**: as LIN on a circular arc through an ``interim`` point or around a ``center`` point
  (start and goal must be at the same distance from the center, within 1 cm; start, goal and
  interim/center must span a plane).

Refusals name the reason: a limit (joint, value, limit), an unreachable waypoint (time, position)
or a singularity (the smallest singular value of the tip Jacobian where it failed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.pilz.limits import group_joint_limits, read_cartesian_limits
from setup_assist.runtime.pilz.profile import Trapezoid, sample_times
from setup_assist.runtime.timing import JointTrajectory, densify

#: Pilz's defaults.
SAMPLING_TIME = 0.1
MIN_MOVEMENT = 0.001
MAX_RADIUS_DIFF = 1e-2
MAX_COLINEAR_NORM = 1e-5
#: Below this smallest singular value of the tip Jacobian a failure is reported as a singularity.
SINGULAR_SIGMA = 1e-2

PLANNERS = ("PTP", "LIN", "CIRC")


@dataclass(frozen=True)
class PilzRequest:
    """A Pilz motion.

    Attributes:
        planner: ``PTP``, ``LIN`` or ``CIRC``.
        goal_q: ``(n_dof,)`` full goal configuration (None: ``goal_pose``).
        goal_pose: ``(4, 4)`` goal pose of the tip in the planning frame.
        aux_point: CIRC's interim or center point ``(3,)`` in the planning frame.
        aux_kind: ``interim`` or ``center``.
        velocity_scaling / acceleration_scaling: Factors in (0, 1].
        tip: Link that moves on the line/arc (default: the group's tip).
        sampling_time: Output sample period [s].
    """

    planner: str
    goal_q: np.ndarray | None = None
    goal_pose: np.ndarray | None = None
    aux_point: np.ndarray | None = None
    aux_kind: str = "interim"
    velocity_scaling: float = 0.1
    acceleration_scaling: float = 0.1
    tip: str | None = None
    sampling_time: float = SAMPLING_TIME


class PilzRefusal(PlanningError):
    """Pilz refused the motion; ``reason`` is ``limit``, ``unreachable``, ``singularity``, ``invalid``."""

    def __init__(self, message: str, reason: str, **kw):
        super().__init__(message, **kw)
        self.reason = reason


def ptp(pm, group: str, start: np.ndarray, goal: np.ndarray, req: PilzRequest) -> JointTrajectory:
    """PTP from full configuration ``start`` to the group values of ``goal``."""
    g = pm.group(group)
    jl = group_joint_limits(pm, group)
    q0, q1 = start[g.indices], goal[g.indices]
    lo, hi = jl.position[:, 0], jl.position[:, 1]
    out = np.flatnonzero((q1 < lo - 1e-9) | (q1 > hi + 1e-9))
    if len(out):
        i = int(out[0])
        raise PilzRefusal(
            f"PTP goal violates the position limit of {g.variables[i]}: {q1[i]:.6g} outside [{lo[i]:.6g}, {hi[i]:.6g}]",
            "limit",
        )
    if np.all(np.abs(q1 - q0) < MIN_MOVEMENT):
        z = np.zeros((1, len(q0)))
        return JointTrajectory(g.variables, np.array([req.sampling_time]), q0[None].copy(), z, z.copy())
    v, a, d = jl.most_strict()
    v, a, d = v * req.velocity_scaling, a * req.acceleration_scaling, d * req.acceleration_scaling
    profs = [Trapezoid.fastest(float(x0), float(x1), v, a, d) for x0, x1 in zip(q0, q1)]
    lead = max(range(len(profs)), key=lambda i: profs[i].duration)
    L = profs[lead]
    profs = [
        p if i == lead else Trapezoid.with_durations(p.p0, p.p0 + p.sign * p.distance, L.t1, L.t2, L.t3)
        for i, p in enumerate(profs)
    ]
    t = sample_times(L.duration, req.sampling_time)
    S = [p.sample(t) for p in profs]
    q = np.stack([s[0] for s in S], axis=1)
    qd = np.stack([s[1] for s in S], axis=1)
    qdd = np.stack([s[2] for s in S], axis=1)
    q[-1] = q1
    qd[-1] = 0.0
    qdd[-1] = 0.0
    return JointTrajectory(
        g.variables,
        t,
        q,
        qd,
        qdd,
        curve=lambda u: q0 + np.outer(u, q1 - q0),
        curve_length=float(np.max(np.abs(q1 - q0))),
    )


# ---------------------------------------------------------------------------------------------
# Cartesian generators


def _rotvec_between(R0: np.ndarray, R1: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return (Rotation.from_matrix(R1) * Rotation.from_matrix(R0).inv()).as_rotvec()


def _rot_at(R0: np.ndarray, rv: np.ndarray, u: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return (Rotation.from_rotvec(np.outer(u, rv)) * Rotation.from_matrix(R0)).as_matrix()


@dataclass(frozen=True)
class _CartPath:
    """Positions ``pos(u)`` for ``u ∈ [0, 1]`` plus the translation length of the path."""

    kind: str
    p0: np.ndarray
    p1: np.ndarray
    trans_length: float
    center: np.ndarray | None = None
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    radius: float = 0.0
    angle: float = 0.0

    def pos(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)[:, None]
        if self.kind == "line":
            return self.p0 + u * (self.p1 - self.p0)
        th = u * self.angle
        return self.center + self.radius * (self.x * np.cos(th) + self.y * np.sin(th))


def _circle(ps: np.ndarray, pg: np.ndarray, aux: np.ndarray, kind: str) -> _CartPath:
    if kind == "center":
        c = aux
        a, b = float(np.linalg.norm(ps - c)), float(np.linalg.norm(pg - c))
        if abs(a - b) > MAX_RADIUS_DIFF:
            raise PilzRefusal(
                f"CIRC: start and goal are at different distances from the center ({a:.4f} m vs {b:.4f} m; "
                f"Pilz allows {MAX_RADIUS_DIFF * 100:g} cm)",
                "invalid",
            )
        if a < 1e-6:
            raise PilzRefusal("CIRC: the start is on the center point (the circle is too small)", "invalid")
        x = (ps - c) / a
        w = np.cross(ps - c, pg - c)
        if np.linalg.norm(w) < MAX_COLINEAR_NORM:
            raise PilzRefusal(
                "CIRC: start, center and goal are collinear, so the circle has no plane (give an interim point instead)",
                "invalid",
            )
        n = w / np.linalg.norm(w)
        y = np.cross(n, x)
        ang = float(np.arctan2((pg - c) @ y, (pg - c) @ x))  # in (0, pi): the short arc
        return _CartPath("arc", ps, pg, a * ang, c, x, y, a, ang)
    # interim: circumcenter of start, interim, goal
    u, v = aux - ps, pg - ps
    w = np.cross(u, v)
    ww = float(w @ w)
    if math.sqrt(ww) < MAX_COLINEAR_NORM:
        raise PilzRefusal("CIRC: start, interim and goal are collinear, so the circle has no plane", "invalid")
    c = ps + (np.cross(w, u) * (v @ v) + np.cross(v, w) * (u @ u)) / (2.0 * ww)
    r = float(np.linalg.norm(ps - c))
    x = (ps - c) / r
    n = w / math.sqrt(ww)
    y = np.cross(n, x)
    th_i = float(np.arctan2((aux - c) @ y, (aux - c) @ x)) % (2 * np.pi)
    th_g = float(np.arctan2((pg - c) @ y, (pg - c) @ x)) % (2 * np.pi)
    ang = th_g if th_g > th_i else th_g - 2 * np.pi
    return _CartPath("arc", ps, pg, r * abs(ang), c, x, y, r, ang)


#: Damped least squares iterations per Cartesian sample (a fixed count, not a time budget, so
#: the result does not depend on the machine's load).
IK_ITERATIONS = 60
IK_POSITION_TOLERANCE = 1e-5
IK_ORIENTATION_TOLERANCE = 1e-4


def _ik_from_seed(tj, pm, group: str, T: np.ndarray, seed: np.ndarray, validity) -> np.ndarray | None:
    """IK of ``T`` by damped least squares from ``seed`` only (no random restarts: no branch jumps)."""
    from setup_assist.runtime.ik import rotation_error

    g = pm.group(group)
    idx = g.indices
    lo, hi = pm.limits.position[idx, 0], pm.limits.position[idx, 1]
    q = np.asarray(seed, dtype=float).copy()
    for _ in range(IK_ITERATIONS):
        Tq, J = tj.pose_and_jacobian(q[None])
        ep = T[:3, 3] - Tq[0, :3, 3]
        eo = rotation_error(T[:3, :3], Tq[0, :3, :3][None])[0]
        if np.linalg.norm(ep) <= IK_POSITION_TOLERANCE and np.linalg.norm(eo) <= IK_ORIENTATION_TOLERANCE:
            if validity is not None and not bool(validity.valid(q[None])[0]):
                return None
            return q
        e = np.concatenate([ep, eo])
        Jq = J[0]
        dx = Jq.T @ np.linalg.solve(Jq @ Jq.T + 1e-6 * np.eye(6), e)
        m = float(np.max(np.abs(dx)))
        if m > 0.3:
            dx *= 0.3 / m
        q[idx] = np.clip(q[idx] + dx, lo, hi)
    return None


def _sigma_min(tj, q: np.ndarray) -> float:
    _, J = tj.pose_and_jacobian(q[None])
    return float(np.linalg.svd(J[0], compute_uv=False).min())


def cartesian(
    pm, group: str, start: np.ndarray, goal_pose: np.ndarray, req: PilzRequest, validity=None
) -> tuple[JointTrajectory, dict]:
    """LIN or CIRC (``req.planner``) from ``start`` to ``goal_pose``; returns the trajectory and facts."""
    from setup_assist.runtime.ik import TipJacobian

    g = pm.group(group)
    jl = group_joint_limits(pm, group)
    cl = read_cartesian_limits(pm.layout)
    tj = TipJacobian(pm, group, req.tip)
    T0 = tj.pose_and_jacobian(np.asarray(start, dtype=float)[None])[0][0]
    T1 = np.asarray(goal_pose, dtype=float)
    p0, p1 = T0[:3, 3], T1[:3, 3]
    if req.planner == "LIN":
        path = _CartPath("line", p0, p1, float(np.linalg.norm(p1 - p0)))
    else:
        if req.aux_point is None:
            raise PilzRefusal("CIRC needs an interim point (--via-pose) or a center point (--center-pose)", "invalid")
        path = _circle(p0, p1, np.asarray(req.aux_point, dtype=float), req.aux_kind)
    rv = _rotvec_between(T0[:3, :3], T1[:3, :3])
    rot_angle = float(np.linalg.norm(rv))
    eqradius = cl.max_trans_vel / cl.max_rot_vel
    length = max(path.trans_length, eqradius * rot_angle)
    vmax = req.velocity_scaling * cl.max_trans_vel
    amax = req.acceleration_scaling * cl.max_trans_acc
    prof = Trapezoid.fastest(0.0, max(length, np.finfo(float).eps), vmax, amax, amax)
    t = sample_times(prof.duration, req.sampling_time)
    s, _, _ = prof.sample(t)
    u = s / length if length > 0 else np.ones_like(s)
    u[-1] = 1.0
    P = path.pos(u)
    P[-1] = p1
    R = _rot_at(T0[:3, :3], rv, u)
    if pm.kinematics.get(group) is None:
        raise PilzRefusal(
            f"group '{group}' has no kinematics.yaml entry, so Pilz {req.planner} has no IK solver", "invalid"
        )
    q_prev = np.asarray(start, dtype=float).copy()
    rows = [q_prev[g.indices].copy()]
    v_last = np.zeros(len(g.indices))
    names = g.variables
    for k in range(1, len(t)):
        T = np.eye(4)
        T[:3, :3] = R[k]
        T[:3, 3] = P[k]
        rq = _ik_from_seed(tj, pm, group, T, q_prev, validity)
        if rq is None:
            sig = _sigma_min(tj, q_prev)
            if sig < SINGULAR_SIGMA:
                raise PilzRefusal(
                    f"{req.planner}: the path passes a singularity near t = {t[k]:.2f} s at ({', '.join(f'{x:.3f}' for x in P[k])}) "
                    f"(smallest singular value of the tip Jacobian {sig:.2e})",
                    "singularity",
                )
            raise PilzRefusal(
                f"{req.planner}: no {'collision-free ' if validity is not None else ''}IK solution for the waypoint at "
                f"t = {t[k]:.2f} s, position ({', '.join(f'{x:.3f}' for x in P[k])}): unreachable",
                "unreachable",
            )
        qk = rq[g.indices]
        dt_cur = t[k] - t[k - 1]
        vel = (qk - rows[-1]) / dt_cur
        acc = (vel - v_last) / (req.sampling_time + dt_cur) * 2.0
        bad = np.flatnonzero(np.abs(vel) > jl.velocity * (1 + 1e-9))
        what = "velocity"
        if not len(bad):
            speeding = np.abs(v_last) <= np.abs(vel)
            lim_a = np.where(speeding, jl.acceleration, jl.deceleration)
            bad = np.flatnonzero(np.abs(acc) > lim_a * (1 + 1e-9))
            what = "acceleration"
        if len(bad):
            i = int(bad[0])
            sig = _sigma_min(tj, rq)
            val, lim = (
                (vel[i], jl.velocity[i])
                if what == "velocity"
                else (acc[i], (jl.acceleration if abs(v_last[i]) <= abs(vel[i]) else jl.deceleration)[i])
            )
            if sig < SINGULAR_SIGMA:
                raise PilzRefusal(
                    f"{req.planner}: the path passes a singularity near t = {t[k]:.2f} s (smallest singular value "
                    f"{sig:.2e}); joint {names[i]} would need {what} {abs(val):.3g} > limit {lim:.3g}",
                    "singularity",
                )
            raise PilzRefusal(
                f"{req.planner}: joint {what} limit of {names[i]} violated at t = {t[k]:.2f} s: {abs(val):.4g} > {lim:.4g}; "
                f"lower the {'velocity' if what == 'velocity' else 'acceleration'} scaling factor",
                "limit",
            )
        if validity is not None:
            seg = densify(np.stack([rows[-1], qk]), 0.01)
            Q = np.repeat(rq[None], len(seg), axis=0)
            Q[:, g.indices] = seg
            bad_i = validity.first_invalid(Q)
            if bad_i >= 0:
                raise PilzRefusal(
                    f"{req.planner}: the motion collides near t = {t[k]:.2f} s: {validity.explain(Q[bad_i])}",
                    "collision",
                )
        rows.append(qk)
        v_last = vel
        q_prev = rq
    Q = np.array(rows)
    dt = np.diff(t)
    V = np.zeros_like(Q)
    A = np.zeros_like(Q)
    if len(Q) > 2:
        V[1:-1] = (Q[1:-1] - Q[:-2]) / dt[:-1, None]
        A[1:-1] = (V[1:-1] - V[:-2]) / (dt[:-1, None] + req.sampling_time) * 2.0
    facts = {
        "path_length_m": path.trans_length,
        "rotation_rad": rot_angle,
        "profile_length": length,
        "max_trans_vel": vmax,
        "max_trans_acc": amax,
        "tip": tj.tip,
    }
    return JointTrajectory(names, t, Q, V, A), facts
