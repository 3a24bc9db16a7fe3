"""Jerk-limited smoothing with Ruckig, as MoveIt's ``AddRuckigTrajectorySmoothing``.

The timed trajectory's waypoints are kept; between consecutive waypoints Ruckig computes a
jerk-limited motion from one waypoint's (position, velocity, acceleration) to the next's, under
the joint velocity and acceleration limits × the scaling factors and the jerk limit
(``max_jerk`` of joint_limits.yaml where ``has_jerk_limits``, else MoveIt's default 1000 rad/s³,
unscaled as in MoveIt). Waypoint velocities and accelerations are clamped to the limits first.
When Ruckig cannot reach a waypoint within its time step, the whole trajectory's time steps are
stretched by 10% (velocities /1.1, accelerations recomputed) and smoothing starts again, up to a
factor of 50 (MoveIt's ``MAX_DURATION_EXTENSION_FACTOR``).

Each segment's duration becomes Ruckig's (at least the original step: ``minimum_duration``),
so the output waypoints carry the times of a jerk-limited motion; :class:`SmoothedTrajectory`
can sample that motion densely (``sample``) for checks.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.timing import JointTrajectory

log = logging.getLogger(__name__)

#: MoveIt's defaults (ruckig_traj_smoothing.cpp).
DEFAULT_MAX_VELOCITY = 5.0
DEFAULT_MAX_ACCELERATION = 10.0
DEFAULT_MAX_JERK = 1000.0
MAX_DURATION_EXTENSION_FACTOR = 50.0
DURATION_EXTENSION_FRACTION = 1.1


@dataclass(frozen=True)
class SmoothedTrajectory:
    """Ruckig's result: the waypoint trajectory, its segments, and the limits used."""

    trajectory: JointTrajectory
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    extension_factor: float
    segments: list = field(default_factory=list, repr=False, compare=False)

    def sample(self, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t, q, v, a)`` of the jerk-limited motion every ``dt`` seconds (segment ends included)."""
        T, Q, V, A = [], [], [], []
        t0 = 0.0
        for k, seg in enumerate(self.segments):
            d = seg.duration
            ts = np.append(np.arange(0.0, d, dt), d)
            ts = ts[np.concatenate([[True], np.diff(ts) > 1e-12])]
            if k:
                ts = ts[1:]  # the previous segment's end
            for t in ts:
                p, v, a = seg.at_time(float(t))
                T.append(t0 + t)
                Q.append(p)
                V.append(v)
                A.append(a)
            t0 += d
        return np.array(T), np.array(Q), np.array(V), np.array(A)


def jerk_limits(pm, indices) -> tuple[np.ndarray, list[str]]:
    """``max_jerk`` per variable (MoveIt's default where joint_limits.yaml has none) and the joints defaulted."""
    j = np.array(pm.limits.jerk[indices], dtype=float)
    names = [pm.model.active_joint_names[i] for i, x in zip(indices, j) if not np.isfinite(x)]
    return np.where(np.isfinite(j), j, DEFAULT_MAX_JERK), names


def smooth(
    traj: JointTrajectory,
    max_velocity: np.ndarray,
    max_acceleration: np.ndarray,
    max_jerk: np.ndarray,
    *,
    velocity_scaling: float = 1.0,
    acceleration_scaling: float = 1.0,
) -> SmoothedTrajectory:
    """Smooth ``traj`` with Ruckig (see the module doc).

    Args:
        traj: A timed trajectory (from TOTG, TOPP-RA, Pilz...).
        max_velocity / max_acceleration: ``(n,)`` limits before scaling; NaN/inf take MoveIt's defaults.
        max_jerk: ``(n,)`` jerk limits (not scaled, as in MoveIt).

    Raises:
        PlanningError: Ruckig fails even with the maximum duration extension.
    """
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    n = len(traj.joint_names)
    vmax = (
        np.where(np.isfinite(max_velocity) & (max_velocity > 0), max_velocity, DEFAULT_MAX_VELOCITY) * velocity_scaling
    )
    amax = np.where(np.isfinite(max_acceleration) & (max_acceleration > 0), max_acceleration, DEFAULT_MAX_ACCELERATION)
    amax = amax * acceleration_scaling
    jmax = np.asarray(max_jerk, dtype=float)
    if np.any(~np.isfinite(jmax) | (jmax <= 0)):
        raise PlanningError("jerk limits must be positive numbers")
    if len(traj.time_from_start) < 2:
        return SmoothedTrajectory(traj, vmax, amax, jmax, 1.0, [])
    dt0 = np.diff(traj.time_from_start)
    Q = traj.positions
    V0 = np.clip(traj.velocities, -vmax, vmax)
    otg = Ruckig(n)
    factor = 1.0
    while factor <= MAX_DURATION_EXTENSION_FACTOR:
        # stretch the time steps, as extendTrajectoryDuration does (velocities / factor, accelerations recomputed)
        dts = dt0 * factor
        V = V0 / factor
        A = np.zeros_like(V)
        A[1:] = np.diff(V, axis=0) / dts[:, None]
        A = np.clip(A, -amax, amax)
        A[0] = 0.0
        A[-1] = 0.0
        segs = []
        ok = True
        for k in range(len(dts)):
            inp = InputParameter(n)
            inp.current_position = Q[k].tolist()
            inp.current_velocity = V[k].tolist()
            inp.current_acceleration = A[k].tolist()
            inp.target_position = Q[k + 1].tolist()
            inp.target_velocity = V[k + 1].tolist()
            inp.target_acceleration = A[k + 1].tolist()
            inp.max_velocity = vmax.tolist()
            inp.max_acceleration = amax.tolist()
            inp.max_jerk = jmax.tolist()
            inp.minimum_duration = float(dts[k])
            out = Trajectory(n)
            try:
                res = otg.calculate(inp, out)
            except RuntimeError:
                res = None
            if res not in (Result.Working, Result.Finished):
                ok = False
                break
            segs.append(out)
        if ok:
            durations = np.array([s.duration for s in segs])
            t = np.concatenate([[0.0], np.cumsum(durations)])
            res_traj = JointTrajectory(
                traj.joint_names, t, Q.copy(), V.copy(), A.copy(), curve=traj.curve, curve_length=traj.curve_length
            )
            log.debug("ruckig: %d segments, duration %.3f s (extension %.3f)", len(segs), t[-1], factor)
            return SmoothedTrajectory(res_traj, vmax, amax, jmax, factor, segs)
        factor *= DURATION_EXTENSION_FRACTION
    raise PlanningError(
        f"Ruckig smoothing failed: no jerk-limited motion through the waypoints even with the duration extended "
        f"{MAX_DURATION_EXTENSION_FACTOR:g}x (jerk limits {', '.join(f'{x:g}' for x in jmax)})"
    )
