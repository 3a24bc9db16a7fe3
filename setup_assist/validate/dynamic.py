"""Dynamic checks: plan with the package through the bundled runtime.

Per planning group: plan between every pair of the group's named poses, and ``K`` random
queries (seeded); each plan is simplified, time-parameterized under joint_limits.yaml and densely
re-checked (:func:`setup_assist.runtime.planner.plan`). Reports the success rate and
planning-time percentiles per group.

Random queries are chosen so that a failure means a defect, not bad luck: the start is a random
collision-free configuration (other joints at the package's start state), and the goal is where a
collision-free random walk from that start ends, in steps no longer than the planner's own
collision-checking resolution (``longest_valid_segment_fraction`` of the space's extent). So a
path is known to exist. Each query uses the group's own ``default_planner_config``; a query that
fails is retried once with another seed and MoveIt's default planning time (5 s) before it counts.

Every query goes through the OMPL pipeline's adapter chain as move_group runs it
(:func:`setup_assist.runtime.adapters.read_adapter_chain`: ``request_adapters`` /
``response_adapters`` of ``ompl_planning.yaml``, Jazzy lists or Humble's string): a chain that
does not load (an adapter MoveIt does not have, a wrong parameter type) is an error
(``dynamic-adapter-chain``) and nothing is planned; a request adapter that refuses a query and a
response adapter that fails (time parameterization, smoothing) fail that query.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from setup_assist.errors import SetupAssistError
from setup_assist.runtime.planner import PlanOptions, plan

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class QueryOutcome:
    """One planning query of the dynamic checks."""

    kind: str  # "named" | "random"
    start: str
    goal: str
    success: bool
    status: str
    message: str
    planning_time_s: float
    duration_s: float | None = None
    attempts: int = 1

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "attempts": self.attempts,
            "kind": self.kind,
            "start": self.start,
            "goal": self.goal,
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "planning_time_s": round(self.planning_time_s, 6),
            "trajectory_duration_s": None if self.duration_s is None else round(self.duration_s, 6),
        }


@dataclass(frozen=True)
class GroupDynamics:
    """Dynamic-check results of one group.

    Attributes:
        group: Group name; ``planner``: the planner config used.
        queries: Every query, named-pose pairs first.
        skipped: Why the group was not planned for (empty if it was).
    """

    group: str
    planner: str = ""
    queries: tuple[QueryOutcome, ...] = ()
    skipped: str = ""

    @property
    def success_rate(self) -> float:
        """Share of successful queries (1.0 when there were none)."""
        return sum(q.success for q in self.queries) / len(self.queries) if self.queries else 1.0

    def percentile_ms(self, p: float) -> float | None:
        """Planning-time percentile of the successful queries [ms] (None if none succeeded)."""
        t = [q.planning_time_s for q in self.queries if q.success]
        return float(np.percentile(t, p) * 1000.0) if t else None

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        p50, p90 = self.percentile_ms(50), self.percentile_ms(90)
        return {
            "group": self.group,
            "planner": self.planner,
            "skipped": self.skipped,
            "queries": len(self.queries),
            "successes": sum(q.success for q in self.queries),
            "success_rate": round(self.success_rate, 6),
            "planning_time_ms_p50": None if p50 is None else round(p50, 3),
            "planning_time_ms_p90": None if p90 is None else round(p90, 3),
            "results": [q.to_dict() for q in self.queries],
        }


@dataclass(frozen=True)
class DynamicOptions:
    """Options of :func:`run_dynamic`.

    Attributes:
        queries: Random start/goal pairs per group (``--queries K``).
        seed: Seed of the random configurations and of OMPL.
        time: Planning time per query [s].
        groups: Only these groups (empty: all).
        max_sample_attempts: Random configurations tried per needed valid one.
    """

    queries: int = 10
    seed: int = 0
    time: float = 2.0
    groups: tuple[str, ...] = ()
    max_sample_attempts: int = 200
    planner: str | None = None
    skip_groups: tuple[str, ...] = field(default_factory=tuple)


def random_valid_configs(pm, group: str, validity, n: int, rng: np.random.Generator, max_attempts: int = 200) -> np.ndarray:
    """Up to ``n`` collision-free full configurations varying only ``group``'s joints."""
    g = pm.group(group)
    from setup_assist.model.ranges import sampling_bounds

    lo, hi = sampling_bounds(pm.limits.position[g.indices, 0], pm.limits.position[g.indices, 1])
    base = pm.start_state()
    out: list[np.ndarray] = []
    tried = 0
    batch = max(16, 2 * n)
    while len(out) < n and tried < n * max_attempts:
        Q = np.repeat(base[None], batch, axis=0)
        Q[:, g.indices] = rng.uniform(lo, hi, size=(batch, len(g.indices)))
        ok = validity.valid(Q)
        out += list(Q[ok])
        tried += batch
    return np.array(out[:n]).reshape(-1, len(base))


