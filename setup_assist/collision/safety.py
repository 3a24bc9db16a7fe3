"""Each disabling decision on the geometry that makes it safe (a post-pass over the sampling).

The sampling (:mod:`.matrix`) classifies every pair on one geometry. A disabled pair is only
safe when its reason holds on the geometry MoveIt checks at run time (the URDF's meshes and
primitives), so this pass re-decides:

* **Never** must hold on an *outer bound* of that geometry (hulls, or convex pieces that cover
  the meshes): a pair whose outer bounds never touch cannot collide. Every Never candidate is
  also *falsified*: the targeted search (:mod:`setup_assist.collision.search`) looks for
  a collision on the outer bound; a pair it finds colliding stays enabled, with its witness.
* **Default** and **Always** must hold on the *mesh* geometry itself: an over-approximation
  (a hull bridging a concave link) overlapping in the default state, or in most samples, must
  never disable a pair. Hull Default / Always pairs are re-checked on the meshes (the same
  default state, the same Always batches); pairs the meshes do not confirm stay enabled.
* **Default pairs that also collide elsewhere** are measured: the fraction of uniform samples
  in which the pair collides on the meshes (the collisions a Default entry hides). The policy
  (:data:`DEFAULT_HIDE_BAND`) keeps such pairs enabled; see docs/collisions.md.

Everything is seeded (its own sampling phase), so results do not depend on ``jobs``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from setup_assist.collision.sampling import PHASE_ALWAYS, sample_batch
from setup_assist.collision.search import LazyChecker, falsify_pairs, make_checker
from setup_assist.collision.shapes import CollisionSetupError
from setup_assist.errors import Diagnostic
from setup_assist.executors import default_jobs

#: Restarts without improvement after which the falsification leaves a far-apart pair (see
#: :func:`~setup_assist.collision.search.minimize.minimize_signed_distance`).
FALSIFY_PATIENCE = 4
#: Sampling phase of the mesh collision rates (0 and 1 are the matrix's, 7 and 8 the audit's).
PHASE_RATES = 3
#: Samples per chunk of :func:`mesh_collision_rates`, and the cap per pair.
RATE_CHUNK = 500
RATE_MAX_SAMPLES = 4000
#: Pairs colliding in some but fewer than :data:`OVERLAP` of the samples get at least this many
#: (their rate is quoted to the user: about +-1 % at 5 %).
RATE_MIN_PARTIAL = 2000
#: Colliding in at least this share of samples: the meshes overlap by construction.
OVERLAP = 0.5
#: Default pairs colliding on the meshes in a fraction of uniform samples in ``[lo, hi)`` stay
#: enabled (``--default-hide-limit`` sets ``lo``; ``hi`` is fixed): see docs/collisions.md.
DEFAULT_HIDE_BAND = (0.01, OVERLAP)


@dataclass(frozen=True, slots=True)
class Rate:
    """Collisions of a pair in uniform samples on the meshes.

    Attributes:
        collisions: Samples in collision.
        samples: Samples checked (sequential: stops once the 95 % interval is on one side of
            both thresholds, or at :data:`RATE_MAX_SAMPLES`).
    """

    collisions: int
    samples: int

    @property
    def fraction(self) -> float:
        return self.collisions / self.samples if self.samples else 0.0


#: Never candidates above which the targeted search is refused up front. Real robots have at
#: most a few thousand (tiago, the largest of example-robot-data: 1,062); a search costs about
#: 5-60 ms of CPU per candidate, so 20,000 is minutes already, and a generated 500-link chain
#: (85,000 candidates) would take most of an hour: a hostile input must not do that silently.
MAX_FALSIFY_CANDIDATES = 20_000


def check_falsify_budget(n_candidates: int, limit: int | None = None) -> None:
    """Refuse a falsification of more than :data:`MAX_FALSIFY_CANDIDATES` Never candidates.

    Raises:
        CollisionSetupError: with the count and the ways out.
    """
    lim = MAX_FALSIFY_CANDIDATES if limit is None else int(limit)
    if n_candidates > lim:
        raise CollisionSetupError(
            f"{n_candidates:,} Never candidates: the targeted search of each (on by default) would take about "
            f"{n_candidates * 0.005 / 60:.0f}-{n_candidates * 0.06 / 60:.0f} CPU-minutes (5-60 ms per pair); "
            f"refusing above {lim:,}. Use --no-falsify for MoveIt's plain sampling (then audit the pairs that "
            "matter), or give fewer links collision geometry"
        )


def _interval(k: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion ``k / n`` (pure Python: no scipy.stats import)."""
    z = 1.959963984540054
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def mesh_collision_rates(
    model: Any,
    pairs: list[tuple[str, str]],
    *,
    backend: str = "coal",
    seed: int = 0,
    thresholds: tuple[float, ...] = DEFAULT_HIDE_BAND,
    max_samples: int = RATE_MAX_SAMPLES,
    checker: Any = None,
) -> dict[tuple[str, str], Rate]:
    """How often each pair collides on the meshes in uniform samples (``(seed, phase 3, chunk)``).

    A pair is sampled in chunks of :data:`RATE_CHUNK` until the Clopper-Pearson 95 % interval of
    its rate contains none of ``thresholds`` (so the decision against them is settled), or
    ``max_samples``. Chunk ``c`` always holds the same samples: the result depends on the seed only.
    """
    if not pairs:
        return {}
    chk = checker or make_checker(model, "mesh", backend, list(pairs))
    col = {tuple(p): i for i, p in enumerate(chk.pairs)}
    hits = dict.fromkeys(pairs, 0)
    done = dict.fromkeys(pairs, 0)
    active = list(pairs)
    c = 0
    while active and c * RATE_CHUNK < max_samples:
        n = min(RATE_CHUNK, max_samples - c * RATE_CHUNK)
        q = sample_batch(model.bounds, n, seed, PHASE_RATES, c)
        h = chk.collide(q, only=[col[p] for p in active])  # only the pairs still undecided
        still = []
        for j, p in enumerate(active):
            hits[p] += int(h[:, j].sum())
            done[p] += n
            lo, hi = _interval(hits[p], done[p])
            partial = 0 < hits[p] < OVERLAP * done[p] and done[p] < RATE_MIN_PARTIAL  # a rate worth quoting
            if partial or any(lo <= t <= hi for t in thresholds):
                still.append(p)
        active = still
        c += 1
    return {p: Rate(hits[p], done[p]) for p in pairs}


