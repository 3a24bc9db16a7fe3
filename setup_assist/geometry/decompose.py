"""Convex decomposition of a robot's collision meshes (CoACD), cached and parallel.

Entry point: :func:`decompose_robot`. For every mesh collision element it either keeps the
mesh's convex hull (already convex within ``convex_tolerance``, or flat) or runs CoACD in a
killable worker process (time budget → recorded fallback to the hull), then measures the
result against the original (:class:`ElementReport`). Identical meshes (same content and
scale) are decomposed once. Results are cached on disk by content + options + CoACD version.
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
from collections.abc import Callable
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.geometry.cache import CACHE_FORMAT, DecompositionCache, default_cache_dir
from setup_assist.geometry.decompose_types import DecomposeOptions, DecompositionResult, ElementReport
from setup_assist.geometry.errors import DecompositionError
from setup_assist.geometry.hull import ConvexPiece
from setup_assist.geometry.job import MeshJob, MeshOutcome
from setup_assist.geometry.meshops import UnusableMeshError, check_usable
from setup_assist.model.types import CollisionElement, RobotModel, frozen_array

log = logging.getLogger(__name__)

__all__ = ["ALGORITHM_VERSION", "DecomposeOptions", "DecompositionResult", "ElementReport", "decompose_robot"]

ProgressCallback = Callable[[int, int], None]

#: Version of the decomposition procedure (part of the cache key).
ALGORITHM_VERSION = 2


@lru_cache(maxsize=1)
def coacd_version() -> str:
    """Installed ``coacd`` version (part of the cache key)."""
    from importlib import metadata

    try:
        return metadata.version("coacd")
    except metadata.PackageNotFoundError:  # pragma: no cover - coacd is a hard dependency
        return "unknown"


def mesh_elements(model: RobotModel) -> tuple[CollisionElement, ...]:
    """Every mesh collision element of ``model``, in model order."""
    return tuple(c for ln in model.links for c in ln.collisions if c.kind == "mesh")


def element_key(element: CollisionElement, options: DecomposeOptions) -> str:
    """Cache key of an element: hash of its mesh arrays, file hash, scale, options, CoACD version."""
    mesh = element.mesh
    assert mesh is not None
    h = hashlib.sha256()
    for a in (np.ascontiguousarray(mesh.vertices, dtype=np.float64), np.ascontiguousarray(mesh.faces, dtype=np.int64)):
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    spec = {
        "format": CACHE_FORMAT,
        "algorithm": ALGORITHM_VERSION,
        "coacd": coacd_version(),
        "mesh_arrays": h.hexdigest(),
        "mesh_sha256": mesh.sha256,
        "scale": [float(s) for s in element.scale],
        "options": options.result_fields(),
    }
    from setup_assist.fileio import dumps_json

    return hashlib.sha256(dumps_json(spec).encode("utf-8")).hexdigest()


def _frozen(outcome: MeshOutcome) -> MeshOutcome:
    """The outcome with read-only piece arrays (they arrive writeable from the worker's pickle)."""
    pieces = tuple(ConvexPiece(frozen_array(p.vertices), frozen_array(p.faces, np.int64)) for p in outcome.pieces)
    return replace(outcome, pieces=pieces)


def _cacheable(outcome: MeshOutcome) -> bool:
    # crashes and CoACD errors may be transient (out of memory): retry them next time
    return outcome.fallback_kind != "coacd-error"


def _cache_valid(outcome: MeshOutcome, options: DecomposeOptions) -> bool:
    if outcome.fallback_kind != "timeout":
        return True
    # a timed-out entry stands only while the budget is no larger than the one that ran out
    return (
        options.time_budget_s is not None and outcome.budget_s is not None and options.time_budget_s <= outcome.budget_s
    )


def _diagnostics(element: CollisionElement, outcome: MeshOutcome) -> tuple[Diagnostic, ...]:
    path = element.source.path if element.source else None
    line = element.source.line if element.source else None
    name = Path(element.mesh_path or "").name
    out = [Diagnostic(sev, code, f"{element.label} ({name}): {msg}", path, line) for sev, code, msg in outcome.notes]  # type: ignore[arg-type]
    codes = {
        "timeout": "decompose-timeout",
        "coacd-error": "decompose-failed",
        "no-pieces": "decompose-no-pieces",
        "uncovered": "decompose-uncovered",
    }
    if outcome.fallback_kind in codes:
        out.append(
            Diagnostic(
                "warning",
                codes[outcome.fallback_kind],
                f"{element.label} ({name}): {outcome.fallback}; its single convex hull is used instead",
                path,
                line,
            )
        )
    return tuple(out)


def _report(
    element: CollisionElement, outcome: MeshOutcome, key: str, *, time_s: float, cache_hit: bool, same_as: str | None
) -> ElementReport:
    f = outcome.fidelity
    nv = [len(p.vertices) for p in outcome.pieces]
    return ElementReport(
        link=element.link,
        index=element.index,
        mesh_path=str(element.mesh_path),
        scale=tuple(float(s) for s in element.scale),  # type: ignore[arg-type]
        method=outcome.method,
        fallback=outcome.fallback,
        fallback_kind=outcome.fallback_kind,
        pieces=len(outcome.pieces),
        vertices=int(sum(nv)),
        max_piece_vertices=int(max(nv)),
        faces=outcome.faces,
        faces_decomposed=outcome.faces_decomposed,
        watertight=outcome.watertight,
        original_volume=f.original_volume,
        hull_volume=f.hull_volume,
        union_volume=f.union_volume,
        outward_max=f.outward_max,
        outward_mean=f.outward_mean,
        hull_outward_max=f.hull_outward_max,
        uncovered_max=f.uncovered_max,
        time_s=float(time_s),
        coacd_s=float(outcome.coacd_s),
        cache_hit=cache_hit,
        same_as=same_as,
        key=key,
        mesh_sha256=element.mesh.sha256 if element.mesh else "",
        diagnostics=_diagnostics(element, outcome),
    )


def decompose_robot(
    model: RobotModel,
    options: DecomposeOptions | None = None,
    on_progress: ProgressCallback | None = None,
) -> DecompositionResult:
    """Convex pieces for every mesh collision element of ``model``.

    Args:
        model: A robot loaded with meshes (``LoadOptions(load_meshes=True)``, the default).
        options: Decomposition options.
        on_progress: ``on_progress(done, total)`` after each mesh element is resolved
            (called in this process).

    Returns:
        The pieces and a fidelity report per element. Same inputs and seed give identical
        pieces whatever ``jobs`` is (a time-budget fallback depends on the machine's speed,
        and is recorded).

    Raises:
        DecompositionError: the model has no loaded meshes, or a mesh cannot become convex
            geometry at all (fewer than 4 distinct vertices, all collinear).
    """
    from setup_assist.geometry.pool import JobFailedError, run_jobs

    opts = options or DecomposeOptions()
    t0 = time.perf_counter()
    elements = mesh_elements(model)
    for c in elements:
        if c.mesh is None:
            raise DecompositionError(
                f"{c.label}: the mesh is not loaded; load the robot with load_meshes=True",
                path=c.source.path if c.source else None,
                line=c.source.line if c.source else None,
                element=c.label,
            )

    keys = [element_key(c, opts) for c in elements]
    first_of: dict[str, int] = {}
    for i, k in enumerate(keys):
        first_of.setdefault(k, i)
    members: dict[str, list[int]] = {}
    for i, k in enumerate(keys):
        members.setdefault(k, []).append(i)
    total = len(elements)
    done = 0

    def progress(k: str) -> None:
        nonlocal done
        done += len(members[k])
        if on_progress is not None:
            on_progress(done, total)

    cache = DecompositionCache(opts.cache_dir or default_cache_dir()) if opts.use_cache else None
    outcomes: dict[str, MeshOutcome] = {}
    times: dict[str, float] = {}
    hits: set[str] = set()
    if on_progress is not None:
        on_progress(0, total)
    for k in first_of:
        got = cache.get(k) if cache is not None else None
        if got is not None and _cache_valid(got, opts):
            outcomes[k], times[k] = got, 0.0
            hits.add(k)
            progress(k)
    todo = [k for k in first_of if k not in outcomes]
    jobs = []
    for k in todo:
        c = elements[first_of[k]]
        try:
            check_usable(c.mesh.vertices)  # type: ignore[union-attr]
        except UnusableMeshError as e:
            raise DecompositionError(
                f"{c.label}: mesh '{c.mesh_path}' cannot be used as collision geometry: {e}; "
                "replace it with a primitive or a proper mesh",
                path=c.source.path if c.source else None,
                line=c.source.line if c.source else None,
                element=c.label,
            ) from e
        jobs.append(
            MeshJob(
                key=k,
                label=c.label,
                vertices=np.asarray(c.mesh.vertices),  # type: ignore[union-attr]
                faces=np.asarray(c.mesh.faces),  # type: ignore[union-attr]
                threshold=opts.threshold,
                max_pieces=opts.max_pieces,
                max_vertices_per_piece=opts.max_vertices_per_piece,
                face_cap=opts.face_cap,
                convex_tolerance=opts.convex_tolerance,
                seed=opts.seed,
                fidelity_samples=opts.fidelity_samples,
                max_uncovered=opts.max_uncovered,
            )
        )
    if jobs:
        workers = min(opts.jobs or os.cpu_count() or 1, len(jobs))
        log.info("decomposing %d distinct meshes with %d worker(s) (%d from cache)", len(jobs), workers, len(hits))

        def on_done(j: int, res) -> None:
            k = todo[j]
            outcomes[k], times[k] = _frozen(res.outcome), res.elapsed_s
            if cache is not None and _cacheable(res.outcome):
                cache.put(k, res.outcome)
            progress(k)

        try:
            run_jobs(jobs, workers=workers, time_budget_s=opts.time_budget_s, on_done=on_done)
        except JobFailedError as e:
            if e.index < 0:
                raise DecompositionError(f"convex decomposition failed: {e}") from e
            c = elements[first_of[todo[e.index]]]
            raise DecompositionError(
                f"{c.label}: mesh '{c.mesh_path}': {e}",
                path=c.source.path if c.source else None,
                line=c.source.line if c.source else None,
                element=c.label,
            ) from e

    pieces: dict[tuple[str, int], tuple[ConvexPiece, ...]] = {}
    reports = []
    for i, (c, k) in enumerate(zip(elements, keys)):
        first = first_of[k]
        same_as = elements[first].label if first != i else None
        o = outcomes[k]
        pieces[(c.link, c.index)] = o.pieces
        reports.append(_report(c, o, k, time_s=times[k] if first == i else 0.0, cache_hit=k in hits, same_as=same_as))
    diags = tuple(d for r in reports for d in r.diagnostics)
    return DecompositionResult(
        robot=model.name,
        pieces=pieces,
        reports=tuple(reports),
        diagnostics=diags,
        options=opts,
        coacd_version=coacd_version(),
        elapsed_s=time.perf_counter() - t0,
    )
