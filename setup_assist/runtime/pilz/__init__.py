"""The Pilz industrial motion planner (PTP, LIN, CIRC) on a loaded package.

:func:`plan_pilz` is what MoveIt's ``pilz_industrial_motion_planner/CommandPlanner`` does for
one request: check the start, generate the trajectory with :mod:`.generators`, check it for
collisions, and answer with a :class:`~setup_assist.runtime.planner.PlanResult` (pipeline
``pilz``) or a refusal naming the reason.
"""

from __future__ import annotations

import time

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.pilz.generators import PLANNERS, PilzRefusal, PilzRequest, cartesian, ptp
from setup_assist.runtime.pilz.limits import CartesianLimits, read_cartesian_limits
from setup_assist.runtime.timing import densify

__all__ = ["PLANNERS", "CartesianLimits", "PilzRefusal", "PilzRequest", "plan_pilz", "read_cartesian_limits"]


def plan_pilz(pm, group: str, start: np.ndarray, req: PilzRequest, validity=None):
    """Plan ``req`` for ``group`` from the full configuration ``start``.

    A goal pose for PTP is solved by IK (kinematics.yaml); a joint goal for LIN/CIRC is turned
    into the tip pose by forward kinematics, as Pilz does.

    Returns:
        A PlanResult; ``success`` False with ``status`` ``pilz-<reason>`` when Pilz refuses.

    Raises:
        PlanningError: unknown planner, missing goal, missing limits files.
    """
    from setup_assist.runtime.ik import IKOptions, TipJacobian, solve_ik
    from setup_assist.runtime.planner import PlanResult, check_endpoint

    planner = req.planner.upper()
    if planner not in PLANNERS:
        raise PlanningError(f"Pilz has no planner '{req.planner}'; planners: {', '.join(PLANNERS)}")
    g = pm.group(group)
    if not g.variables:
        raise PlanningError(f"group '{group}' has no joints to plan for")
    start = np.asarray(start, dtype=float)
    if validity is not None:
        check_endpoint(pm, validity, start, "start")
    if (req.goal_q is None) == (req.goal_pose is None):
        raise PlanningError("Pilz needs exactly one goal: joint values / a named pose, or a tip pose")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    multi = ()
    if getattr(pm.model, "multi_dof", ()):  # planar/floating joints: multi_dof_joint_trajectory in --json
        from setup_assist.runtime.multidof import group_multi_dof

        multi = group_multi_dof(pm, group)

    def result(ok, status, msg="", traj=None, path=None, facts=None):
        return PlanResult(
            ok,
            group,
            planner,
            f"pilz::{planner}",
            status,
            msg,
            time.perf_counter() - t0,
            path,
            traj,
            g.variables,
            timings,
            {},
            0,
            pipeline="pilz",
            facts=facts or {},
            multi_dof=multi,
        )

    try:
        if planner == "PTP":
            goal = start.copy()
            if req.goal_q is not None:
                goal[g.indices] = np.asarray(req.goal_q, dtype=float)[g.indices]
            else:
                ks = pm.kinematics.get(group)
                if ks is None:
                    raise PilzRefusal(
                        f"group '{group}' has no kinematics.yaml entry: PTP to a pose needs IK", "invalid"
                    )
                ik = solve_ik(
                    pm,
                    group,
                    req.goal_pose,
                    start,
                    validity=validity,
                    options=IKOptions(timeout=ks.timeout, attempts=max(ks.attempts, 200)),
                    tip=req.tip,
                )
                if not ik.success:
                    raise PilzRefusal(
                        "PTP: no collision-free IK solution for the goal pose: unreachable", "unreachable"
                    )
                goal = ik.q
            if validity is not None:
                check_endpoint(pm, validity, goal, "goal")
            traj = ptp(pm, group, start, goal, req)
            facts: dict = {}
            if validity is not None and len(traj.positions) > 1:
                D = densify(traj.positions, 0.01)
                Q = np.repeat(start[None], len(D), axis=0)
                Q[:, g.indices] = D
                bad = validity.first_invalid(Q)
                if bad >= 0:
                    raise PilzRefusal(f"PTP: the joint-space motion collides: {validity.explain(Q[bad])}", "collision")
        else:
            if req.goal_pose is not None:
                T1 = np.asarray(req.goal_pose, dtype=float)
            else:
                goal = start.copy()
                goal[g.indices] = np.asarray(req.goal_q, dtype=float)[g.indices]
                T1 = TipJacobian(pm, group, req.tip).pose_and_jacobian(goal[None])[0][0]
            traj, facts = cartesian(pm, group, start, T1, req, validity)
    except PilzRefusal as e:
        timings["generate"] = time.perf_counter() - t0
        return result(False, f"pilz-{e.reason}", e.message)
    timings["generate"] = time.perf_counter() - t0
    return result(True, "success", "", traj, traj.positions[[0, -1]] if planner == "PTP" else traj.positions, facts)
