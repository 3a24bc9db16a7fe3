"""The planning pipeline's adapter chain, read from the package and applied as move_group does.

A pipeline file (``config/<pipeline>_planning.yaml``) lists its adapters:

- Jazzy and later: ``request_adapters`` (``default_planning_request_adapters/...``) run in order
  before the planner; ``response_adapters`` (``default_planning_response_adapters/...``) run in
  order on its answer.
- Humble/Iron: one space-separated string ``request_adapters: >- default_planner_request_adapters/...``
  holding every adapter; each wraps the next, so pre-processing runs in list order and
  post-processing (time parameterization) after the planner.

Meanings (what each does here; in brackets MoveIt's class):

- ``FixStartStateBounds`` [Humble]: a start joint outside its bounds by at most
  ``start_state_max_bounds_error`` (0.05) is moved onto the bound; further out it stays (and the
  planner refuses it).
- ``FixStartStateCollision`` [Humble]: a start in collision is jiggled (``jiggle_fraction``
  0.05 of each joint's range, ``max_sampling_attempts`` 100, seeded); the found state becomes the
  start and the original start is put in front of the path.
- ``FixWorkspaceBounds`` / ``ValidateWorkspaceBounds``: MoveIt sets a 10 m workspace cube when the
  request has none; joint-space planning here never uses the workspace: no-op.
- ``ResolveConstraintFrames``: resolves subframes of goal constraints; the requests here have
  none (constraint frames are the planning frame or robot links): no-op.
  ``FixStartStatePathConstraints`` [Humble] (plans to a start that meets the path constraints
  first) is not implemented: a start that violates them is refused. ``CheckForStackedConstraints``
  [Jazzy] only warns: no-op.
- ``CheckStartStateBounds`` / ``CheckStartStateCollision`` [Jazzy]: refuse a start out of bounds
  (continuous joints wrapped first) or in collision.
- ``ValidateSolution``: the trajectory is checked densely for collisions.
- ``DisplayMotionPath``: publishes the path for RViz: no-op.
- ``AddTimeOptimalParameterization``: TOTG (:mod:`setup_assist.runtime.totg`), parameters
  ``path_tolerance``, ``resample_dt``, ``min_angle_change`` from the pipeline file.
- ``AddRuckigTrajectorySmoothing``: jerk-limited smoothing (:mod:`setup_assist.runtime.ruckig_smooth`).

An adapter MoveIt has but this runtime does not implement (``AddIterativeSplineParameterization``,
``AddTimeParameterization``: TOTG is used instead) is a warning; a name MoveIt does not have is an error
(pluginlib cannot load it, so move_group cannot start the pipeline).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import Diagnostic, PlanningError

#: Jazzy+ names.
REQUEST_JAZZY = {
    "ResolveConstraintFrames",
    "ValidateWorkspaceBounds",
    "CheckStartStateBounds",
    "CheckStartStateCollision",
    "CheckForStackedConstraints",
}
RESPONSE_JAZZY = {
    "AddTimeOptimalParameterization",
    "AddRuckigTrajectorySmoothing",
    "ValidateSolution",
    "DisplayMotionPath",
}
#: Humble/Iron names (all request adapters).
HUMBLE = {
    "AddTimeOptimalParameterization",
    "AddIterativeSplineParameterization",
    "AddTimeParameterization",
    "AddRuckigTrajectorySmoothing",
    "ResolveConstraintFrames",
    "FixWorkspaceBounds",
    "FixStartStateBounds",
    "FixStartStateCollision",
    "FixStartStatePathConstraints",
    "Empty",
}
#: What this runtime implements (short names).
IMPLEMENTED = {
    "FixStartStateBounds",
    "FixStartStateCollision",
    "FixWorkspaceBounds",
    "ValidateWorkspaceBounds",
    "ResolveConstraintFrames",
    "CheckStartStateBounds",
    "CheckStartStateCollision",
    "ValidateSolution",
    "DisplayMotionPath",
    "AddTimeOptimalParameterization",
    "AddRuckigTrajectorySmoothing",
    "Empty",
    "CheckForStackedConstraints",
    "FixStartStatePathConstraints",
}
_PREFIXES = {
    "default_planning_request_adapters": ("jazzy", "request"),
    "default_planning_response_adapters": ("jazzy", "response"),
    "default_planner_request_adapters": ("humble", "request"),
}
TIMING = ("AddTimeOptimalParameterization", "AddRuckigTrajectorySmoothing")
_POST = (
    *TIMING,
    "AddIterativeSplineParameterization",
    "AddTimeParameterization",
    "ValidateSolution",
    "DisplayMotionPath",
)


@dataclass(frozen=True)
class Adapter:
    """One adapter: full plugin name, short class name, and where it is listed."""

    name: str
    short: str
    stage: str  # "pre" (before the planner) or "post" (on its answer)
    line: int | None = None


@dataclass(frozen=True)
class AdapterChain:
    """A pipeline's adapters and their parameters.

    Attributes:
        pipeline: ``ompl``, ``pilz_industrial_motion_planner``...
        style: ``jazzy`` (two lists), ``humble`` (one string) or ``none`` (no file / no adapters).
        pre: Adapters run before the planner, in order.
        post: Adapters run on the planner's answer, in order.
        params: ``start_state_max_bounds_error``, ``jiggle_fraction``, ``max_sampling_attempts``,
            ``path_tolerance``, ``resample_dt``, ``min_angle_change``.
        diagnostics: ``adapter-unknown`` (error), ``adapter-unsupported`` (warning), ``adapter-schema``.
        path: The pipeline file.
    """

    pipeline: str
    style: str
    pre: tuple[Adapter, ...] = ()
    post: tuple[Adapter, ...] = ()
    params: dict = field(default_factory=dict)
    diagnostics: tuple[Diagnostic, ...] = ()
    path: str | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.short for a in (*self.pre, *self.post))

    def has(self, short: str) -> bool:
        return short in self.names

    def raise_on_errors(self) -> None:
        """PlanningError for the first error finding (move_group would not start the pipeline)."""
        for d in self.diagnostics:
            if d.severity == "error":
                raise PlanningError(d.message, path=d.path, line=d.line)


DEFAULT_PARAMS = {
    "start_state_max_bounds_error": 0.05,
    "jiggle_fraction": 0.05,
    "max_sampling_attempts": 100,
    "path_tolerance": 0.1,
    "resample_dt": 0.1,
    "min_angle_change": 0.001,
}


def read_adapter_chain(layout, pipeline: str = "ompl") -> AdapterChain:
    """The adapters of ``config/<pipeline>_planning.yaml`` (Jazzy lists or Humble's string)."""
    doc = layout.yaml.get(f"{pipeline}_planning")
    if doc is None or not isinstance(doc.data, dict):
        return AdapterChain(pipeline, "none", params=dict(DEFAULT_PARAMS))
    data = doc.data
    p = str(doc.path)
    diags: list[Diagnostic] = []
    params = dict(DEFAULT_PARAMS)
    for k in params:
        v = data.get(k)
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v <= 0:
            diags.append(
                Diagnostic("error", "adapter-schema", f"{k} must be a positive number, got {v!r}", p, doc.line(k))
            )
            continue
        params[k] = float(v) if k != "max_sampling_attempts" else int(v)
    entries: list[tuple[str, str, int | None]] = []  # (name, key, line)
    style = "none"
    for key in ("request_adapters", "response_adapters"):
        v = data.get(key)
        if v is None:
            continue
        if isinstance(v, str):
            style = "humble" if style != "jazzy" else style
            for name in v.split():
                entries.append((name, key, doc.line(key)))
        elif isinstance(v, list) and all(isinstance(x, str) for x in v):
            style = "jazzy"
            for i, name in enumerate(v):
                entries.append((name.strip(), key, doc.line(key, i) or doc.line(key)))
        else:
            diags.append(
                Diagnostic(
                    "error",
                    "adapter-schema",
                    f"{key} must be a list of adapter names (or, on Humble, one space-separated string)",
                    p,
                    doc.line(key),
                )
            )
    pre: list[Adapter] = []
    post: list[Adapter] = []
    for name, key, line in entries:
        prefix, _, short = name.rpartition("/")
        known = prefix in _PREFIXES
        why = "is not a MoveIt planning adapter"
        if known:
            flavour, kind = _PREFIXES[prefix]
            table = HUMBLE if flavour == "humble" else (REQUEST_JAZZY if kind == "request" else RESPONSE_JAZZY)
            known = short in table
            if known and flavour == "jazzy" and key != f"{kind}_adapters":
                known = False
                why = f"is a {kind} adapter listed under {key}"
        if not known:
            hint = _suggest(short) if why.startswith("is not") else ""
            diags.append(
                Diagnostic(
                    "error",
                    "adapter-unknown",
                    f"{key}: '{name}' {why}; pluginlib cannot load it and move_group does not "
                    f"start the {pipeline} pipeline{hint}",
                    p,
                    line,
                )
            )
            continue
        if short not in IMPLEMENTED:
            diags.append(
                Diagnostic(
                    "warning",
                    "adapter-unsupported",
                    f"{key}: {name} is a MoveIt adapter the bundled runtime does not implement; plans here skip it"
                    + ("; time parameterization falls back to TOTG" if "Parameterization" in short else ""),
                    p,
                    line,
                )
            )
        stage = "post" if short in _POST else "pre"
        (post if stage == "post" else pre).append(Adapter(name, short, stage, line))
    return AdapterChain(pipeline, style if entries else "none", tuple(pre), tuple(post), params, tuple(diags), p)


def _suggest(short: str) -> str:
    import difflib

    cands = difflib.get_close_matches(short, sorted(REQUEST_JAZZY | RESPONSE_JAZZY | HUMBLE), n=1)
    return f" (did you mean {cands[0]}?)" if cands else ""


@dataclass
class RequestOutcome:
    """What the pre-adapters did: the (possibly fixed) start, a state to put before the path, notes."""

    start: np.ndarray
    prefix: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)


