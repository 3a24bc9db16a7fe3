"""The self-collision matrix (MoveIt's ``computeDefaultCollisions``), reproducible and fast.

:func:`compute_collision_matrix` classifies every pair of links with collision geometry:

* **Adjacent**: joined by a joint once geometry-less links are contracted (:mod:`.adjacency`).
* **Default**: in collision in MoveIt's default state (0, or the midpoint when 0 is out of bounds).
* **Always**: in more than ``floor(200 f)`` of a batch of 200 random samples (at most 199, so
  ``f = 1.0`` means "in all 200"); batches repeat until one adds no new Always pair.
* **Never**: not seen in collision in any random sample (the Always batches and the ``samples``
  main samples). Its ``p_upper_95 = 1 - 0.05**(1/N)`` bounds, at 95 % confidence, the chance
  that a uniformly random configuration puts the pair in collision.
* ``None``: seen colliding sometimes; the pair stays enabled.

Determinism: the main samples are cut into fixed chunks (:data:`CHUNK`) grouped into rounds of
2, 2, 4, 8, ... chunks; each chunk's samples come from ``(seed, chunk)`` and each chunk checks the
pairs not yet seen colliding *before its round*. None of this depends on ``jobs`` or the
executor: chunks are grouped into tasks (:func:`setup_assist.collision.sampling.run_chunks`)
and a round's results are folded in chunk order as they stream in, so the result (counts,
witnesses, bounds) is identical for any number of worker processes or Dask workers, and memory
does not grow with the sample count. Dropping pairs already seen colliding does not change any
classification.

Statistics per pair: ``samples`` counts the random samples in which the pair was checked
(a pair stops being checked from the round after it was first seen colliding) and
``collisions`` those in which it collided. Default pairs are checked only in the default state
(0 random samples, its witness is the default state); Adjacent pairs are never checked.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from setup_assist.collision.adjacency import adjacent_pairs
from setup_assist.collision.backends import BACKENDS, CONTACT_TOLERANCE, make_backend
from setup_assist.collision.budget import check_pair_budget
from setup_assist.collision.engine import Engine, engine_for_links, merge_axis_tables
from setup_assist.collision.sampling import (
    PHASE_ALWAYS,
    PHASE_MAIN,
    RoundData,
    SamplingContext,
    Tally,
    forget,
    run_chunks,
)
from setup_assist.collision.shapes import GEOMETRY_MODES, CollisionSetupError, robot_shapes
from setup_assist.collision.witness import Witness
from setup_assist.errors import Diagnostic
from setup_assist.executors import chunk_groups, resolve, single_threaded_blas
from setup_assist.executors import default_jobs as _default_jobs
from setup_assist.model.types import RobotModel

log = logging.getLogger(__name__)

#: Samples per Always batch (MoveIt's ``SMALL_TRIAL_COUNT``).
ALWAYS_BATCH = 200
#: Samples per main-phase chunk (fixed: results must not depend on the number of processes).
CHUNK = 1000
#: Slices of one Always batch (fixed, whatever the number of workers).
ALWAYS_SLICES = 2
#: Tasks per worker per round (load balance; chunks are grouped into tasks, results do not change).
TASKS_PER_WORKER = 8
#: What a remote worker imports for the sampling's and the falsification's tasks (scipy.spatial:
#: 0.35 s of a cold Dask worker's first search task); preloaded while this process builds the engine.
WORKER_MODULES = ("setup_assist.collision.sampling",)
SEARCH_MODULES = ("setup_assist.collision.search.remote", "scipy.spatial")
REASONS = ("Adjacent", "Default", "Always", "Never")
#: Restarts of the targeted search per Never candidate (its patience: ``safety.FALSIFY_PATIENCE``): exactly the audit's
#: defaults, so an audit of the SRDF repeats this search (same generator per pair) and cannot
#: find a collision through it on a Never we wrote (measured on tiago: with 8 restarts and
#: patience 2, the audit found 2 of our Never pairs colliding). Costs in docs/collisions.md.
FALSIFY_RESTARTS = 32
#: Why a pair the sampling would have disabled stays enabled (``PairResult.note``).
NOTES = ("falsified", "default_hides_collisions", "hull_default_only", "hull_always_only")


@dataclass(frozen=True, slots=True)
class CollisionOptions:
    """Options of :func:`compute_collision_matrix`.

    Attributes:
        samples: Main-phase random samples (MoveIt's ``--trials``), ``>= 0``.
        seed: Seed of every random sample; same inputs + seed give the same matrix.
        min_collision_fraction: ``f`` in (0, 1]: Always needs more than ``floor(200 f)`` hits
            in a batch of 200 (capped at 199).
        geometry: ``hull`` (default), ``mesh`` or ``decomposed``.
        backend: ``coal`` (default) or ``fcl``.
        jobs: Worker processes; None = every available core.
        decomposition: For ``decomposed``: the decomposition result (``.pieces``).
        decision_geometry: Geometry Default and Always are decided on (``mesh``: what MoveIt
            checks, so an over-approximation never disables a pair); None = ``geometry``.
        falsify: Run the audit's targeted search on every Never candidate; a pair it finds
            colliding stays enabled (False: MoveIt's plain sampling).
        falsify_restarts: Restarts of that search per pair (its budget).
        default_hide_limit: Default pairs colliding on the meshes in at least this fraction of
            uniform samples (and less than half) stay enabled; 1.0 = MoveIt's rule (disable
            every Default pair, but measure and report the rate); None = do not measure. The
            library default is 1.0 (the plain classification, which the audit's first stage
            relies on); the ``collisions`` and ``generate`` commands and ``batch`` default to
            0.01 (see docs/collisions.md; generate then moves its start state off a colliding
            default state).
        executor: Where the sampling runs (:mod:`setup_assist.executors`); None: local
            processes (``jobs``). The result is the same whatever runs it.
    """

    samples: int = 100_000
    seed: int = 0
    min_collision_fraction: float = 0.95
    geometry: str = "hull"
    backend: str = "coal"
    jobs: int | None = None
    decomposition: Any = field(default=None, compare=False)
    decision_geometry: str | None = "mesh"
    falsify: bool = True
    falsify_restarts: int = FALSIFY_RESTARTS
    default_hide_limit: float | None = 1.0
    executor: Any = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if int(self.samples) < 0:
            raise CollisionSetupError(f"samples must be >= 0, got {self.samples}")
        if int(self.seed) < 0:
            raise CollisionSetupError(f"seed must be >= 0, got {self.seed}")
        f = float(self.min_collision_fraction)
        if not (0.0 < f <= 1.0):
            raise CollisionSetupError(f"min-collision-fraction must be in (0, 1], got {self.min_collision_fraction}")
        if self.geometry not in GEOMETRY_MODES:
            raise CollisionSetupError(
                f"unknown geometry mode '{self.geometry}'; choose one of {', '.join(GEOMETRY_MODES)}"
            )
        if self.backend not in BACKENDS:
            raise CollisionSetupError(f"unknown backend '{self.backend}'; choose one of {', '.join(BACKENDS)}")
        if self.jobs is not None and int(self.jobs) < 1:
            raise CollisionSetupError(f"jobs must be >= 1, got {self.jobs}")
        if self.decision_geometry is not None and self.decision_geometry not in GEOMETRY_MODES:
            raise CollisionSetupError(f"unknown decision geometry '{self.decision_geometry}'")
        if int(self.falsify_restarts) < 1:
            raise CollisionSetupError(f"falsify-restarts must be >= 1, got {self.falsify_restarts}")
        if self.default_hide_limit is not None and not (0.0 <= float(self.default_hide_limit) <= 1.0):
            raise CollisionSetupError(f"default-hide-limit must be in [0, 1], got {self.default_hide_limit}")

    @property
    def always_limit(self) -> int:
        """A pair is Always when its hits in one batch exceed this (``floor(200 f)``, at most 199)."""
        return min(int(math.floor(ALWAYS_BATCH * float(self.min_collision_fraction) + 1e-9)), ALWAYS_BATCH - 1)


@dataclass(frozen=True, slots=True)
class PairResult:
    """The verdict and statistics of one link pair.

    Attributes:
        link1: First link (``link1 < link2``).
        link2: Second link.
        reason: ``Adjacent``, ``Default``, ``Always``, ``Never``, or None (stays enabled).
        collisions: Random samples in which the pair collided.
        samples: Random samples in which the pair was checked.
        p_upper_95: For Never: 95 % upper bound on the collision probability, ``1 - 0.05**(1/samples)``.
        min_distance: For Never: the smallest distance [m] the narrow phase measured (samples the
            prefilter could not clear); None when every sample was cleared cheaply (never close).
        witness: For pairs seen colliding: ``((joint, value), ...)`` of one colliding configuration.
        note: Why a pair the sampling would have disabled stays enabled (one of :data:`NOTES`):
            ``falsified`` (the targeted search found a collision), ``default_hides_collisions``
            (Default, but it collides elsewhere too), ``hull_default_only`` /
            ``hull_always_only`` (only the hulls overlap: the meshes do not confirm it).
        decided_on: Geometry a Default / Always decision was taken on.
        mesh_collisions: Default / Always: uniform samples in collision on the decision geometry
            (Default: away from the default state; Always: the best batch of 200).
        mesh_samples: The samples behind ``mesh_collisions``.
        falsify_evaluations: Distance evaluations the targeted search spent on this pair.
        closest_distance: Never: the closest approach [m] sampling and search found.
        witness_geometry: Falsified pairs: ``mesh`` when the URDF's meshes collide at the
            witness too, else the Never geometry.
        depth: Falsified pairs: penetration depth [m] on ``witness_geometry`` (None if not measurable).
        elements: Falsified pairs: the colliding collision elements.
    """

    link1: str
    link2: str
    reason: str | None
    collisions: int
    samples: int
    p_upper_95: float | None = None
    min_distance: float | None = None
    witness: tuple[tuple[str, float], ...] | None = None
    note: str | None = None
    decided_on: str | None = None
    mesh_collisions: int | None = None
    mesh_samples: int | None = None
    falsify_evaluations: int | None = None
    closest_distance: float | None = None
    witness_geometry: str | None = None
    depth: float | None = None
    elements: tuple[str, str] | None = None

    @property
    def disabled(self) -> bool:
        """Whether the pair gets a ``disable_collisions`` entry."""
        return self.reason is not None

    def to_dict(self) -> dict[str, Any]:
        """JSON form (keys of the issue's report format)."""
        d: dict[str, Any] = {
            "link1": self.link1,
            "link2": self.link2,
            "reason": self.reason,
            "collisions": self.collisions,
            "samples": self.samples,
        }
        if self.p_upper_95 is not None:
            d["p_upper_95"] = self.p_upper_95
        if self.min_distance is not None:
            d["min_distance"] = self.min_distance
        if self.witness is not None:
            d["witness"] = dict(self.witness)
        for k in ("note", "decided_on", "mesh_collisions", "mesh_samples", "witness_geometry", "depth"):
            v = getattr(self, k)
            if v is not None:
                d[k] = v
        if self.mesh_collisions is not None and self.mesh_samples:
            d["mesh_fraction"] = round(self.mesh_collisions / self.mesh_samples, 6)
        if self.elements is not None:
            d["elements"] = list(self.elements)
        if self.reason == "Never":
            d["established"] = {
                "samples": self.samples,
                "falsify_evaluations": self.falsify_evaluations or 0,
                "closest_distance": self.closest_distance if self.closest_distance is not None else self.min_distance,
                "p_upper_95": self.p_upper_95,
            }
        elif self.note == "falsified":
            d["falsify_evaluations"] = self.falsify_evaluations
        return d


@dataclass(frozen=True)
class CollisionMatrix:
    """Result of :func:`compute_collision_matrix`.

    Attributes:
        robot: URDF robot name.
        links: Links with collision geometry (sorted).
        pairs: Every pair of them, sorted by ``(link1, link2)``.
        samples: Main-phase samples requested.
        always_samples: Random samples drawn by the Always batches.
        seed: The seed.
        geometry: Geometry mode used.
        backend: Narrow-phase backend used.
        min_collision_fraction: ``f`` of the Always test.
        contact_tolerance: Distance [m] below which shapes count as colliding.
        elapsed_s: Wall time of the computation [s] (the only field that varies between runs).
        diagnostics: Non-fatal findings.
        decision_geometry: Geometry Default and Always were decided on.
        falsify: Whether Never candidates were falsified by the targeted search.
        falsify_restarts: Its restarts per pair (0 when off).
        falsify_evaluations: Its distance evaluations over all pairs.
        default_hide_limit: The Default policy's threshold (None: not measured).
        refine_s: Wall time of the post-pass (decisions on the meshes, falsification) [s].
    """

    robot: str
    links: tuple[str, ...]
    pairs: tuple[PairResult, ...]
    samples: int
    always_samples: int
    seed: int
    geometry: str
    backend: str
    min_collision_fraction: float
    contact_tolerance: float
    elapsed_s: float
    diagnostics: tuple[Diagnostic, ...] = ()
    decision_geometry: str | None = None
    falsify: bool = False
    falsify_restarts: int = 0
    falsify_evaluations: int = 0
    default_hide_limit: float | None = None
    refine_s: float = 0.0

    def pair(self, a: str, b: str) -> PairResult:
        """The result for links ``a`` and ``b`` (either order; KeyError if not a pair)."""
        key = (a, b) if a < b else (b, a)
        return self._by_key[key]

    @functools.cached_property
    def _by_key(self) -> dict[tuple[str, str], PairResult]:
        """Pairs by ``(link1, link2)``, built on first use (an audit of a 500-link chain looks up
        96k pairs of 125k: a scan per lookup took minutes)."""
        return {(p.link1, p.link2): p for p in self.pairs}

    @property
    def disabled(self) -> tuple[tuple[str, str, str], ...]:
        """``(link1, link2, reason)`` of every disabled pair, sorted."""
        return tuple((p.link1, p.link2, p.reason) for p in self.pairs if p.reason is not None)

    def counts(self) -> dict[str, int]:
        """Number of pairs per reason (``enabled`` for the rest)."""
        out = {r: 0 for r in REASONS}
        out["enabled"] = 0
        for p in self.pairs:
            out[p.reason or "enabled"] += 1
        return out

    def to_json(self) -> dict[str, Any]:
        """The JSON report: ``samples``, ``seed``, ``geometry``, ``backend``, ``elapsed_s``, ``pairs``, ..."""
        return {
            "robot": self.robot,
            "links": list(self.links),
            "samples": self.samples,
            "always_samples": self.always_samples,
            "seed": self.seed,
            "geometry": self.geometry,
            "backend": self.backend,
            "min_collision_fraction": self.min_collision_fraction,
            "contact_tolerance": self.contact_tolerance,
            "elapsed_s": round(self.elapsed_s, 3),
            "counts": self.counts(),
            "decision_geometry": self.decision_geometry or self.geometry,
            "falsify": {
                "enabled": self.falsify,
                "restarts": self.falsify_restarts,
                "evaluations": self.falsify_evaluations,
                "falsified": sum(1 for p in self.pairs if p.note == "falsified"),
            },
            "default_hide_limit": self.default_hide_limit,
            "kept_enabled": {n: sum(1 for p in self.pairs if p.note == n) for n in NOTES},
            "pairs": [p.to_dict() for p in self.pairs],
            "diagnostics": [d.to_dict() for d in self.diagnostics],
        }


def p_upper_95(n: int) -> float:
    """95 % upper confidence bound on a probability after ``n`` trials with zero hits (exact binomial)."""
    return 1.0 if n <= 0 else float(1.0 - 0.05 ** (1.0 / n))


def default_jobs() -> int:
    """Every core this process may use (kept here for callers; see :mod:`setup_assist.executors`)."""
    return _default_jobs()


def _rounds(n_chunks: int) -> list[range]:
    """Chunk index ranges of the rounds: 2, 2, 4, 8, ... chunks."""
    out, start, size = [], 0, 2
    first = True
    while start < n_chunks:
        out.append(range(start, min(start + size, n_chunks)))
        start += size
        if not first:
            size *= 2
        first = False
    return out


# ---------------------------------------------------------------------------------------------


def compute_collision_matrix(
    model: RobotModel,
    options: CollisionOptions | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    *,
    on_stage: Callable[[str, int, int], None] | None = None,
) -> CollisionMatrix:
    """Classify every pair of links with collision geometry (MoveIt's ACM semantics).

    Args:
        model: The robot (meshes loaded).
        options: Samples, seed, geometry, backend, jobs, ...
        on_progress: ``callback(done_samples, total_samples)``, called from this process.
        on_stage: ``callback(stage, done, total)`` of the post-pass (``falsify``: pairs searched).

    Returns:
        The frozen :class:`CollisionMatrix`.

    Raises:
        CollisionSetupError: bad options, missing decomposition, unavailable backend.
    """
    opts = options or CollisionOptions()
    from setup_assist.executors import tune_malloc

    tune_malloc()  # per-slice arrays on the heap, not mmapped afresh (see tune_malloc)
    with single_threaded_blas():
        cm = _compute(model, opts, on_progress)
        if (
            opts.falsify
            or (opts.decision_geometry or opts.geometry) != opts.geometry
            or opts.default_hide_limit is not None
        ):
            from setup_assist.collision.safety import refine_matrix

            cm = refine_matrix(model, cm, opts, on_stage)
        return cm


def _compute(
    model: RobotModel, opts: CollisionOptions, on_progress: Callable[[int, int], None] | None
) -> CollisionMatrix:
    t0 = time.perf_counter()
    executor = resolve(opts.executor, opts.jobs)
    preload = getattr(executor, "preload", None)
    if preload is not None:  # a remote worker imports meanwhile
        preload(WORKER_MODULES + (opts.backend,) + (SEARCH_MODULES if opts.falsify else ()))
    diags: list[Diagnostic] = []
    shapes, fallbacks = robot_shapes(model, opts.geometry, opts.decomposition)
    if fallbacks:
        diags.append(
            Diagnostic(
                "warning",
                "decomposition-missing",
                f"{len(fallbacks)} mesh element(s) have no convex pieces in the decomposition and use their "
                f"convex hull: {', '.join(fallbacks[:8])}{' ...' if len(fallbacks) > 8 else ''}",
            )
        )
    links = tuple(sorted({s.body for s in shapes}))
    missing = sorted(set(model.collision_links) - set(links))
    if missing:
        diags.append(
            Diagnostic(
                "warning",
                "link-no-shapes",
                f"links with collision elements but no usable geometry: {', '.join(missing)}",
            )
        )
    adjacent = adjacent_pairs(model)
    engine, pairs = engine_for_links(model, shapes, make_backend(opts.backend))
    kin = engine.kin
    P = len(pairs)
    reason: list[str | None] = [("Adjacent" if p in adjacent else None) for p in pairs]
    collisions = np.zeros(P, np.int64)
    checked = np.zeros(P, np.int64)
    min_bound = np.full(P, np.inf)
    witness: list[np.ndarray | None] = [None] * P
    seen = np.zeros(P, bool)
    bounds = model.bounds

    # Default: MoveIt's default state
    q0 = model.default_configuration()
    cand = np.array([i for i in range(P) if reason[i] is None], dtype=np.int64)
    if len(cand):
        hits, _ = engine.evaluate(q0[None, :], cand)
        for i in cand[hits[0]]:
            reason[i] = "Default"
            witness[i] = q0.copy()

    n_chunks = (opts.samples + CHUNK - 1) // CHUNK
    ctx = SamplingContext(engine, np.asarray(bounds, dtype=np.float64), int(opts.seed))
    # refuse before memory runs out (remote executors' workers use their own machines' memory)
    local_jobs = max(1, min(int(getattr(executor, "jobs", 1) or 1), max(n_chunks, 1)))
    check_pair_budget(
        P, max(min(opts.samples, CHUNK), ALWAYS_BATCH), local_jobs, n_dof=kin.n_dof, n_links=len(kin.link_names)
    )
    total = opts.samples + ALWAYS_BATCH
    done = 0
    always_samples = 0
    cap = Engine.AXES_PER_PAIR

    def run_round(session, rnd: RoundData, chunks: list[tuple[int, int, int, int]]) -> Tally:
        """Every chunk of the round, grouped into tasks, folded in chunk order as results stream in."""
        nonlocal done
        per_worker = getattr(session, "tasks_per_worker", TASKS_PER_WORKER)
        groups = chunk_groups(range(len(chunks)), per_worker * session.workers)
        tasks = [tuple(chunks[i] for i in g) for g in groups]
        work = [sum(c[3] - c[2] for c in t) / CHUNK for t in tasks]  # a remote session runs small rounds here
        acc = None
        for t in session.map(run_chunks, tasks, rnd, work=work):
            acc = t if acc is None else acc.fold(t, cap)
            if rnd.phase == PHASE_MAIN:
                done += t.samples
                if on_progress:
                    on_progress(done, total)
        assert acc is not None
        return acc

    try:
        with executor.session(ctx, max_tasks=max(n_chunks, 1)) as session:
            # Always: batches of 200 until one adds no new Always pair
            limit = opts.always_limit
            batch = 0
            edges = np.linspace(0, ALWAYS_BATCH, ALWAYS_SLICES + 1).astype(int).tolist()
            while True:
                active = np.array([i for i in range(P) if reason[i] is None], dtype=np.int64)
                if len(active) == 0:
                    break
                chunks = [(batch, ALWAYS_BATCH, edges[k], edges[k + 1]) for k in range(ALWAYS_SLICES)]
                rnd = RoundData(PHASE_ALWAYS, active, {}, -1, False)
                st = run_round(session, rnd, chunks)
                always_samples += ALWAYS_BATCH
                _accumulate(active, st, collisions, checked, min_bound, witness, seen)
                new = active[st.collisions > limit]
                for i in new:
                    reason[i] = "Always"
                batch += 1
                done += ALWAYS_BATCH
                if on_progress:
                    on_progress(min(done, total), max(total, done))
                if len(new) == 0:
                    break
            total = opts.samples + always_samples
            # Never: main samples, chunked; active set and axis cache fixed per round
            axes: dict = {}
            for rnd_range in _rounds(n_chunks):
                active = np.array([i for i in range(P) if reason[i] is None and not seen[i]], dtype=np.int64)
                if len(active) == 0:
                    break
                live = set(engine.shape_pairs_of(active).tolist())
                axes = {g: v for g, v in axes.items() if g in live}
                chunks = []
                for c in rnd_range:
                    lo = c * CHUNK
                    n = min(lo + CHUNK, opts.samples) - lo
                    chunks.append((c, n, 0, n))
                st = run_round(session, RoundData(PHASE_MAIN, active, axes, rnd_range.start, True), chunks)
                _accumulate(active, st, collisions, checked, min_bound, witness, seen)
                axes = merge_axis_tables(axes, st.axes, cap)
    finally:
        forget(ctx)
    if on_progress:
        on_progress(total, total)

    out: list[PairResult] = []
    joint_names = tuple(model.active_joint_names)
    for i, (a, b) in enumerate(pairs):
        r = reason[i]
        if r is None and not seen[i]:
            r = "Never"
        w = witness[i]
        out.append(
            PairResult(
                link1=a,
                link2=b,
                reason=r,
                collisions=int(collisions[i]),
                samples=int(checked[i]),
                p_upper_95=float(f"{p_upper_95(int(checked[i])):.6g}") if r == "Never" else None,
                min_distance=(round(float(min_bound[i]), 6) if r == "Never" and np.isfinite(min_bound[i]) else None),
                witness=Witness(joint_names, w) if w is not None else None,
            )
        )
    if opts.samples < 1000:
        diags.append(
            Diagnostic(
                "warning",
                "few-samples",
                f"only {opts.samples} main samples: a Never pair is only known to collide in less than "
                f"{p_upper_95(opts.samples + always_samples):.1%} of configurations (95 % confidence); "
                "use 10,000-100,000 samples for a configuration you ship",
            )
        )
    return CollisionMatrix(
        robot=model.name,
        links=links,
        pairs=tuple(out),
        samples=int(opts.samples),
        always_samples=always_samples,
        seed=int(opts.seed),
        geometry=opts.geometry,
        backend=opts.backend,
        min_collision_fraction=float(opts.min_collision_fraction),
        contact_tolerance=CONTACT_TOLERANCE,
        elapsed_s=time.perf_counter() - t0,
        diagnostics=tuple(diags),
    )


def _accumulate(
    active: np.ndarray,
    st: Tally,
    collisions: np.ndarray,
    checked: np.ndarray,
    min_bound: np.ndarray,
    witness: list,
    seen: np.ndarray,
) -> None:
    """Fold one round's tally into the per-pair totals (rounds arrive in sample order)."""
    collisions[active] += st.collisions
    checked[active] += st.samples
    np.minimum.at(min_bound, active, st.min_bound)
    for k, row in zip(st.hit.tolist(), st.rows):
        i = active[k]
        if witness[i] is None:
            witness[i] = np.array(row)
    seen[active[st.collisions > 0]] = True