#: MoveIt's default allowed planning time [s] (MotionPlanRequest / RViz / MoveGroupInterface).
MOVEIT_PLANNING_TIME = 5.0
#: Steps of the random walk that picks a random query's goal.
WALK_STEPS = 240


def random_walk_goals(pm, group: str, validity, starts: np.ndarray, rng: np.random.Generator, steps: int = WALK_STEPS) -> np.ndarray:
    """Goals reached from each start by a collision-free random walk of ``group``'s joints.

    All walks advance together (one batched validity check per step). A step moves the group's
    joints by at most the planner's collision-checking resolution (``longest_valid_segment_fraction``
    × the extent of the group's joint space, OMPL's rule), in a direction that keeps some momentum
    so the walk travels; a step into collision or out of bounds is refused and the direction drawn
    again. Each goal is thus connected to its start through free space at the planner's resolution.
    """
    g = pm.group(group)
    idx = np.asarray(g.indices)
    from setup_assist.model.ranges import sampling_bounds

    lo, hi = sampling_bounds(pm.limits.position[idx, 0], pm.limits.position[idx, 1])  # absurd ranges: a window
    gs = pm.group_planners.get(group)
    lvsf = gs.longest_valid_segment_fraction if gs else 0.005
    extent = float(np.sqrt(np.sum((hi - lo) ** 2)))
    step = max(1e-6, lvsf * extent)
    Q = np.array(starts, dtype=float)
    if Q.size == 0:
        return Q
    k, n = len(Q), len(idx)

    def unit(v):
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)

    d = unit(rng.normal(size=(k, n)))
    for _ in range(steps):
        d = unit(0.85 * d + 0.15 * unit(rng.normal(size=(k, n))))
        P = Q.copy()
        P[:, idx] = Q[:, idx] + step * d
        inside = np.all((P[:, idx] >= lo) & (P[:, idx] <= hi), axis=1)
        ok = np.zeros(k, dtype=bool)
        if inside.any():
            ok[inside] = validity.valid(P[inside])
        Q[ok] = P[ok]
        bad = ~ok
        if bad.any():
            d[bad] = unit(rng.normal(size=(int(bad.sum()), n)))
    return Q


def _run_one(pm, group, a, b, validity, opts: PlanOptions, kind, na, nb, *, retry: bool = True) -> QueryOutcome:
    """Plan one query; a failure is retried once with another seed and MoveIt's default planning time."""
    from dataclasses import replace

    attempts = 0
    for o in (opts, replace(opts, seed=opts.seed + 7919, time=max(opts.time, MOVEIT_PLANNING_TIME))):
        attempts += 1
        try:
            r = plan(pm, group, a, b, validity, o)
        except SetupAssistError as e:
            return QueryOutcome(kind, na, nb, False, "refused", e.message, 0.0, attempts=attempts)
        dur = r.trajectory.duration if r.trajectory is not None else None
        out = QueryOutcome(kind, na, nb, r.success, r.status, r.message, r.planning_time_s, dur, attempts)
        if r.success or not retry or r.status == "time-parameterization":
            return out
    return out


def _adapter_chain(ctx, names: list[str], out: dict[str, GroupDynamics]):
    """The OMPL pipeline's adapter chain (None: no ompl_planning.yaml, MoveIt's defaults), and
    whether it loads; a chain that does not load is an error and every group is skipped."""
    from setup_assist.runtime.adapters import read_adapter_chain

    pm = ctx.pm
    if pm.layout.yaml.get("ompl_planning") is None:
        return None, True
    chain = read_adapter_chain(pm.layout, "ompl")
    try:
        chain.raise_on_errors()
    except SetupAssistError as e:
        why = f"the OMPL pipeline does not load ({e.message}); move_group refuses every OMPL request"
        ctx.add("dynamic-adapter-chain", why, e.path or chain.path, e.line)
        for gname in names:
            out[gname] = GroupDynamics(gname, skipped=why)
        return chain, False
    return chain, True


