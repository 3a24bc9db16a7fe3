"""Numeric inverse kinematics for a group's tip link: batched damped least squares.

Like MoveIt's KDL plugin, the solver honours kinematics.yaml's ``kinematics_solver_timeout``
(per attempt) and ``kinematics_solver_attempts``; it keeps a batch of candidates, the first
seeded from the given state and the others random within bounds, and restarts a candidate at a
new random configuration when it stalls or converges into a collision. Solutions are within the
joint bounds and (with a validity checker) collision-free; the one closest to the seed wins.

The Jacobian is analytic (world-frame axes and origins of the joints above the tip, mimic
multipliers folded into their master's column); orientation errors use the rotation-vector log map.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class IKOptions:
    """Options of :func:`solve_ik`.

    Attributes:
        timeout: Seconds per attempt (kinematics.yaml ``kinematics_solver_timeout``).
        attempts: Attempts (``kinematics_solver_attempts``); total budget = timeout × attempts.
        position_tolerance: [m].
        orientation_tolerance: [rad].
        batch: Candidates iterated together.
        damping: Levenberg–Marquardt damping λ.
        max_step: Largest joint change per iteration [rad]/[m].
        seed: Random restarts' seed.
    """

    timeout: float = 0.005
    attempts: int = 1
    position_tolerance: float = 1e-4
    orientation_tolerance: float = 1e-3
    batch: int = 8
    damping: float = 1e-3
    max_step: float = 0.3
    seed: int = 0


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`solve_ik`.

    Attributes:
        success: A solution within tolerance, within bounds and (if checked) collision-free.
        q: ``(n_dof,) float`` full configuration (the seed's other joints unchanged); best
            candidate even on failure.
        position_error: [m]; ``orientation_error``: [rad].
        iterations: Batch iterations run; ``restarts``: random restarts made.
        time_s: Wall time.
        rejected_in_collision: Converged candidates discarded because they collide.
    """

    success: bool
    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int
    restarts: int
    time_s: float
    rejected_in_collision: int = 0