def apply_pre(chain: AdapterChain, pm, group: str, start: np.ndarray, validity, seed: int = 0) -> RequestOutcome:
    """Run the chain's pre-planner adapters on the start state.

    Raises:
        PlanningError: CheckStartStateBounds / CheckStartStateCollision refuse the start, or
            FixStartStateCollision found no valid state nearby.
    """
    out = RequestOutcome(np.array(start, dtype=float))
    g = pm.group(group)
    lim = pm.limits.position
    for a in chain.pre:
        q = out.start
        if a.short == "FixStartStateBounds":
            tol = chain.params["start_state_max_bounds_error"]
            q = pm.wrap_continuous(q)
            lo, hi = lim[:, 0], lim[:, 1]
            below, above = q < lo, q > hi
            fixable = (below & (lo - q <= tol)) | (above & (q - hi <= tol))
            for i in np.flatnonzero(fixable):
                out.notes.append(
                    f"FixStartStateBounds: {pm.model.active_joint_names[i]} {q[i]:.6g} moved onto its bound"
                )
            out.start = np.where(fixable & below, lo, np.where(fixable & above, hi, q))
        elif a.short == "CheckStartStateBounds":
            q = pm.wrap_continuous(q)
            names = pm.model.active_joint_names
            bad = [i for i in g.indices if q[i] < lim[i, 0] - 1e-9 or q[i] > lim[i, 1] + 1e-9]
            if bad:
                i = bad[0]
                raise PlanningError(
                    f"CheckStartStateBounds: start joint {names[i]} = {q[i]:.6g} is outside its bounds "
                    f"[{lim[i, 0]:.6g}, {lim[i, 1]:.6g}] (START_STATE_INVALID)"
                )
            out.start = q
        elif a.short == "CheckStartStateCollision":
            if validity is not None and bool(validity.in_collision(q[None])[0]):
                raise PlanningError(
                    f"CheckStartStateCollision: the start state is in collision: {validity.explain(q)} (START_STATE_IN_COLLISION)"
                )
        elif a.short == "FixStartStateCollision":
            if validity is None or not bool(validity.in_collision(q[None])[0]):
                continue
            rng = np.random.default_rng(seed)
            from setup_assist.model.ranges import sampling_bounds

            wlo, whi = sampling_bounds(lim[g.indices, 0], lim[g.indices, 1])  # absurd ranges: their window
            span = (whi - wlo) * chain.params["jiggle_fraction"]
            for _ in range(int(chain.params["max_sampling_attempts"])):
                c = q.copy()
                c[g.indices] = np.clip(q[g.indices] + rng.uniform(-span, span), lim[g.indices, 0], lim[g.indices, 1])
                if bool(validity.valid(c[None])[0]):
                    out.prefix = q.copy()
                    out.start = c
                    out.notes.append(
                        "FixStartStateCollision: the start was in collision; planning from a jiggled state nearby"
                    )
                    break
            else:
                raise PlanningError(
                    f"FixStartStateCollision: the start state is in collision ({validity.explain(q)}) and no valid state "
                    f"was found within jiggle_fraction {chain.params['jiggle_fraction']:g} in "
                    f"{chain.params['max_sampling_attempts']} attempts"
                )
    return out


