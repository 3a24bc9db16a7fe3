"""Time parameterization under joint velocity and acceleration limits (TOTG-like, via toppra).

The geometric path (straight segments between planner waypoints, as they were collision
checked) is sampled densely, fitted with a cubic spline in a normalised path parameter, and
timed by TOPP-RA under ``|q̇| ≤ v·scale_v`` and ``|q̈| ≤ a·scale_a``. TOPP-RA enforces the
limits at its grid points only; the trajectory is then evaluated densely and uniformly slowed
down (``t → k·t``, velocities ``/k``, accelerations ``/k²``) until no sample exceeds a limit, so
every output point is within the limits by construction.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import PlanningError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class JointTrajectory:
    """A timed trajectory, shaped like ``trajectory_msgs/JointTrajectory``.

    Attributes:
        joint_names: Columns of the arrays.
        time_from_start: ``(n,) float`` [s], starting at 0.
        positions: ``(n, n_joints) float`` [rad]/[m].
        velocities: ``(n, n_joints) float`` [rad/s]/[m/s].
        accelerations: ``(n, n_joints) float`` [rad/s²]/[m/s²].
    """

    joint_names: tuple[str, ...]
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    curve: Callable[[np.ndarray], np.ndarray] | None = field(default=None, repr=False, compare=False)
    curve_length: float = 0.0

    @property
    def duration(self) -> float:
        """Time of the last point [s]."""
        return float(self.time_from_start[-1]) if len(self.time_from_start) else 0.0

    def to_dict(self) -> dict:
        """``{"joint_names": [...], "points": [{"time_from_start", "positions", "velocities", "accelerations"}]}``."""
        pts = [
            {
                "time_from_start": round(float(t), 9),
                "positions": [round(float(x), 9) for x in p],
                "velocities": [round(float(x), 9) for x in v],
                "accelerations": [round(float(x), 9) for x in a],
            }
            for t, p, v, a in zip(self.time_from_start, self.positions, self.velocities, self.accelerations)
        ]
        return {"joint_names": list(self.joint_names), "points": pts}


def densify(waypoints: np.ndarray, max_step: float) -> np.ndarray:
    """Insert points on the straight segments so no joint moves more than ``max_step`` per step.

    Args:
        waypoints: ``(m, n) float``.
        max_step: Largest per-joint change between consecutive output rows.

    Returns:
        ``(k, n) float`` with the original waypoints included.
    """
    w = np.asarray(waypoints, dtype=float)
    if len(w) < 2:
        return w.copy()
    with np.errstate(all="ignore"):
        ks = np.ceil(np.max(np.abs(np.diff(w, axis=0)), axis=1) / max_step)
    check_state_count(float(ks.sum()) if np.all(np.isfinite(ks)) else math.inf, "densified path")
    out = [w[:1]]
    for a, b, kf in zip(w[:-1], w[1:], ks):
        k = max(1, int(kf))
        t = np.arange(1, k + 1)[:, None] / k
        out.append(a + (b - a) * t)
    return np.concatenate(out)


#: Most states a path may be expanded to (densified, resampled or re-checked): beyond it the
#: path is absurdly long for its resolution and planning refuses instead of exhausting memory.
MAX_PATH_STATES = 1_000_000


def check_state_count(n: float, what: str) -> None:
    """Refuse to build more than :data:`MAX_PATH_STATES` states for ``what``.

    Raises:
        PlanningError: ``n`` is over the cap (or not finite).
    """
    if not n <= MAX_PATH_STATES:
        raise PlanningError(
            f"the {what} would need {n:.3g} states, over the cap of {MAX_PATH_STATES:,}; the path is absurdly long "
            "for its resolution (joint ranges of thousands of rad or m?). Plan between closer configurations"
        )


def _dedupe(points: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    keep = [0]
    for i in range(1, len(points)):
        if np.max(np.abs(points[i] - points[keep[-1]])) > eps:
            keep.append(i)
    return points[keep]


def scaled_limits(
    joint_names, max_velocity, max_acceleration, velocity_scaling: float, acceleration_scaling: float, method: str
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration limits ``(n,)`` times the scaling factors, checked for TOTG and TOPP-RA alike.

    Raises:
        PlanningError: a missing or non-positive limit, or a scaling factor outside (0, 1].
    """
    vmax = np.asarray(max_velocity, dtype=float) * velocity_scaling
    amax = np.asarray(max_acceleration, dtype=float) * acceleration_scaling
    bad_a = [n for n, a in zip(joint_names, amax) if not np.isfinite(a) or a <= 0]
    if bad_a:
        raise PlanningError(
            f"no acceleration limit for joint(s) {', '.join(bad_a)}: {method} needs "
            "has_acceleration_limits: true and max_acceleration > 0 in joint_limits.yaml"
        )
    bad_v = [n for n, v in zip(joint_names, vmax) if not np.isfinite(v) or v <= 0]
    if bad_v:
        raise PlanningError(f"velocity limit of joint(s) {', '.join(bad_v)} is not positive (joint_limits.yaml / URDF)")
    if not (0 < velocity_scaling <= 1 and 0 < acceleration_scaling <= 1):
        raise PlanningError(f"scaling factors must be in (0, 1]; got {velocity_scaling}, {acceleration_scaling}")
    return vmax, amax