class TipJacobian:
    """Pose and Jacobian of one link w.r.t. a group's variables, for batches."""

    def __init__(self, pm, group: str, tip: str | None = None):
        g = pm.group(group)
        model = pm.model
        tip = tip or g.tip_link
        if tip is None or not model.has_link(tip):
            raise PlanningError(f"group '{group}' has no tip link for IK (give one with --ik-link); links: {', '.join(g.links)}")
        self.pm = pm
        self.tip = tip
        self.tip_index = model.link_index(tip)
        self.idx = g.indices
        var_col = {v: i for i, v in enumerate(g.variables)}
        by_name = {j.name: j for j in model.joints}
        cols = []
        for ln in model.ancestors(tip)[:-1]:  # every link up to (not including) the root
            j = model.parent_joint(ln)
            if j is None or not j.is_single_dof:
                continue
            m, cur = 1.0, j
            while cur.mimic is not None:
                m *= cur.mimic.multiplier
                cur = by_name[cur.mimic.joint]
            if cur.name in var_col:
                kind = "prismatic" if j.type == "prismatic" else "revolute"
                cols.append((model.link_index(j.child), np.asarray(j.axis, dtype=float), kind, var_col[cur.name], m))
        if not cols:
            raise PlanningError(f"link '{tip}' does not move with group '{group}'s joints; no IK possible")
        self.cols = cols
        self.n = len(g.variables)

    def pose_and_jacobian(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Q (B, n_dof)`` → tip poses ``(B, 4, 4)`` and Jacobians ``(B, 6, n_vars)`` (world frame)."""
        T = self.pm.kin.forward(Q)
        Tt = T[:, self.tip_index]
        p = Tt[:, :3, 3]
        J = np.zeros((len(Q), 6, self.n))
        for child, axis, kind, col, m in self.cols:
            R = T[:, child, :3, :3]
            a = R @ axis  # (B, 3)
            if kind == "revolute":
                J[:, :3, col] += m * np.cross(a, p - T[:, child, :3, 3])
                J[:, 3:, col] += m * a
            else:
                J[:, :3, col] += m * a
        return Tt, J


def rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``(B, 3)`` rotation vectors of ``R_target · Rᵀ`` (world frame) [rad] (log map)."""
    E = R_target[None] @ np.transpose(R, (0, 2, 1))
    w = np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], axis=1)
    c = np.clip((np.trace(E, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(c)
    s = np.sin(angle)
    out = np.empty_like(w)
    small = angle < 1e-6
    out[small] = 0.5 * w[small]
    regular = ~small & (angle < np.pi - 1e-3)
    out[regular] = w[regular] * (angle[regular] / (2.0 * s[regular]))[:, None]
    near_pi = ~small & ~regular
    if near_pi.any():  # axis from the symmetric part; sign from the skew part
        from scipy.spatial.transform import Rotation

        out[near_pi] = Rotation.from_matrix(E[near_pi]).as_rotvec()
    return out


def solve_ik(
    pm,
    group: str,
    target: np.ndarray,
    seed_q: np.ndarray,
    *,
    validity=None,
    options: IKOptions | None = None,
    tip: str | None = None,
) -> IKResult:
    """Joint values of ``group`` that put its tip link at ``target``.

    Args:
        pm: Planning model.
        group: Group whose variables move.
        target: ``(4, 4)`` desired tip pose in the root (planning) frame.
        seed_q: ``(n_dof,)`` full configuration: the first candidate and the other joints' values.
        validity: A :class:`~setup_assist.runtime.validity.StateValidity` (None: no collision check).
        options: Timeout, attempts, tolerances.
        tip: Link to place (default: the group's tip link).
    """
    options = options or IKOptions()
    tj = TipJacobian(pm, group, tip)
    rng = np.random.default_rng(options.seed)
    idx = tj.idx
    lo = pm.limits.position[idx, 0]
    hi = pm.limits.position[idx, 1]
    seed_q = np.asarray(seed_q, dtype=float)
    B = max(1, options.batch)
    X = rng.uniform(lo, hi, size=(B, len(idx)))
    X[0] = np.clip(seed_q[idx], lo, hi)
    target = np.asarray(target, dtype=float)
    pt, Rt = target[:3, 3], target[:3, :3]
    budget = options.timeout * max(1, options.attempts)
    t0 = time.perf_counter()
    best_err = np.full(B, np.inf)
    stall = np.zeros(B, dtype=int)
    iters = restarts = rejected = 0
    best_q, best_pe, best_oe, best_score = seed_q.copy(), np.inf, np.inf, np.inf
    lam2 = options.damping**2
    while True:
        Q = np.repeat(seed_q[None], B, axis=0)
        Q[:, idx] = X
        T, J = tj.pose_and_jacobian(Q)
        ep = pt[None] - T[:, :3, 3]
        eo = rotation_error(Rt, T[:, :3, :3])
        pe = np.linalg.norm(ep, axis=1)
        oe = np.linalg.norm(eo, axis=1)
        score = pe + 0.1 * oe
        k = int(np.argmin(score))
        if score[k] < best_score:
            best_score, best_q, best_pe, best_oe = score[k], Q[k].copy(), pe[k], oe[k]
        conv = (pe <= options.position_tolerance) & (oe <= options.orientation_tolerance)
        if conv.any():
            ci = np.flatnonzero(conv)
            ok = validity.valid(Q[ci]) if validity is not None else np.ones(len(ci), dtype=bool)
            if ok.any():
                good = ci[ok]
                d = np.linalg.norm(X[good] - seed_q[idx], axis=1)
                w = good[int(np.argmin(d))]
                return IKResult(True, Q[w].copy(), float(pe[w]), float(oe[w]), iters, restarts, time.perf_counter() - t0, rejected)
            rejected += int((~ok).sum())
            X[ci] = rng.uniform(lo, hi, size=(len(ci), len(idx)))
            best_err[ci] = np.inf
            stall[ci] = 0
            restarts += len(ci)
        if time.perf_counter() - t0 > budget:
            return IKResult(False, best_q, float(best_pe), float(best_oe), iters, restarts, time.perf_counter() - t0, rejected)
        e = np.concatenate([ep, eo], axis=1)  # (B, 6)
        JJt = J @ np.transpose(J, (0, 2, 1)) + lam2 * np.eye(6)[None]
        dx = np.einsum("bij,bj->bi", np.transpose(J, (0, 2, 1)), np.linalg.solve(JJt, e[..., None])[..., 0])
        m = np.max(np.abs(dx), axis=1, keepdims=True)
        dx *= np.minimum(1.0, options.max_step / np.maximum(m, 1e-12))
        X = np.clip(X + dx, lo, hi)
        iters += 1
        improved = score < best_err - 1e-9
        best_err = np.where(improved, score, best_err)
        stall = np.where(improved, 0, stall + 1)
        stuck = stall > 8
        if stuck.any():
            si = np.flatnonzero(stuck)
            X[si] = rng.uniform(lo, hi, size=(len(si), len(idx)))
            best_err[si] = np.inf
            stall[si] = 0
            restarts += len(si)


def pose_from_xyzq(values) -> np.ndarray:
    """``x, y, z, qx, qy, qz, qw`` → ``(4, 4)``."""
    from setup_assist.runtime.scene import pose_matrix

    v = [float(x) for x in values]
    if len(v) != 7:
        raise PlanningError(f"a pose needs 7 numbers x,y,z,qx,qy,qz,qw; got {len(v)}")
    try:
        return pose_matrix(v[:3], v[3:])
    except ValueError as e:
        raise PlanningError(str(e)) from None