def refine_matrix(
    model: Any,
    cm: Any,
    opts: Any,
    on_stage: Callable[[str, int, int], None] | None = None,
) -> Any:
    """The matrix with Default / Always decided on the meshes and Never falsified (see module doc).

    Args:
        model: The robot.
        cm: The sampled :class:`~setup_assist.collision.matrix.CollisionMatrix`.
        opts: Its :class:`~setup_assist.collision.matrix.CollisionOptions`.
        on_stage: ``callback(stage, done, total)`` for progress (``falsify``).
    """
    import time

    t0 = time.perf_counter()
    pairs = {(p.link1, p.link2): p for p in cm.pairs}
    decide = opts.decision_geometry or cm.geometry
    diags = list(cm.diagnostics)
    names = model.active_joint_names
    q0 = model.default_configuration()

    def wit(q) -> tuple[tuple[str, float], ...]:
        return tuple((j, float(v)) for j, v in zip(names, q))

    # one checker on the meshes for every question below, built only if one is asked
    cand = sorted(k for k, p in pairs.items() if p.reason in ("Default", "Always"))
    never = sorted(k for k, p in pairs.items() if p.reason == "Never")
    universe = sorted(set(cand) | set(never))
    mesh: Any = LazyChecker(lambda: make_checker(model, "mesh", opts.backend, universe))
    # ---- Default and Always on the decision geometry (the meshes) --------------------------
    if decide != cm.geometry:
        if cand:
            chk = (
                mesh
                if decide == "mesh"
                else LazyChecker(lambda: make_checker(model, decide, opts.backend, universe, opts.decomposition))
            )
            col = {p: i for i, p in enumerate(universe)}
            d0 = dict(zip(cand, chk.collide(q0[None, :], only=[col[k] for k in cand])[0]))
            always = [k for k in cand if pairs[k].reason == "Always"]
            counts = {k: [] for k in always}
            if always:
                for b in range(cm.always_samples // 200):
                    h = chk.collide(
                        sample_batch(model.bounds, 200, cm.seed, PHASE_ALWAYS, b), only=[col[k] for k in always]
                    )
                    for j, k in enumerate(always):
                        counts[k].append(int(h[:, j].sum()))
            for k in cand:
                p = pairs[k]
                if p.reason == "Default" and not d0[k]:
                    pairs[k] = replace(p, reason=None, note="hull_default_only", decided_on=decide)
                elif p.reason == "Default":
                    pairs[k] = replace(p, decided_on=decide)
                elif p.reason == "Always":
                    best = max(counts[k]) if counts[k] else 0
                    if best > opts.always_limit:
                        pairs[k] = replace(p, decided_on=decide, mesh_collisions=best, mesh_samples=200)
                    else:
                        pairs[k] = replace(
                            p,
                            reason=None,
                            note="hull_always_only",
                            decided_on=decide,
                            mesh_collisions=best,
                            mesh_samples=200,
                        )
    # ---- Default pairs that collide elsewhere ------------------------------------------------
    defaults = sorted(k for k, p in pairs.items() if p.reason == "Default")
    limit = opts.default_hide_limit
    if defaults and limit is not None:
        band = (float(limit), DEFAULT_HIDE_BAND[1])
        rates = mesh_collision_rates(
            model,
            defaults,
            backend=opts.backend,
            seed=cm.seed,
            thresholds=band if band[0] < band[1] else (band[1],),
            checker=mesh,
        )
        kept = []
        for k in defaults:
            r = rates[k]
            p = replace(pairs[k], mesh_collisions=r.collisions, mesh_samples=r.samples)
            if band[0] <= r.fraction < band[1] and r.collisions > 0:
                p = replace(p, reason=None, note="default_hides_collisions")
                kept.append(f"{k[0]}/{k[1]} ({r.fraction:.1%})")
            pairs[k] = p
        if kept:
            diags.append(
                Diagnostic(
                    "info",
                    "default-kept-enabled",
                    f"{len(kept)} pair(s) in collision in the default state also collide elsewhere; disabling them "
                    f"would hide collisions in that share of configurations, so they stay enabled: {', '.join(kept)} "
                    "(--default-hide-limit 1 disables them as MoveIt's assistant does)",
                )
            )
    # ---- falsify Never ----------------------------------------------------------------------
    n_eval = 0
    if never and opts.falsify:
        check_falsify_budget(len(never))

        jobs = int(opts.jobs) if opts.jobs else default_jobs()
        prog = (lambda d, t: on_stage("falsify", d, t)) if on_stage else None
        res = falsify_pairs(
            model,
            never,
            geometry=cm.geometry,
            backend=opts.backend,
            decomposition=opts.decomposition,
            seed=cm.seed,
            restarts=opts.falsify_restarts,
            patience=FALSIFY_PATIENCE,
            jobs=jobs,
            on_progress=prog,
            universe=universe,
            mesh_checker=mesh,
            executor=opts.executor,
        )
        refuted = []
        for k, f in zip(never, res):
            p = pairs[k]
            n_eval += f.evaluations
            if f.collides:
                pairs[k] = replace(
                    p,
                    reason=None,
                    p_upper_95=None,
                    note="falsified",
                    witness=wit(f.witness),
                    witness_geometry=f.witness_geometry,
                    depth=None if f.depth is None else round(float(f.depth), 9),
                    falsify_evaluations=f.evaluations,
                    elements=(f.element1, f.element2) if f.element1 else None,
                )
                d = "" if f.depth is None else f", {f.depth * 1000:.2f} mm deep on {f.witness_geometry}"
                refuted.append(f"{k[0]}/{k[1]} ({f.element1} x {f.element2}{d})")
            else:
                closest = [x for x in (p.min_distance, f.closest_distance) if x is not None]
                pairs[k] = replace(
                    p,
                    falsify_evaluations=f.evaluations,
                    closest_distance=round(float(min(closest)), 6) if closest else None,
                )
        if refuted:
            diags.append(
                Diagnostic(
                    "warning",
                    "never-falsified",
                    f"{len(refuted)} pair(s) never seen colliding in the samples collide after all (found by the "
                    f"targeted search) and stay enabled: {', '.join(refuted)}",
                )
            )
    out = tuple(pairs[(p.link1, p.link2)] for p in cm.pairs)
    return replace(
        cm,
        pairs=out,
        diagnostics=tuple(diags),
        decision_geometry=decide,
        falsify=bool(opts.falsify),
        falsify_restarts=int(opts.falsify_restarts) if opts.falsify else 0,
        falsify_evaluations=n_eval,
        default_hide_limit=limit,
        elapsed_s=cm.elapsed_s + (time.perf_counter() - t0),
        refine_s=time.perf_counter() - t0,
    )