def time_parameterize(
    waypoints: np.ndarray,
    joint_names: tuple[str, ...],
    max_velocity: np.ndarray,
    max_acceleration: np.ndarray,
    *,
    velocity_scaling: float = 1.0,
    acceleration_scaling: float = 1.0,
    resample_dt: float = 0.05,
    path_step: float = 0.05,
) -> JointTrajectory:
    """Time a geometric path, starting and ending at rest.

    Args:
        waypoints: ``(m, n) float`` path (m ≥ 1).
        joint_names: Names of the ``n`` columns.
        max_velocity: ``(n,) float`` limits before scaling (> 0).
        max_acceleration: ``(n,) float`` limits before scaling (> 0; NaN refused).
        velocity_scaling: Factor in (0, 1] applied to ``max_velocity``.
        acceleration_scaling: Factor in (0, 1] applied to ``max_acceleration``.
        resample_dt: Time between output points [s] (the last point is always included).
        path_step: Largest joint change between the spline's knots [rad]/[m].

    Raises:
        PlanningError: missing or non-positive limits, or TOPP-RA failing.
    """
    w = np.asarray(waypoints, dtype=float)
    vmax, amax = scaled_limits(
        joint_names, max_velocity, max_acceleration, velocity_scaling, acceleration_scaling, "time parameterization"
    )
    pts = _dedupe(densify(w, path_step)) if len(w) else w
    n = w.shape[1] if w.ndim == 2 else 0
    if len(pts) < 2:
        z = np.zeros((1, n))
        return JointTrajectory(tuple(joint_names), np.zeros(1), pts[:1].copy(), z, z.copy())

    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    s /= s[-1]
    path = ta.SplineInterpolator(s, pts)
    vel_c = constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1))
    acc_c = constraint.JointAccelerationConstraint(
        np.stack([-amax, amax], axis=1), discretization_scheme=constraint.DiscretizationType.Interpolation
    )
    grid = np.unique(np.concatenate([np.linspace(0.0, 1.0, min(1000, max(200, 3 * len(pts)))), s]))
    try:
        inst = algo.TOPPRA([vel_c, acc_c], path, parametrizer="ParametrizeConstAccel", gridpoints=grid)
        traj = inst.compute_trajectory(0.0, 0.0)
    except Exception as e:  # noqa: BLE001 - toppra raises plain exceptions
        raise PlanningError(f"time parameterization failed: {e}") from e
    if traj is None:
        raise PlanningError("time parameterization failed (TOPP-RA found no feasible parameterization)")
    T = float(traj.duration)
    # dense evaluation → uniform slow-down factor so that no sample exceeds a limit
    td = np.linspace(0.0, T, max(2000, 20 * len(pts)))
    qd, qdd = traj(td, 1), traj(td, 2)
    k = max(1.0, float(np.max(np.abs(qd) / vmax)), float(np.sqrt(np.max(np.abs(qdd) / amax))))
    k *= 1.0 + 1e-9
    check_state_count(T * k / resample_dt, f"trajectory ({T * k:.3g} s at {resample_dt:g} s steps)")
    n_out = max(2, int(np.ceil(T * k / resample_dt)) + 1)
    tt = np.linspace(0.0, T, n_out)
    q, v, a = traj(tt), traj(tt, 1) / k, traj(tt, 2) / (k * k)
    # exact rest and exact endpoints, as MoveIt's trajectories have
    q[0], q[-1] = pts[0], pts[-1]
    v[0] = v[-1] = 0.0
    log.debug("time parameterization: %d knots, T=%.3f s, slow-down %.3f", len(pts), T * k, k)
    length = float(np.sum(np.max(np.abs(np.diff(pts, axis=0)), axis=1)))
    return JointTrajectory(tuple(joint_names), tt * k, q, v, a, curve=path, curve_length=length)


def sample_positions(traj: JointTrajectory, max_step: float) -> np.ndarray:
    """Positions along ``traj``'s geometric curve, about ``max_step`` apart (for the dense re-check).

    Uses the fitted spline itself when the trajectory has one (the curve a controller follows
    between the output points), else straight segments between the output points. The curve
    is sampled so that no joint moves more than ``max_step`` between samples; where the spline
    bends faster than the grid, the grid is refined.
    """
    if traj.curve is None or traj.curve_length <= 0:
        return densify(traj.positions, max_step)
    check_state_count(traj.curve_length / max_step, "dense re-check")
    m = max(2, int(np.ceil(traj.curve_length / max_step)) + 1)
    s = np.linspace(0.0, 1.0, m)
    q = np.asarray(traj.curve(s))
    for _ in range(4):  # refine where consecutive samples are still too far apart
        step = np.max(np.abs(np.diff(q, axis=0)), axis=1)
        if step.max(initial=0.0) <= max_step * 1.0001:
            break
        k = np.maximum(1, np.ceil(step / max_step)).astype(int)
        s = np.concatenate([np.linspace(a, b, kk + 1)[:-1] for a, b, kk in zip(s[:-1], s[1:], k)] + [s[-1:]])
        q = np.asarray(traj.curve(s))
    return q
