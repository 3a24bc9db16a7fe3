"""A planning request as the CLI states it: named poses, joint values or a tip pose.

:func:`run_request` resolves the start and goal (named SRDF poses, ``J=V`` joint values, or a
tip pose solved by IK with kinematics.yaml's timeout and attempts), then plans in joint space
(:func:`setup_assist.runtime.planner.plan`) or follows a Cartesian line
(:func:`setup_assist.runtime.cartesian.cartesian_path`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError, UsageError
from setup_assist.runtime.cartesian import CartesianResult, cartesian_path
from setup_assist.runtime.ik import IKOptions, pose_from_xyzq, solve_ik
from setup_assist.runtime.planner import PlanOptions, PlanResult, check_endpoint, plan
from setup_assist.runtime.robot import state_from


def parse_joint_values(text: str, flag: str = "--start-joints") -> dict[str, float]:
    """``"j1=0.1,j2=-0.5"`` → ``{"j1": 0.1, "j2": -0.5}``.

    Raises:
        UsageError: malformed item.
    """
    out: dict[str, float] = {}
    for item in (x.strip() for x in text.split(",")):
        if not item:
            continue
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise UsageError(f"{flag} {text!r}: expected JOINT=VALUE[,JOINT=VALUE...]")
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise UsageError(f"{flag}: value of {k.strip()} is not a number: {v!r}") from None
    if not out:
        raise UsageError(f"{flag}: no JOINT=VALUE given")
    return out


def parse_pose(text: str) -> np.ndarray:
    """``"x,y,z,qx,qy,qz,qw"`` → ``(4, 4)`` (UsageError if malformed)."""
    try:
        vals = [float(x) for x in text.replace(" ", ",").split(",") if x]
    except ValueError:
        raise UsageError(f"--goal-pose {text!r}: expected 7 numbers x,y,z,qx,qy,qz,qw") from None
    try:
        return pose_from_xyzq(vals)
    except PlanningError as e:
        raise UsageError(f"--goal-pose: {e.message}") from None


@dataclass(frozen=True)
class PlanRequest:
    """What to plan.

    Attributes:
        group: Planning group.
        start: Named pose, ``{joint: value}`` or None (MoveIt's default state).
        goal: Named pose or ``{joint: value}`` (exclusive with ``goal_pose``).
        goal_pose: ``(4, 4)`` tip pose in the planning frame.
        ik_link: Link for ``goal_pose`` (default: the group's tip).
        cartesian: Follow a straight line to ``goal_pose`` instead of planning freely.
        eef_step: Cartesian step [m].
        jump_threshold: Cartesian relative jump threshold (0 is refused).
        aux_point: Pilz CIRC's interim or center point ``(3,)`` in the planning frame.
        aux_kind: ``interim`` or ``center``.
        path_constraints: A :class:`~setup_assist.runtime.constraints.PathConstraints` every state
            of the path must satisfy (OMPL, Cartesian paths; Pilz plans without them and the
            result is then validated against them, as MoveIt's ValidateSolution does).
        goal_constraints: The goal's constraints (a request file's): the path's last state must
            satisfy them.
    """

    group: str
    start: str | dict | None = None
    goal: str | dict | None = None
    goal_pose: np.ndarray | None = None
    ik_link: str | None = None
    cartesian: bool = False
    eef_step: float = 0.01
    jump_threshold: float = 2.0
    aux_point: np.ndarray | None = None
    aux_kind: str = "interim"
    path_constraints: object = None
    goal_constraints: object = None


def run_request(pm, req: PlanRequest, validity, options: PlanOptions | None = None) -> PlanResult | CartesianResult:
    """Resolve start/goal and plan.

    Raises:
        PlanningError: unknown names, IK failure, invalid states, refused options.
    """
    options = options or PlanOptions()
    g = pm.group(req.group)
    base = pm.start_state()  # initial positions (ros2_control), else MoveIt's default state
    start = state_from(pm, req.group, req.start, base)
    if (req.goal is None) == (req.goal_pose is None):
        raise PlanningError("give exactly one goal: a named pose / joint values, or a tip pose")
    if options.pipeline == "pilz":
        return _run_pilz(pm, req, start, validity, options)
    if req.path_constraints:  # every state checked from here on must satisfy them
        validity = validity.with_constraints(req.path_constraints)
    # refuse an invalid start before any IK search (a start inside an obstacle says so at once)
    check_endpoint(pm, validity, start, "start")
    if req.cartesian:
        if req.goal_pose is None:
            raise PlanningError("a Cartesian path needs a goal pose (--goal-pose)")
        return cartesian_path(
            pm,
            req.group,
            start,
            [req.goal_pose],
            eef_step=req.eef_step,
            jump_threshold=req.jump_threshold,
            validity=validity,
            tip=req.ik_link,
            parameterize=options.parameterize,
            velocity_scaling=options.velocity_scaling,
            acceleration_scaling=options.acceleration_scaling,
        )
    if req.goal_pose is not None:
        ks = pm.kinematics.get(req.group)
        if ks is None:
            raise PlanningError(
                f"group '{req.group}' has no entry in kinematics.yaml, so MoveIt has no IK solver for it; "
                f"groups with one: {', '.join(sorted(pm.kinematics)) or '(none)'}"
            )
        # MoveIt samples pose goals by calling IK again and again (each call with the solver's
        # timeout) while the planning time lasts; so do we: attempts fill the planning time.
        attempts = max(ks.attempts, int(np.ceil(options.time / ks.timeout)))
        ik = solve_ik(
            pm,
            req.group,
            req.goal_pose,
            start,
            validity=validity,
            options=IKOptions(timeout=ks.timeout, attempts=attempts, seed=options.seed),
            tip=req.ik_link,
        )
        if not ik.success:
            what = "collision-free IK solution meeting the path constraints" if req.path_constraints else "collision-free IK solution"
            raise PlanningError(
                f"no {what} for the goal pose within {ik.time_s:.3g} s "
                f"({attempts} attempts of kinematics_solver_timeout {ks.timeout:g} s); best: {ik.position_error * 1000:.2f} mm, "
                f"{np.degrees(ik.orientation_error):.2f} deg off, {ik.rejected_in_collision} solutions in collision{' or violating the path constraints' if req.path_constraints else ''}"
            )
        goal = ik.q
    else:
        goal = state_from(pm, req.group, req.goal, start)
    del g
    return check_goal_constraints(pm, req, start, plan(pm, req.group, start, goal, validity, options))


def check_goal_constraints(pm, req: PlanRequest, start: np.ndarray, res):
    """``res`` failed (``goal-constraints``) when its last state does not satisfy ``req.goal_constraints``."""
    if not req.goal_constraints or not getattr(res, "success", False) or res.path is None:
        return res
    from dataclasses import replace

    q = np.array(start, dtype=float)
    q[pm.group(req.group).indices] = res.path[-1]
    if bool(req.goal_constraints.satisfied(pm, q[None])[0]):
        return res
    why = req.goal_constraints.explain(pm, q)
    return replace(res, success=False, status="goal-constraints", message=f"the final state does not satisfy the goal constraints: {why}")


def check_path_constraints(pm, req: PlanRequest, start: np.ndarray, res):
    """MoveIt's ValidateSolution for a planner that ignores path constraints (Pilz): every
    waypoint of the trajectory must satisfy ``req.path_constraints``."""
    pc = req.path_constraints
    if not pc or not getattr(res, "success", False):
        return res
    from dataclasses import replace

    P = res.trajectory.positions if res.trajectory is not None else res.path
    Q = np.repeat(np.asarray(start, dtype=float)[None], len(P), axis=0)
    Q[:, pm.group(req.group).indices] = P
    bad = np.flatnonzero(~pc.satisfied(pm, Q))
    if not len(bad):
        return res
    idx = " ".join(str(int(i)) for i in bad[:20]) + (" ..." if len(bad) > 20 else "")
    return replace(
        res,
        success=False,
        status="invalid-motion-plan",
        message=(
            f"Computed path is not valid. Invalid states at index locations: [ {idx} ] out of {len(P)} "
            f"(Pilz plans without path constraints; MoveIt's ValidateSolution rejects the result): {pc.explain(pm, Q[bad[0]])}"
        ),
    )


def plan_spec(pm, spec, validity, options: PlanOptions | None = None):
    """Plan what a request file asks (:class:`~setup_assist.runtime.request_msg.PlanSpec`):
    its pipeline, planner, time and scaling over ``options``; ``num_planning_attempts`` runs with
    seeds ``seed, seed + 1, ...`` until one succeeds (MoveIt runs them in parallel and keeps the
    shortest)."""
    from dataclasses import replace

    options = replace(
        options or PlanOptions(),
        planner=spec.planner,
        time=spec.time,
        pipeline=spec.pipeline,
        velocity_scaling=spec.velocity_scaling,
        acceleration_scaling=spec.acceleration_scaling,
    )
    res = None
    for k in range(spec.attempts if spec.pipeline == "ompl" and not spec.request.cartesian else 1):
        res = run_request(pm, spec.request, validity, replace(options, seed=options.seed + k))
        if getattr(res, "success", True):
            break
    if spec.notes and hasattr(res, "facts"):
        res = replace(res, facts={**res.facts, "notes": [*res.facts.get("notes", []), *spec.notes]})
    return res


def _run_pilz(pm, req: PlanRequest, start: np.ndarray, validity, options: PlanOptions) -> PlanResult:
    """Pilz: the pipeline's pre-adapters, then PTP/LIN/CIRC (the planner defaults to the pipeline's, else PTP)."""
    from dataclasses import replace

    from setup_assist.runtime.pilz import PilzRequest, plan_pilz

    chain = options.adapters
    notes: list[str] = []
    if chain is not None:
        from setup_assist.runtime.adapters import apply_pre

        chain.raise_on_errors()
        pre = apply_pre(chain, pm, req.group, start, validity, options.seed)
        start, notes = pre.start, pre.notes
    planner = options.planner
    if planner is None:
        doc = pm.layout.yaml.get("pilz_industrial_motion_planner_planning")
        dpc = doc.data.get("default_planner_config") if doc is not None and isinstance(doc.data, dict) else None
        planner = dpc if isinstance(dpc, str) else "PTP"
    lim = pm.limits
    goal_q = state_from(pm, req.group, req.goal, start) if req.goal is not None else None
    preq = PilzRequest(
        planner=planner.upper(),
        goal_q=goal_q,
        goal_pose=req.goal_pose,
        aux_point=req.aux_point,
        aux_kind=req.aux_kind,
        velocity_scaling=options.velocity_scaling or lim.velocity_scaling,
        acceleration_scaling=options.acceleration_scaling or lim.acceleration_scaling,
        tip=req.ik_link,
    )
    res = plan_pilz(pm, req.group, start, preq, validity)
    facts = dict(res.facts)
    if notes:
        facts["notes"] = notes
    res = replace(res, adapters=chain.names if chain is not None else (), facts=facts)
    return check_goal_constraints(pm, req, start, check_path_constraints(pm, req, start, res))