def run_dynamic(ctx, options: DynamicOptions, on_progress=None) -> dict[str, GroupDynamics]:
    """Plan for every group; add findings to ``ctx``; return the per-group results."""
    from setup_assist.runtime.planner import select_planner

    pm, validity = ctx.pm, ctx.validity
    out: dict[str, GroupDynamics] = {}
    rng = np.random.default_rng(options.seed)
    names = [g for g in pm.groups if not options.groups or g in options.groups]
    total = len(names)
    chain, loads = _adapter_chain(ctx, names, out)
    if not loads:
        names = []
    for gi, gname in enumerate(names):
        g = pm.groups[gname]
        if on_progress:
            on_progress(gi, total)
        if not g.variables:
            out[gname] = GroupDynamics(gname, skipped="no active joints")
            ctx.add("dynamic-skipped", f"group '{gname}': no active joints, nothing to plan", pm.layout.srdf_path, g.line)
            continue
        try:
            pname, _ = select_planner(pm, gname, options.planner)
        except SetupAssistError as e:
            out[gname] = GroupDynamics(gname, skipped=e.message)
            ctx.add("dynamic-skipped", f"group '{gname}': {e.message}", pm.layout.srdf_path, g.line)
            continue
        popts = PlanOptions(planner=options.planner, time=options.time, seed=options.seed, adapters=chain)
        results: list[QueryOutcome] = []
        poses = pm.poses_of(gname)
        # a pose in collision or out of bounds is reported by the pose checks; planning to it is left out
        usable = []
        for a in poses:
            try:
                qa = pm.named_state(gname, a)
            except SetupAssistError:
                continue
            if bool(validity.in_bounds(qa[None])[0]) and bool(validity.valid(qa[None])[0]):
                usable.append((a, qa))
        for (a, qa), (b, qb) in combinations(usable, 2):
            results.append(_run_one(pm, gname, qa, qb, validity, popts, "named", a, b))
        sub = np.random.default_rng(rng.integers(2**63))
        S = random_valid_configs(pm, gname, validity, options.queries, sub, options.max_sample_attempts) if options.queries else np.zeros((0, 0))
        if options.queries and len(S) < 1:
            ctx.add(
                "dynamic-no-valid-samples",
                f"group '{gname}': no collision-free random configuration in {options.queries * options.max_sample_attempts} samples "
                "(is the robot in self-collision everywhere? check the ACM)",
                pm.layout.srdf_path,
                g.line,
            )
        G = random_walk_goals(pm, gname, validity, S, sub) if len(S) else S
        for k in range(len(S)):
            results.append(_run_one(pm, gname, S[k], G[k], validity, popts, "random", f"random#{k}", f"walk#{k}"))
        gd = GroupDynamics(gname, pname, tuple(results))
        out[gname] = gd
        tp = [r for r in results if r.status == "time-parameterization"]
        if tp:
            ctx.add("dynamic-time-parameterization", f"group '{gname}': {len(tp)} plan(s) could not be time-parameterized: {tp[0].message}", pm.layout.paths.get("joint_limits"), None)
        for r in results:
            if r.kind == "named" and not r.success and r.status != "time-parameterization":
                ctx.add("dynamic-named-pose-plan", f"group '{gname}': {r.start} -> {r.goal} failed ({r.status}): {r.message}", pm.layout.srdf_path, g.line)
        rnd = [r for r in results if r.kind == "random" and r.status != "time-parameterization"]
        failed = [r for r in rnd if not r.success]
        if failed:
            sev = "error" if len(failed) == len(rnd) else "warning"
            ctx.add(
                "dynamic-random-plan",
                f"group '{gname}': {len(failed)} of {len(rnd)} random queries failed (first: {failed[0].status}: {failed[0].message})",
                pm.layout.srdf_path,
                g.line,
                severity=sev,
            )
    if on_progress:
        on_progress(total, total)
    return out
