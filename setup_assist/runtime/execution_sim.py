"""Simulated execution of a trajectory on a package's controllers (see :mod:`.execution`).

The controller samples the trajectory at its update rate (linear interpolation between points, a
first approximation of the JointTrajectoryController's spline), a first-order joint model follows
the command (``q̇ = (q_cmd − q)/τ``), the path and goal tolerances of ``constraints`` are checked
as the JTC checks them, and MoveIt's duration monitoring aborts execution after ``duration ×
allowed_execution_duration_scaling + allowed_goal_duration_margin``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.runtime.execution_types import ExecutionConfig

#: Time constant of the first-order joint model [s].
DEFAULT_TAU = 0.02


@dataclass(frozen=True)
class ExecutionResult:
    """Outcome of :func:`simulate_execution`.

    Attributes:
        success: Every controller reached the goal and MoveIt did not abort.
        status: ``SUCCEEDED``, ``PATH_TOLERANCE_VIOLATED``, ``GOAL_TOLERANCE_VIOLATED``, ``TIMED_OUT``,
            ``CONTROL_FAILED`` (no controller set / rejected).
        message: Why it failed.
        controllers: Controllers the trajectory was split to.
        duration: Nominal duration [s]; ``finished_at``: when the controllers reported done [s];
            ``allowed``: MoveIt's limit (``duration × scaling + margin``).
        max_tracking_error: ``{joint: max |q_ref − q|}`` while executing [rad]/[m].
        final_error: ``{joint: |q_goal − q|}`` at ``finished_at``.
    """

    success: bool
    status: str
    message: str
    controllers: tuple[str, ...]
    duration: float
    finished_at: float
    allowed: float
    max_tracking_error: dict
    final_error: dict

    def to_dict(self) -> dict:
        r = lambda d: {k: round(float(v), 9) for k, v in d.items()}  # noqa: E731
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "controllers": list(self.controllers),
            "duration_s": round(self.duration, 6),
            "finished_at_s": round(self.finished_at, 6),
            "allowed_s": round(self.allowed, 6),
            "max_tracking_error": r(self.max_tracking_error),
            "final_error": r(self.final_error),
        }


def simulate_execution(
    cfg: ExecutionConfig,
    traj,
    *,
    current: np.ndarray | None = None,
    tau: float = DEFAULT_TAU,
    settle_limit: float = 10.0,
) -> ExecutionResult:
    """Execute ``traj`` (a JointTrajectory) on the simulated controllers (see the module doc).

    ``current``: the robot's joint values (``traj``'s columns) when execution starts; MoveIt
    refuses a trajectory whose first point is further than ``allowed_start_tolerance`` from it.
    """
    names = tuple(traj.joint_names)
    T = float(traj.duration)
    allowed = T * cfg.scaling + cfg.margin if cfg.monitoring else np.inf
    if current is not None and cfg.start_tolerance > 0 and len(traj.positions):
        dev = np.abs(np.asarray(current, dtype=float) - traj.positions[0])
        if dev.max() > cfg.start_tolerance:
            i = int(np.argmax(dev))
            return ExecutionResult(
                False,
                "CONTROL_FAILED",
                f"the trajectory starts {dev[i]:.4g} away from the current state on {names[i]} "
                f"(allowed_start_tolerance {cfg.start_tolerance:g}); MoveIt refuses to execute it",
                (),
                T,
                0.0,
                allowed,
                {},
                {},
            )
    owners = {j: [c for c in cfg.controllers.values() if j in c.joints] for j in names}
    missing = [j for j, o in owners.items() if not o]
    if missing:
        return ExecutionResult(
            False, "CONTROL_FAILED", f"no controller owns {', '.join(missing)}", (), T, 0.0, allowed, {}, {}
        )
    used = tuple(dict.fromkeys(o[0].name for o in owners.values()))
    t = np.asarray(traj.time_from_start, dtype=float)
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        return ExecutionResult(
            False,
            "CONTROL_FAILED",
            f"point {i}: time_from_start is not strictly increasing; the controller rejects the goal",
            used,
            T,
            0.0,
            allowed,
            {},
            {},
        )
    for j, o in owners.items():
        c = o[0]
        k = names.index(j)
        if (
            not c.allow_nonzero_end_velocity
            and c.moveit_type == "FollowJointTrajectory"
            and abs(traj.velocities[-1, k]) > 1e-6
        ):
            return ExecutionResult(
                False,
                "CONTROL_FAILED",
                f"the trajectory ends with velocity {traj.velocities[-1, k]:.3g} on {j}; controller '{c.name}' rejects it "
                "(allow_nonzero_velocity_at_trajectory_end is false)",
                used,
                T,
                0.0,
                allowed,
                {},
                {},
            )
    dt = 1.0 / cfg.update_rate
    Q = np.asarray(traj.positions, dtype=float)
    q = Q[0].copy()
    goal = Q[-1]
    max_err = np.zeros(len(names))
    ptol = np.array([owners[j][0].path_tolerance.get(j, np.inf) for j in names])
    gtol = np.array([owners[j][0].goal_tolerance.get(j, 0.0) for j in names])
    gtime = max(owners[j][0].goal_time for j in names)
    vtol = min(owners[j][0].stopped_velocity_tolerance for j in names)
    a = dt / (tau + dt)  # implicit Euler of q̇ = (q_cmd − q)/τ
    steps = int(np.ceil(T / dt)) if T > 0 else 0
    status, msg = "SUCCEEDED", ""
    tk = 0.0
    for k in range(1, steps + 1):
        tk = min(k * dt, T)
        ref = np.array([np.interp(tk, t, Q[:, i]) for i in range(len(names))])
        q = q + a * (ref - q)
        err = np.abs(ref - q)
        max_err = np.maximum(max_err, err)
        bad = np.flatnonzero(err > ptol)
        if len(bad):
            i = int(bad[0])
            status = "PATH_TOLERANCE_VIOLATED"
            msg = f"{names[i]} lags {err[i]:.4g} behind the trajectory at t = {tk:.3f} s (path tolerance {ptol[i]:g})"
            break
    finished = tk
    if status == "SUCCEEDED":
        # after the end: the controller holds the goal until within the goal tolerance (if any)
        need = gtol > 0
        while need.any():
            v = a * (goal - q) / dt
            if np.all(np.abs(goal - q)[need] <= gtol[need]) and np.max(np.abs(v)) <= vtol:
                break
            q = q + a * (goal - q)
            finished += dt
            if gtime > 0 and finished > T + gtime:
                bad = np.flatnonzero(need & (np.abs(goal - q) > gtol))
                i = int(bad[0]) if len(bad) else 0
                status = "GOAL_TOLERANCE_VIOLATED"
                msg = f"{names[i]} is {abs(goal[i] - q[i]):.4g} from the goal {gtime:g} s after the end (goal tolerance {gtol[i]:g})"
                break
            if finished > T + settle_limit:
                status = "GOAL_TOLERANCE_VIOLATED"
                msg = f"the joints do not settle within the goal tolerances {settle_limit:g} s after the end"
                break
    if status == "SUCCEEDED" and finished > allowed + 1e-9:
        status = "TIMED_OUT"
        msg = (
            f"the controllers finish at {finished:.3f} s but MoveIt allows {allowed:.3f} s "
            f"(duration {T:.3f} s x allowed_execution_duration_scaling {cfg.scaling:g} + margin {cfg.margin:g}) and cancels the execution"
        )
    final = {j: abs(goal[i] - q[i]) for i, j in enumerate(names)}
    return ExecutionResult(
        status == "SUCCEEDED",
        status,
        msg,
        used,
        T,
        finished,
        allowed,
        {j: float(max_err[i]) for i, j in enumerate(names)},
        final,
    )
