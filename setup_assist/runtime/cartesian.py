"""Cartesian (straight-line) paths of a group's tip, MoveIt's ``computeCartesianPath``.

The tip moves from its start pose through the given waypoint poses, with positions linearly
interpolated and orientations slerped, at most ``eef_step`` metres (and ``max_rotation_step``
radians) apart. Every interpolated pose is solved by IK seeded from the previous solution (no
random restarts: the arm must not jump to another branch); the path stops at the first pose
with no IK solution, a collision, or a joint-space jump. The achieved ``fraction`` (0..1) is
reported like MoveIt's return value.

Jump detection is MoveIt's relative test: with ``d_i`` the joint-space distance between
consecutive solutions, the path is cut before the first ``d_i > jump_threshold · mean(d)``.
``jump_threshold = 0`` disables the test in MoveIt, which lets the arm flip through a
singularity or to another IK branch between two points at full speed: it is refused here.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.ik import IKOptions, TipJacobian, solve_ik
from setup_assist.runtime.timing import JointTrajectory, densify
from setup_assist.runtime.totg import totg

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CartesianResult:
    """Outcome of :func:`cartesian_path`.

    Attributes:
        fraction: Share of the interpolated poses reached (MoveIt's return value).
        path: ``(m, n_vars)`` joint values of the reached poses (start included).
        trajectory: Timed trajectory of ``path`` (None if not requested or < 2 points).
        message: Why the path stopped early (empty when fraction is 1).
        joint_names: Columns of ``path``.
    """

    fraction: float
    path: np.ndarray
    trajectory: JointTrajectory | None
    message: str
    joint_names: tuple[str, ...]

    def to_dict(self) -> dict:
        """JSON with ``fraction`` and the JointTrajectory-shaped trajectory."""
        out = {"fraction": round(self.fraction, 6), "message": self.message}
        if self.trajectory is not None:
            out.update(self.trajectory.to_dict())
        else:
            out["joint_names"] = list(self.joint_names)
            out["points"] = [{"positions": [round(float(x), 9) for x in p]} for p in self.path]
        return out


def _slerp_poses(T0: np.ndarray, T1: np.ndarray, eef_step: float, rot_step: float) -> list[np.ndarray]:
    from scipy.spatial.transform import Rotation, Slerp

    dp = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    rots = Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]]))
    dr = float((rots[1] * rots[0].inv()).magnitude())
    from setup_assist.runtime.timing import check_state_count

    check_state_count(max(dp / eef_step, dr / rot_step), "Cartesian path (distance / --eef-step)")
    k = max(1, int(np.ceil(max(dp / eef_step, dr / rot_step))))
    ts = np.arange(1, k + 1) / k
    R = Slerp([0.0, 1.0], rots)(ts).as_matrix()
    out = []
    for t, Ri in zip(ts, R):
        T = np.eye(4)
        T[:3, :3] = Ri
        T[:3, 3] = T0[:3, 3] + t * (T1[:3, 3] - T0[:3, 3])
        out.append(T)
    return out


def cartesian_path(
    pm,
    group: str,
    start_q: np.ndarray,
    waypoints: list[np.ndarray],
    *,
    eef_step: float = 0.01,
    jump_threshold: float = 2.0,
    max_rotation_step: float = 0.05,
    validity=None,
    tip: str | None = None,
    parameterize: bool = True,
    velocity_scaling: float | None = None,
    acceleration_scaling: float | None = None,
    ik_timeout: float | None = None,
) -> CartesianResult:
    """Follow straight lines of the tip through ``waypoints`` (poses in the planning frame).

    ``ik_timeout``: seconds for each waypoint's IK (default: kinematics.yaml's
    ``kinematics_solver_timeout``, as MoveIt).

    Raises:
        PlanningError: bad ``eef_step``, ``jump_threshold`` of 0 (refused) or negative, invalid start.
    """
    if not (eef_step > 0):
        raise PlanningError(f"eef_step must be > 0 m, got {eef_step}")
    if jump_threshold == 0:
        raise PlanningError(
            "jump_threshold 0 disables MoveIt's joint-space jump check: between two close tip poses the "
            "arm may flip to another IK branch or through a singularity at full speed. Use a relative "
            "threshold such as 2.0 (a step may be at most 2x the mean step)"
        )
    if jump_threshold < 0:
        raise PlanningError(f"jump_threshold must be > 0, got {jump_threshold}")
    g = pm.group(group)
    tj = TipJacobian(pm, group, tip)
    start_q = np.asarray(start_q, dtype=float)
    if validity is not None and not bool(validity.valid(start_q[None])[0]):
        raise PlanningError(f"start state is invalid: {validity.explain(start_q)}")
    T0, _ = tj.pose_and_jacobian(start_q[None])
    poses: list[np.ndarray] = []
    cur = T0[0]
    for W in waypoints:
        poses += _slerp_poses(cur, np.asarray(W, dtype=float), eef_step, max_rotation_step)
        cur = np.asarray(W, dtype=float)
    ks = pm.kinematics.get(group)
    ik_opt = IKOptions(timeout=ik_timeout or (ks.timeout if ks else 0.005), attempts=1, batch=1)
    qs = [start_q.copy()]
    message = ""
    for i, T in enumerate(poses):
        r = solve_ik(pm, group, T, qs[-1], validity=validity, options=ik_opt, tip=tj.tip)
        if not r.success:
            what = "collision-free IK solution meeting the path constraints" if getattr(validity, "constraints", None) else "collision-free IK solution"
            message = f"no {what} for waypoint {i + 1} of {len(poses)}"
            why = validity.explain(r.q) if validity is not None and r.rejected_in_collision else None
            if why:
                message += f" (the solution found collides: {why})"
            break
        # the motion between consecutive solutions must be collision-free too
        if validity is not None:
            seg = densify(np.stack([qs[-1][g.indices], r.q[g.indices]]), 0.01)
            Q = np.repeat(qs[-1][None], len(seg), axis=0)
            Q[:, g.indices] = seg
            if not bool(np.all(validity.valid(Q))):
                message = f"the motion to waypoint {i + 1} of {len(poses)} collides: {validity.explain(Q[validity.first_invalid(Q)])}"
                break
        qs.append(r.q)
    P = np.array([q[g.indices] for q in qs])
    # MoveIt's relative jump test
    if len(P) > 2:
        d = np.sum(np.abs(np.diff(P, axis=0)), axis=1)
        thresh = jump_threshold * float(np.mean(d))
        jumps = np.flatnonzero(d > thresh)
        if len(jumps):
            cut = int(jumps[0]) + 1
            message = f"joint-space jump between waypoints {cut - 1} and {cut} ({d[cut - 1]:.3g} > {jump_threshold:g} x mean step {np.mean(d):.3g})"
            P = P[:cut]
    fraction = (len(P) - 1) / len(poses) if poses else 1.0
    traj = None
    if parameterize and len(P) >= 2:
        lim = pm.limits
        # move_group's compute_cartesian_path times the path with TOTG (default parameters)
        traj = totg(
            P,
            g.variables,
            lim.velocity[g.indices],
            lim.acceleration[g.indices],
            velocity_scaling=velocity_scaling or lim.velocity_scaling,
            acceleration_scaling=acceleration_scaling or lim.acceleration_scaling,
        )
    return CartesianResult(float(fraction), P, traj, message, g.variables)
