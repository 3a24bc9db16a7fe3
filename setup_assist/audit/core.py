"""``audit_srdf``: re-check every ``disable_collisions`` entry of an SRDF against the URDF.

Pipeline (each step reuses the collision stage; there is no second collision engine):

1. **Structure**: entries naming missing links, links without collision geometry, a link
   paired with itself, or a pair listed before are flagged (``missing_link``, ``no_geometry``,
   ``duplicate``) and not examined further.
2. **Stage 1, uniform sampling**: :func:`setup_assist.collision.compute_collision_matrix`
   classifies every pair now (Adjacent / Default / Always / Never / colliding sometimes) on the
   search geometry, with one colliding sample per pair seen colliding. All audited pairs share
   these samples. The default state is also checked on the mesh geometry (MoveIt's Default).
3. **Stage 2, targeted search** for the searched entries (see :mod:`.judge`) that stage 1
   never saw colliding: the collision layer's search (:mod:`setup_assist.collision.search`,
   shared with the matrix's falsification of Never) minimises the pair's signed distance over
   only the joints on the kinematic path between the two links, with random restarts, within
   joint bounds. One generator per pair, derived from the seed and the pair's names, so
   results do not depend on ``jobs``.
4. **Verification on the mesh geometry** (the URDF's collision geometry, what MoveIt checks),
   done by the same search: every witness is re-checked there; a witness that only collides on
   hulls starts a short search on the mesh geometry from it; if that finds nothing the entry is
   ``hull_only``. Closest approaches below the margin are re-measured there too.
5. **Verdicts** (:func:`.judge.judge`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from setup_assist.audit.judge import PairFacts, effective_reason, judge, justification, needs_search
from setup_assist.audit.types import AuditOptions, AuditReport, EntryAudit
from setup_assist.collision import CollisionOptions, adjacent_pairs, compute_collision_matrix
from setup_assist.collision.safety import mesh_collision_rates
from setup_assist.collision.sampling import sample_batch
from setup_assist.collision.search import PairSearcher, SearchOptions, Task, make_checker, pair_rng, run_searches
from setup_assist.errors import Diagnostic
from setup_assist.executors import default_jobs
from setup_assist.model import RobotModel
from setup_assist.srdf import Srdf

log = logging.getLogger(__name__)

ProgressCallback = Callable[[int, int], None]

__all__ = ["audit_srdf", "pair_rng"]

#: ``phase`` of the stage-1b mesh samples (the collision stage uses 0 and 1).
_MESH_PHASE = 8
_MESH_CHUNK = 2000


def _mesh_sampling(
    model: RobotModel, pairs: list[tuple[str, str]], opts: AuditOptions
) -> dict[tuple[str, str], tuple[int, int, tuple[float, ...] | None]]:
    """Uniform samples on the mesh geometry for pairs that collided only on the search geometry.

    Each pair is sampled until its first mesh collision or ``max(opts.samples, 200)`` samples;
    chunk ``c`` always holds the same samples (``(seed, phase 8, c)``), so the result does not
    depend on anything else.

    Returns:
        ``{pair: (collisions, samples, first colliding configuration or None)}``.
    """
    n_total = max(int(opts.samples), 200)
    chk = make_checker(model, "mesh", opts.backend, pairs)
    out: dict[tuple[str, str], tuple[int, int, tuple[float, ...] | None]] = {}
    active = list(range(len(pairs)))
    done, c = 0, 0
    while active and done < n_total:
        n = min(_MESH_CHUNK, n_total - done)
        q = sample_batch(model.bounds, n, opts.seed, _MESH_PHASE, c)
        hits = chk.collide(q)
        still = []
        for k in active:
            col = hits[:, k]
            if col.any():
                out[pairs[k]] = (int(col.sum()), done + n, tuple(float(v) for v in q[int(np.argmax(col))]))
            else:
                still.append(k)
        active = still
        done += n
        c += 1
    for k in active:
        out[pairs[k]] = (0, done, None)
    return out


def search_options(opts: AuditOptions) -> SearchOptions:
    """The targeted search's share of the audit's options."""
    return SearchOptions(
        seed=opts.seed,
        backend=opts.backend,
        restarts=opts.restarts,
        max_iter=opts.max_iter,
        patience=opts.patience,
        min_depth=opts.min_depth,
        margin=opts.margin,
        decomposition=opts.decomposition,
        max_evaluations=opts.max_evaluations,
    )


def _structural(model: RobotModel, srdf: Srdf, geo_links: set[str]) -> list[EntryAudit | None]:
    """Verdicts that need only the model; None for entries to examine further."""
    out: list[EntryAudit | None] = []
    seen: dict[tuple[str, str], int | None] = {}
    for d in srdf.disabled:
        base = dict(link1=d.link1, link2=d.link2, reason=d.reason, line=d.line, current_reason="")
        missing = [x for x in (d.link1, d.link2) if not model.has_link(x)]
        if missing:
            out.append(
                EntryAudit(
                    verdict="missing_link",
                    message=f"no link {' or '.join(repr(x) for x in missing)} in the URDF",
                    **base,
                )
            )
            continue
        if d.link1 == d.link2:
            out.append(EntryAudit(verdict="duplicate", message="pairs a link with itself", **base))
            continue
        bare = [x for x in (d.link1, d.link2) if x not in geo_links]
        if bare:
            out.append(
                EntryAudit(
                    verdict="no_geometry",
                    message=f"{' and '.join(repr(x) for x in bare)} {'has' if len(bare) == 1 else 'have'} no collision geometry: the entry does nothing",
                    **base,
                )
            )
            continue
        if d.key in seen:
            where = f" (line {seen[d.key]})" if seen[d.key] else ""
            out.append(EntryAudit(verdict="duplicate", message=f"the pair is already listed{where}", **base))
            continue
        seen[d.key] = d.line
        out.append(None)
    return out


def audit_srdf(
    model: RobotModel,
    srdf: Srdf,
    options: AuditOptions | None = None,
    on_progress: ProgressCallback | None = None,
) -> AuditReport:
    """Judge every ``disable_collisions`` entry of ``srdf`` against ``model``.

    Args:
        model: The robot (meshes loaded).
        srdf: The parsed SRDF (:func:`setup_assist.srdf.parse_srdf`).
        options: Samples, seed, geometry, margin, budget, jobs, ...
        on_progress: ``callback(done, total)``: first over the uniform samples, then over the
            pairs of the targeted search.

    Returns:
        One :class:`EntryAudit` per entry, in file order.
    """
    opts = options or AuditOptions()
    t0 = time.perf_counter()
    timing: dict[str, float] = {}
    diags: list[Diagnostic] = []
    if srdf.robot_name != model.name:
        diags.append(
            Diagnostic(
                "warning",
                "srdf-robot-name",
                f"the SRDF is for robot '{srdf.robot_name}', the URDF is '{model.name}'",
                srdf.path,
                None,
            )
        )
    struct = _structural(model, srdf, set(model.collision_links))
    todo = [i for i, v in enumerate(struct) if v is None]
    if not todo:
        timing["total"] = time.perf_counter() - t0
        return AuditReport(model.name, srdf.path, srdf.robot_name, tuple(struct), opts, 0, tuple(diags), timing)  # type: ignore[arg-type]

    # ---- stage 1: the ACM stage over every pair --------------------------------------------
    matrix = compute_collision_matrix(
        model,
        CollisionOptions(
            samples=opts.samples,
            seed=opts.seed,
            min_collision_fraction=opts.min_collision_fraction,
            geometry=opts.geometry,
            backend=opts.backend,
            jobs=opts.jobs,
            decomposition=opts.decomposition,
            falsify=False,  # stage 2 below is that search
            default_hide_limit=None,  # measured below for the entries that need it
            executor=opts.executor,
        ),
        on_progress=on_progress,
    )
    timing["sampling"] = matrix.elapsed_s
    diags.extend(matrix.diagnostics)
    usable = set(matrix.links)
    entries = list(srdf.disabled)
    for i in list(todo):
        d = entries[i]
        bare = [x for x in (d.link1, d.link2) if x not in usable]
        if bare:
            struct[i] = EntryAudit(
                link1=d.link1,
                link2=d.link2,
                reason=d.reason,
                line=d.line,
                verdict="no_geometry",
                current_reason="",
                message=f"{' and '.join(repr(x) for x in bare)}: collision geometry could not be used (see diagnostics)",
            )
            todo.remove(i)
    keys = sorted({entries[i].key for i in todo})
    pos = {k: i for i, k in enumerate(keys)}  # list.index per key is quadratic (96k keys on a 500-link chain)
    adjacent = adjacent_pairs(model)
    acm = {k: matrix.pair(*k) for k in keys}

    # ---- default state on the mesh geometry, and which pairs to search ----------------------
    t1 = time.perf_counter()
    mesh = make_checker(model, "mesh", opts.backend, keys)
    search = (
        mesh if opts.geometry == "mesh" else make_checker(model, opts.geometry, opts.backend, keys, opts.decomposition)
    )
    timing["setup"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    q0 = model.default_configuration()
    default_hits = mesh.collide(q0[None, :])[0] if keys else np.zeros(0, bool)
    pre: dict[tuple[str, str], PairFacts] = {}
    for k, key in enumerate(keys):
        pr = acm[key]
        pre[key] = PairFacts(
            adjacent=key in adjacent,
            default_collides=bool(default_hits[k]),
            acm_reason=pr.reason,
            collisions=pr.collisions,
            samples=pr.samples,
        )
    # the collisions a Default / Always / User entry hides: uniform samples on the meshes
    rate_keys = sorted(
        {
            entries[i].key
            for i in todo
            if not pre[entries[i].key].adjacent
            and (
                effective_reason(entries[i].reason) in ("Default", "Always", "User")
                or (entries[i].reason is None and justification(None, pre[entries[i].key]) in ("Default", "Always"))
            )
        }
    )
    rates = mesh_collision_rates(
        model, rate_keys, backend=opts.backend, seed=opts.seed, thresholds=(0.001, 0.01, 0.5), checker=mesh
    )
    for key, rt in rates.items():
        pre[key] = replace(pre[key], hidden=(rt.collisions, rt.samples))
    timing["rates"] = time.perf_counter() - t1
    to_search = sorted(
        {
            entries[i].key
            for i in todo
            if needs_search(entries[i].reason, pre[entries[i].key], check_user=opts.check_user)
        }
    )
    stage1: dict[tuple[str, str], tuple[tuple[float, ...], str]] = {}
    for key in to_search:
        pr = acm[key]
        if pr.witness is not None:
            stage1[key] = (tuple(v for _, v in pr.witness), "default_state" if pr.reason == "Default" else "sampling")
    # stage 1b: pairs seen colliding only on the search geometry get uniform samples on the meshes
    mesh_stats = {}
    if search is not mesh and stage1:
        wkeys = sorted(stage1)
        W = np.array([stage1[k][0] for k in wkeys])
        # each witness against its own pair only (the full answer is witnesses x pairs: 9 GB on
        # a 500-link chain, for its diagonal)
        ok = [bool(mesh.collide(W[i][None, :], only=[pos[k]])[0, 0]) for i, k in enumerate(wkeys)]
        unverified = [k for k, good in zip(wkeys, ok) if not good]
        if unverified:
            mesh_stats = _mesh_sampling(model, unverified, opts)
            for k, (_, _, first) in mesh_stats.items():
                if first is not None:
                    stage1[k] = (first, "sampling")
    tasks = [Task(pos[key], key[0], key[1], *(stage1[key] if key in stage1 else (None, None))) for key in to_search]

    # ---- stages 2-4 ---------------------------------------------------------------------------
    jobs = min(int(opts.jobs) if opts.jobs else default_jobs(), max(1, len(tasks)))
    searcher = PairSearcher(model, keys, search, mesh, search_options(opts), opts.geometry)
    n_targeted = sum(1 for t in tasks if t.stage1_witness is None)
    deadline = per_pair = None
    if opts.budget_s is not None:
        deadline = time.monotonic() + opts.budget_s
        per_pair = max(4.0 * opts.budget_s * jobs / max(1, n_targeted), 0.5)
    outcomes = dict(
        zip(
            to_search,
            run_searches(
                searcher,
                tasks,
                jobs=jobs,
                on_progress=on_progress,
                deadline=deadline,
                per_pair_s=per_pair,
                executor=opts.executor,
            ),
        )
    )
    timing["search"] = time.perf_counter() - t1

    names = model.active_joint_names

    def as_dict(q: tuple[float, ...] | None) -> dict[str, float] | None:
        return None if q is None else {n: float(v) for n, v in zip(names, q)}

    results: list[EntryAudit | None] = list(struct)
    for i in todo:
        d = entries[i]
        facts = pre[d.key]
        o = outcomes.get(d.key)
        if o is not None:
            col, ns = (
                (mesh_stats[d.key][0], mesh_stats[d.key][1])
                if d.key in mesh_stats
                else (facts.collisions, facts.samples)
            )
            facts = PairFacts(
                adjacent=facts.adjacent,
                default_collides=facts.default_collides,
                acm_reason=facts.acm_reason,
                collisions=col,
                samples=ns,
                witness=as_dict(o.witness),
                contact=o.contact,
                found_by=o.found_by,
                hull_witness=as_dict(o.hull_witness),
                hull_contact=o.hull_contact,
                # inf when the time budget ran out before the first evaluation: nothing measured
                min_distance=o.min_distance if o.min_distance is not None and np.isfinite(o.min_distance) else None,
                closest=as_dict(o.closest) if o.min_distance is not None and np.isfinite(o.min_distance) else None,
                searched=True,
                search_evaluations=o.evaluations,
                budget_exhausted=o.exhausted,
                hidden=facts.hidden,
            )
        results[i] = judge(d.link1, d.link2, d.reason, d.line, facts, margin=opts.margin, check_user=opts.check_user)
    if any(r is not None and r.budget_exhausted for r in results):
        diags.append(
            Diagnostic(
                "warning",
                "audit-budget",
                (
                    f"the time budget ({opts.budget_s} s) cut the targeted search short for some pairs; raise --budget-s "
                    "for a complete (and reproducible) search"
                )
                if opts.max_evaluations is None
                else (
                    f"the time budget ({opts.budget_s} s) or the evaluation cap ({opts.max_evaluations} per pair) "
                    "cut the targeted search short for some pairs; raise --budget-s (the time cap is what makes "
                    "runs differ) or --max-evaluations for a complete search"
                ),
            )
        )
    timing["total"] = time.perf_counter() - t0
    log.info("audit: %d entries, %d searched, %.2f s", len(entries), len(tasks), timing["total"])
    return AuditReport(
        robot=model.name,
        srdf_path=srdf.path,
        srdf_robot=srdf.robot_name,
        entries=tuple(r for r in results if r is not None),
        options=opts,
        uniform_samples=matrix.samples + matrix.always_samples,
        diagnostics=tuple(diags),
        timing=timing,
    )
