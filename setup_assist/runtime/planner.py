"""Joint-space planning with OMPL for one group of a loaded package.

Pipeline of :func:`plan` (what MoveIt's OMPL pipeline does, plus a final audit):

1. refuse a start or goal that is out of bounds or in collision, naming the joint, the
   colliding links or the world object;
2. build the planner from the request or the group's ``default_planner_config`` (see
   :mod:`setup_assist.runtime.ompl_planners`), seed OMPL (``ou.RNG.setSeed``);
3. solve with state validity = bounds + ACM-enabled self-collision + world, and motion
   validity = every state ``longest_valid_segment_fraction × extent`` apart (batched);
4. simplify the path by a fixed amount of work (:mod:`setup_assist.runtime.simplify`: OMPL's
   shortcutting and smoothing steps, the clock only a reported safety cap);
5. time-parameterize under joint_limits.yaml limits × scaling factors;
6. dense re-check of the timed curve at a finer resolution (``dense_fraction`` of OMPL's
   segment length): OMPL's discrete checks can cut corners, and the timed spline deviates
   slightly from the checked polyline. A collision found here fails the plan.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.ompl_planners import (
    MOVEIT_PLANNER_TYPES,
    PLANNERS,
    clock_note,
    make_planner,
    type_name,
    weak_call,
)
from setup_assist.runtime.robot import OMPL_DEFAULTS, PlanningModel
from setup_assist.runtime.simplify import simplify_cap, simplify_path
from setup_assist.runtime.timing import JointTrajectory, sample_positions
from setup_assist.runtime.validity import StateValidity

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlanOptions:
    """Options of :func:`plan`.

    Attributes:
        planner: Planner config name (ompl_planning.yaml ``planner_configs``) or a MoveIt type
            (``RRTConnect`` / ``geometric::RRTConnect``); None: the group's default.
        time: Allowed planning time [s] (MoveIt's default is 5).
        seed: OMPL seed (same inputs and seed → same path).
        simplify: Simplify the solution path.
        dense_fraction: Dense re-check resolution as a fraction of OMPL's segment length.
        velocity_scaling: Overrides ``default_velocity_scaling_factor``.
        acceleration_scaling: Overrides ``default_acceleration_scaling_factor``.
        parameterize: Time-parameterize the path (needs acceleration limits).
        resample_dt: Time between trajectory points [s] (TOPP-RA; TOTG uses the pipeline's resample_dt).
        time_parameterization: ``totg`` or ``toppra`` for the time-optimal step; None: TOTG.
        adapters: The pipeline's adapter chain (:func:`~setup_assist.runtime.adapters.read_adapter_chain`);
            None: MoveIt's default chain (check the start, TOTG, validate the solution).
        pipeline: ``ompl`` or ``pilz`` (:func:`~setup_assist.runtime.request.run_request` dispatches).
        workspace: ``(min x, y, z, max x, y, z)`` bounds of planar/floating translations
            (``workspace_parameters``; :mod:`setup_assist.runtime.multidof`).
    """

    planner: str | None = None
    time: float = 5.0
    seed: int = 0
    simplify: bool = True
    dense_fraction: float = 0.25
    velocity_scaling: float | None = None
    acceleration_scaling: float | None = None
    parameterize: bool = True
    resample_dt: float = 0.05
    time_parameterization: str | None = None
    adapters: object = None
    pipeline: str = "ompl"
    workspace: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not (self.time > 0):
            raise PlanningError(f"planning time must be > 0, got {self.time}")
        if not (0 < self.dense_fraction <= 1):
            raise PlanningError(f"dense_fraction must be in (0, 1], got {self.dense_fraction}")
        if self.pipeline not in ("ompl", "pilz"):
            raise PlanningError(f"pipeline must be ompl or pilz, got {self.pipeline!r}")
        if self.time_parameterization not in (None, "totg", "toppra"):
            raise PlanningError(f"time parameterization must be totg or toppra, got {self.time_parameterization!r}")


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one planning request.

    Attributes:
        success: A collision-free (dense re-checked) path was found and, if requested, timed.
        group: Planning group.
        planner: Planner config name used; ``planner_type`` its ``geometric::`` type.
        status: OMPL status, or the stage that failed (``dense-check``, ``time-parameterization``).
        message: Why it failed (empty on success).
        planning_time_s: Solve + simplification wall time [s].
        path: ``(m, n_vars) float`` simplified waypoints of the group's variables (None on failure).
        trajectory: The timed trajectory (None if not requested or failed).
        timings: ``{stage: seconds}`` (solve, simplify, parameterize, dense_check).
        checks: ``{"state_batches": .., "states": ..}`` validity-checker work (incl. dense check).
        dense_states: States checked by the dense re-check.
    """

    success: bool
    group: str
    planner: str
    planner_type: str
    status: str
    message: str = ""
    planning_time_s: float = 0.0
    path: np.ndarray | None = None
    trajectory: JointTrajectory | None = None
    joint_names: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)
    dense_states: int = 0
    pipeline: str = "ompl"
    adapters: tuple[str, ...] = ()
    facts: dict = field(default_factory=dict)
    multi_dof: tuple = ()  # planar/floating joints of the group (multi_dof_joint_trajectory in to_dict)

    def to_dict(self) -> dict:
        """JSON shaped like trajectory_msgs/JointTrajectory, plus planner information."""
        out: dict = {
            "success": self.success,
            "group": self.group,
            "planner": self.planner,
            "pipeline": self.pipeline,
            "planner_type": f"geometric::{self.planner_type}" if self.pipeline == "ompl" else self.planner_type,
            "status": self.status,
            "message": self.message,
            "planning_time_s": round(self.planning_time_s, 6),
            "timings_s": {k: round(v, 6) for k, v in self.timings.items()},
            "dense_check_states": self.dense_states,
        }
        if self.adapters:
            out["adapters"] = list(self.adapters)
        if self.facts:
            out["facts"] = self.facts
        if self.trajectory is not None:
            out.update(self.trajectory.to_dict())
        else:
            out["joint_names"] = list(self.joint_names)
            out["points"] = (
                [{"positions": [round(float(x), 9) for x in p]} for p in self.path] if self.path is not None else []
            )
        if self.multi_dof:
            from setup_assist.runtime.multidof import split_trajectory_dict

            split_trajectory_dict(out, self.multi_dof)
        return out


# ---------------------------------------------------------------------------------------------
# planner selection


def select_planner(pm: PlanningModel, group: str, requested: str | None) -> tuple[str, dict]:
    """The planner config for a request, MoveIt style.

    Without a request: the group's ``default_planner_config``, else MoveIt's per-group default
    (``geometric::RRTConnect`` with default parameters). With one: a config the group lists in
    its ``planner_configs`` (or, when the group lists none, any config of ``planner_configs``),
    matched with or without the old ``kConfigDefault`` suffix, or a bare planner type.

    Raises:
        PlanningError: the name matches nothing; the message lists what the group offers.
    """
    gs = pm.group_planners.get(group)
    configs = pm.planner_configs
    name = requested if requested is not None else (gs.default_planner_config if gs else None)
    if name is None:
        return "RRTConnect", {"type": "geometric::RRTConnect"}
    allowed = gs.planner_configs if gs and gs.planner_configs else tuple(configs)
    for cand in (name, f"{name}kConfigDefault", name.removesuffix("kConfigDefault")):
        if cand in configs and (cand in allowed or requested is None):
            return cand, dict(configs[cand])
    t = type_name(name)
    if t in PLANNERS or t in MOVEIT_PLANNER_TYPES:
        base = dict(OMPL_DEFAULTS.get(t, {"type": f"geometric::{t}"}))
        base["type"] = f"geometric::{t}"
        return t, base
    where = "the group's planner_configs" if gs and gs.planner_configs else "planner_configs"
    raise PlanningError(
        f"planner '{name}' is not in {where} of group '{group}'; available: {', '.join(allowed) or '(none)'}",
        path=pm.layout.paths.get("ompl_planning_yaml") or (pm.layout.root / "config" / "ompl_planning.yaml"),
    )


def _projection(space, variables: tuple[str, ...], spec: str | None):
    """OMPL projection for MoveIt's ``projection_evaluator: joints(a,b)`` (None: OMPL's default)."""
    if not spec:
        return None
    s = spec.strip()
    if s.startswith("joints(") and s.endswith(")"):
        names = [x.strip() for x in s[len("joints(") : -1].split(",") if x.strip()]
        if names and all(n in variables for n in names):
            import ompl.base as ob

            return ob.RealVectorOrthogonalProjectionEvaluator(space, [variables.index(n) for n in names])
        log.warning("projection_evaluator %s names joints outside the group; using OMPL's default projection", spec)
        return None
    log.warning(
        "projection_evaluator %s is not supported by the bundled runtime (only joints(...)); using OMPL's default", spec
    )
    return None


# ---------------------------------------------------------------------------------------------
# planning


def check_endpoint(pm: PlanningModel, validity: StateValidity, q: np.ndarray, what: str) -> None:
    if bool(validity.valid(q[None])[0]):
        return
    why = validity.explain(q)
    objs = validity.world_objects_hit(q)
    if objs:
        raise PlanningError(f"{what} state is inside world object(s) {', '.join(repr(o) for o in objs)}: {why}")
    raise PlanningError(f"{what} state is invalid: {why}")


class _Problem:
    """OMPL objects for one group, with Python validity callbacks over full configurations."""

    def __init__(
        self,
        pm: PlanningModel,
        group: str,
        base: np.ndarray,
        validity: StateValidity,
        lvsf: float,
        goal: np.ndarray | None = None,
    ):
        import ompl.base as ob
        import ompl.geometric as og

        from setup_assist.model.ranges import planning_bounds

        g = pm.group(group)
        self.idx = g.indices
        self.n = len(self.idx)
        self.base = np.array(base, dtype=float)
        self.validity = validity
        lo = pm.limits.position[self.idx, 0]
        hi = pm.limits.position[self.idx, 1]
        if not np.any(hi > lo):
            raise PlanningError(
                f"group '{group}' cannot move: every joint has a zero-width position range "
                f"({', '.join(f'{v} [{a:g}, {b:g}]' for v, a, b in zip(g.variables, lo, hi))}); "
                "a URDF <limit> without lower/upper attributes means [0, 0]"
            )
        if goal is not None:  # absurd ranges (±1e5 rad): search near the start and goal only
            lo, hi = planning_bounds(lo, hi, self.base[self.idx], np.asarray(goal, dtype=float))
        if getattr(validity, "constraints", None):  # joint path constraints: sample inside their intervals
            from setup_assist.runtime.constrained_ompl import narrow_bounds

            lo, hi = narrow_bounds(pm, validity.constraints, self.idx, lo, hi)
        self.lo, self.hi = lo, hi
        space = ob.RealVectorStateSpace(self.n)
        b = ob.RealVectorBounds(self.n)
        for i in range(self.n):
            b.setLow(i, float(lo[i]))
            b.setHigh(i, float(hi[i]))
            space.setDimensionName(i, g.variables[i])
        space.setBounds(b)
        space.setLongestValidSegmentFraction(min(max(lvsf, 1e-9), 0.999))
        self.space = space
        self.ss = og.SimpleSetup(space)
        self.si = self.ss.getSpaceInformation()
        # OMPL (C++) holds these callbacks: they reach this object only through a weak reference,
        # so no reference cycle runs through C++ and everything is freed when planning ends
        self.ss.setStateValidityChecker(weak_call(self, "_state_valid"))
        self.seg = lvsf * space.getMaximumExtent()
        self._mv = _make_motion_validator(self.si, self)
        self.si.setMotionValidator(self._mv)

    def full(self, x) -> np.ndarray:
        q = self.base.copy()
        q[self.idx] = x
        return q

    def values(self, s) -> list[float]:
        return s[0 : self.n]

    def _state_valid(self, s) -> bool:
        return bool(self.validity.valid(self.full(s[0 : self.n])[None])[0])

    def motion_valid(self, s1, s2) -> bool:
        return self.validity.line_valid(self.base, self.idx, s1[0 : self.n], s2[0 : self.n], self.seg)

    def state(self, x):
        s = self.space.allocState()
        for i in range(self.n):
            s[i] = float(x[i])
        return s


def _make_motion_validator(si, problem: _Problem):
    import ompl.base as ob

    motion_valid = weak_call(problem, "motion_valid")

    class _BatchMotionValidator(ob.MotionValidator):
        """All states of a motion checked in one batch (OMPL's DiscreteMotionValidator spacing)."""

        def __init__(self, si_):
            super().__init__(si_)

        def checkMotion(self, s1, s2, *rest):  # noqa: N802 - OMPL's name
            return motion_valid(s1, s2)

    return _BatchMotionValidator(si)


def _seed_ompl(seed: int) -> None:
    import ompl.util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # "Random number generation already started": harmless here
    try:
        ou.RNG.setSeed(int(seed) & 0x7FFFFFFF or 1)
    finally:
        ou.setLogLevel(level)


def plan(
    pm: PlanningModel,
    group: str,
    start: np.ndarray,
    goal: np.ndarray,
    validity: StateValidity,
    options: PlanOptions | None = None,
) -> PlanResult:
    """Plan a joint-space motion of ``group`` from ``start`` to ``goal``.

    Args:
        pm: The planning model.
        group: Planning group name.
        start: ``(n_dof,) float`` full start configuration (other joints stay there).
        goal: ``(n_dof,) float`` full configuration whose group variables are the goal.
        validity: State validity for this model and world.
        options: Planner, time, seed, scaling.

    Returns:
        The result; ``success`` False with a ``message`` when no valid plan was found.

    Raises:
        PlanningError: the request is refused (unknown group/planner, invalid start or goal).
    """
    import ompl.util as ou

    options = options or PlanOptions()
    g = pm.group(group)
    if not g.variables:
        raise PlanningError(f"group '{group}' has no joints to plan for")
    name, config = select_planner(pm, group, options.planner)
    ptype = type_name(str(config.get("type", "")))
    gs = pm.group_planners.get(group)
    lvsf = float(config.get("longest_valid_segment_fraction", gs.longest_valid_segment_fraction if gs else 0.005))
    start = np.asarray(start, dtype=float)
    chain = options.adapters
    pre = None
    if chain is not None:
        from setup_assist.runtime.adapters import apply_pre

        chain.raise_on_errors()
        pre = apply_pre(chain, pm, group, start, validity, options.seed)
        start = pre.start
    goal_full = start.copy()
    goal_full[g.indices] = np.asarray(goal, dtype=float)[g.indices]
    multi = ()
    if getattr(pm.model, "multi_dof", ()):  # planar/floating joints: workspace bounds (runtime.multidof)
        from setup_assist.runtime.multidof import group_multi_dof, prepare_workspace

        multi = group_multi_dof(pm, group)
        pm, goal_full = prepare_workspace(pm, group, start, goal_full, options.workspace)
    check_endpoint(pm, validity, start, "start")
    check_endpoint(pm, validity, goal_full, "goal")
    ou.setLogLevel(ou.LogLevel.LOG_WARN if log.isEnabledFor(logging.DEBUG) else ou.LogLevel.LOG_ERROR)
    _seed_ompl(options.seed)
    checks0 = (validity.n_checks, validity.n_states)
    prob = _Problem(pm, group, start, validity, lvsf, goal=goal_full[g.indices])
    from setup_assist.runtime.constrained_ompl import ProjectedProblem, constraint_mode

    cmode = constraint_mode(pm, group, getattr(validity, "constraints", None))
    if cmode == "projected":  # position/orientation path constraints: OMPL's ProjectedStateSpace
        prob = ProjectedProblem(pm, group, start, validity, lvsf, prob.lo, prob.hi)
    planner = make_planner(prob.si, name, config)
    pe = _projection(
        prob.space, g.variables, (gs.projection_evaluator if gs else None) or config.get("projection_evaluator")
    ) if cmode != "projected" else None
    if pe is not None and hasattr(planner, "setProjectionEvaluator"):
        planner.setProjectionEvaluator(pe)
    prob.ss.setPlanner(planner)
    s0, s1 = prob.state(start[g.indices]), prob.state(goal_full[g.indices])
    prob.ss.setStartAndGoalStates(s0, s1)
    timings: dict[str, float] = {}

    def fail(status: str, msg: str, path=None, t_plan=0.0) -> PlanResult:
        return PlanResult(
            False,
            group,
            name,
            ptype,
            status,
            msg,
            t_plan,
            path,
            None,
            g.variables,
            timings,
            {"state_batches": validity.n_checks - checks0[0], "states": validity.n_states - checks0[1]},
        )

    t0 = time.perf_counter()
    try:
        status = prob.ss.solve(float(options.time))
    except RuntimeError as e:
        raise PlanningError(f"OMPL failed: {e}") from e
    timings["solve"] = time.perf_counter() - t0
    st = status.asString() if hasattr(status, "asString") else str(status)
    exact = prob.ss.haveExactSolutionPath()
    if not exact:
        return fail(
            st.lower().replace(" ", "-"), f"no solution within {options.time:g} s ({st})", t_plan=timings["solve"]
        )
    path = prob.ss.getSolutionPath()
    t1 = time.perf_counter()
    W = None
    simplified = None
    if options.simplify and path.getStateCount() > 2:
        if prob.motion_valid(s0, s1):
            W = np.stack([start[g.indices], goal_full[g.indices]])  # the straight line is free: nothing to shorten
        else:
            simplified = simplify_path(prob.si, path, simplify_cap(options.time))
    if W is None and hasattr(prob, "densify_path"):
        prob.densify_path(path)  # constrained space: the states along its geodesics, not chords
    timings["simplify"] = time.perf_counter() - t1
    t_plan = timings["solve"] + timings["simplify"]
    if W is None:
        W = np.array([prob.values(path.getState(i)) for i in range(path.getStateCount())], dtype=float)
    W[0], W[-1] = start[g.indices], goal_full[g.indices]
    if pre is not None and pre.prefix is not None:
        W = np.concatenate([pre.prefix[g.indices][None], W])  # FixStartStateCollision: the real start first
    traj = None
    steps: tuple[str, ...] = ()
    notes: list[str] = list(pre.notes) if pre is not None else []
    if simplified is not None and simplified.note():
        notes.append(simplified.note())  # the safety net changed the path: say so
    if clock_note(ptype, options.time):
        notes.append(clock_note(ptype, options.time))
    if options.parameterize:
        from setup_assist.runtime.adapters import time_path

        t2 = time.perf_counter()
        try:
            traj, steps, more = time_path(
                chain,
                pm,
                group,
                W,
                method=options.time_parameterization,
                velocity_scaling=options.velocity_scaling,
                acceleration_scaling=options.acceleration_scaling,
                toppra_dt=options.resample_dt,
            )
            notes += more
        except PlanningError as e:
            timings["parameterize"] = time.perf_counter() - t2
            return fail("time-parameterization", e.message, W, t_plan)
        timings["parameterize"] = time.perf_counter() - t2
    # dense re-check (max-norm step so that the L2 step is ≤ dense_fraction × OMPL's segment)
    t3 = time.perf_counter()
    step = options.dense_fraction * prob.seg / math.sqrt(prob.n)
    if traj is not None:
        D = sample_positions(traj, step)
    else:
        from setup_assist.runtime.timing import densify

        D = densify(W, step)
    Q = np.repeat(start[None], len(D), axis=0)
    Q[:, g.indices] = D
    if pre is not None and pre.prefix is not None:
        # FixStartStateCollision put the colliding original start first: MoveIt skips the states
        # an adapter added, so the samples up to the fixed start are not checked
        k0 = int(np.argmin(np.max(np.abs(D - start[g.indices]), axis=1)))
        Q = Q[k0:]
    bad = validity.first_invalid(Q)
    timings["dense_check"] = time.perf_counter() - t3
    dense_n = len(D)
    if bad >= 0:
        why = validity.explain(Q[bad]) or "invalid"
        verb = "violates the path constraints" if why.startswith(_CONSTRAINT_WORDS) else "collides"
        r = fail("dense-check", f"the path {verb} at a finer resolution than the planner checked ({why})", W, t_plan)
        return _with(r, dense_states=dense_n)
    return PlanResult(
        True,
        group,
        name,
        ptype,
        "exact-solution",
        "",
        t_plan,
        W,
        traj,
        g.variables,
        timings,
        {"state_batches": validity.n_checks - checks0[0], "states": validity.n_states - checks0[1]},
        dense_n,
        adapters=chain.names if chain is not None else (),
        facts={
            "time_parameterization": list(steps),
            **({"notes": notes} if notes else {}),
            **({"path_constraints": cmode} if cmode else {}),
        },
        multi_dof=multi,
    )


_CONSTRAINT_WORDS = ("joint constraint", "position constraint", "orientation constraint")


def _with(r: PlanResult, **kw) -> PlanResult:
    from dataclasses import replace

    return replace(r, **kw)