def timing_steps(chain: AdapterChain) -> tuple[str, ...]:
    """The time parameterization the chain asks for, in order: ``totg``, ``ruckig``."""
    steps = []
    for a in chain.post:
        if a.short == "AddTimeOptimalParameterization":
            steps.append("totg")
        elif a.short in ("AddIterativeSplineParameterization", "AddTimeParameterization"):
            steps.append("totg")  # not implemented: reported as adapter-unsupported
        elif a.short == "AddRuckigTrajectorySmoothing":
            steps.append("ruckig")
    return tuple(steps)


def time_path(
    chain: AdapterChain | None,
    pm,
    group: str,
    waypoints: np.ndarray,
    *,
    method: str | None = None,
    velocity_scaling: float | None = None,
    acceleration_scaling: float | None = None,
    toppra_dt: float = 0.05,
):
    """Time a joint path as the chain's response adapters do.

    Args:
        chain: The pipeline's adapters (None: TOTG, MoveIt's default pipeline).
        method: ``totg`` or ``toppra`` replaces the chain's time-optimal step; None keeps it.

    Returns:
        ``(trajectory or None, steps run, notes)``; None when the chain lists no time
        parameterization (MoveIt then answers with an untimed path).

    Raises:
        PlanningError: the parameterization or smoothing fails.
    """
    from setup_assist.runtime.ruckig_smooth import jerk_limits, smooth
    from setup_assist.runtime.timing import time_parameterize
    from setup_assist.runtime.totg import totg

    g = pm.group(group)
    lim = pm.limits
    vs = velocity_scaling or lim.velocity_scaling
    as_ = acceleration_scaling or lim.acceleration_scaling
    steps = timing_steps(chain) if chain is not None and chain.style != "none" else ("totg",)
    notes: list[str] = []
    if not steps:
        notes.append(
            "the pipeline lists no time parameterization adapter: the path is returned untimed, as MoveIt returns it"
        )
        return None, (), notes
    params = chain.params if chain is not None else DEFAULT_PARAMS
    traj = None
    done: list[str] = []
    for st in steps:
        if st == "totg" and traj is None:
            if method == "toppra":
                traj = time_parameterize(
                    waypoints,
                    g.variables,
                    lim.velocity[g.indices],
                    lim.acceleration[g.indices],
                    velocity_scaling=vs,
                    acceleration_scaling=as_,
                    resample_dt=toppra_dt,
                )
                done.append("toppra")
            else:
                traj = totg(
                    waypoints,
                    g.variables,
                    lim.velocity[g.indices],
                    lim.acceleration[g.indices],
                    velocity_scaling=vs,
                    acceleration_scaling=as_,
                    path_tolerance=params["path_tolerance"],
                    resample_dt=params["resample_dt"],
                    min_angle_change=params["min_angle_change"],
                )
                done.append("totg")
        elif st == "ruckig":
            if traj is None:  # Ruckig alone needs a timed input: MoveIt's planners answer untimed
                raise PlanningError(
                    "AddRuckigTrajectorySmoothing needs a timed trajectory; list AddTimeOptimalParameterization before it"
                )
            jerk, defaulted = jerk_limits(pm, g.indices)
            if defaulted:
                notes.append(f"no jerk limit for {', '.join(defaulted)}: Ruckig uses MoveIt's default 1000 rad/s^3")
            traj = smooth(
                traj,
                lim.velocity[g.indices],
                lim.acceleration[g.indices],
                jerk,
                velocity_scaling=vs,
                acceleration_scaling=as_,
            ).trajectory
            done.append("ruckig")
    return traj, tuple(done), notes
