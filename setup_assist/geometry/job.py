"""One mesh's decomposition job: what runs inside a worker process.

:func:`process_mesh` cleans and analyses the mesh, decides between its hull and CoACD,
runs CoACD (the only step that can take long, and cannot be interrupted in-thread), then
measures the fidelity of the result. The worker pool (:mod:`setup_assist.geometry.pool`)
runs it in a child process it can kill when the time budget runs out.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from setup_assist.geometry.fidelity import Fidelity, measure_fidelity
from setup_assist.geometry.hull import ConvexPiece, convex_hull
from setup_assist.geometry.meshops import (
    HUGE_EXTENT_M,
    TINY_EXTENT_M,
    UnusableMeshError,
    analyze_mesh,
    canonical_piece,
    normalization,
    simplify_to_cap,
)

log = logging.getLogger(__name__)

#: Warn when the original sticks out of the pieces by more than this fraction of its size.
UNCOVERED_WARNING = 0.01

Method = Literal["coacd", "convex", "convex-parts", "hull"]
FallbackKind = Literal["flat", "timeout", "coacd-error", "no-pieces", "uncovered"]


@dataclass(frozen=True)
class MeshJob:
    """Inputs of one decomposition (one distinct mesh content).

    Attributes:
        key: Content + options hash (cache key); also seeds the fidelity sampling.
        label: Element label for messages, e.g. ``shoulder_link[0]:mesh``.
        vertices: ``(n, 3) float`` [m] mesh vertices, scale applied.
        faces: ``(m, 3) int64``.
        threshold: CoACD concavity threshold.
        max_pieces: CoACD ``max_convex_hull`` (None: no limit).
        max_vertices_per_piece: CoACD ``max_ch_vertex`` with ``decimate`` (None: no cap).
        face_cap: Meshes with more faces are simplified to this many first.
        convex_tolerance: ``hull / volume <= 1 + tol`` counts as convex (no CoACD).
        seed: CoACD seed.
        fidelity_samples: Surface samples for the fidelity figures.
        max_uncovered: Fall back to the hull when the original sticks out of the pieces by more
            than this fraction of its size.
        forced_fallback: If set, skip CoACD and use the hull, recording this reason.
        forced_kind: The fallback kind that goes with ``forced_fallback``.
    """

    key: str
    label: str
    vertices: np.ndarray
    faces: np.ndarray
    threshold: float
    max_pieces: int | None
    max_vertices_per_piece: int | None
    face_cap: int
    convex_tolerance: float
    seed: int
    fidelity_samples: int
    max_uncovered: float = 0.05
    forced_fallback: str | None = None
    forced_kind: FallbackKind | None = None

    def fallback(self, reason: str, kind: FallbackKind) -> MeshJob:
        """The same job, told to use the hull because of ``reason``."""
        return replace(self, forced_fallback=reason, forced_kind=kind)


@dataclass(frozen=True)
class MeshOutcome:
    """Result of :func:`process_mesh` (cached; independent of which element uses the mesh).

    Attributes:
        method: ``coacd`` (decomposed), ``convex`` (already convex: its hull),
            ``convex-parts`` (several closed shells, each convex: one hull per shell) or
            ``hull`` (fell back to the single hull; see ``fallback``).
        pieces: The convex pieces, canonical (float32-exact vertices).
        fallback: Why the hull was used instead of a decomposition, if it was.
        fallback_kind: Machine-readable form of ``fallback``.
        notes: ``(severity, code, message)`` findings about the mesh.
        faces: Faces of the cleaned input mesh.
        faces_decomposed: Faces handed to CoACD (after simplification), or None if not run.
        watertight: Whether the cleaned mesh is closed and consistently wound.
        fidelity: Volumes and distances.
        coacd_s: Time spent in CoACD [s] (0 if not run).
        budget_s: For ``timeout`` fallbacks, the budget that ran out [s].
    """

    method: Method
    pieces: tuple[ConvexPiece, ...]
    fallback: str | None
    fallback_kind: FallbackKind | None
    notes: tuple[tuple[str, str, str], ...]
    faces: int
    faces_decomposed: int | None
    watertight: bool
    fidelity: Fidelity
    coacd_s: float = 0.0
    budget_s: float | None = field(default=None)


def run_coacd(vertices: np.ndarray, faces: np.ndarray, job: MeshJob) -> list[tuple[np.ndarray, np.ndarray]]:
    """Call CoACD on the mesh mapped into the unit cube (robust to tiny and huge meshes).

    Returns:
        ``[(vertices (k, 3) float [m], faces (j, 3) int)]`` in the mesh's own frame.
    """
    import coacd

    coacd.set_log_level("error")
    centre, scale = normalization(vertices)
    mesh = coacd.Mesh(np.ascontiguousarray((vertices - centre) / scale), np.ascontiguousarray(faces, dtype=np.int64))
    parts = coacd.run_coacd(
        mesh,
        threshold=float(job.threshold),
        max_convex_hull=int(job.max_pieces) if job.max_pieces else -1,
        decimate=job.max_vertices_per_piece is not None,
        max_ch_vertex=int(job.max_vertices_per_piece or 256),
        seed=int(job.seed),
    )
    return [(np.asarray(v, dtype=np.float64) * scale + centre, np.asarray(f)) for v, f in parts]


def process_mesh(job: MeshJob, on_pieces: Callable[[], None] | None = None) -> MeshOutcome:
    """Decompose one mesh (or take its hull) and measure the result.

    Args:
        job: The mesh and options.
        on_pieces: Called once the pieces are known, before the fidelity is measured (the
            time budget covers analysis and CoACD only).

    Raises:
        UnusableMeshError: the mesh has fewer than 4 distinct or only collinear vertices.
    """
    a = analyze_mesh(job.vertices, job.faces)
    notes: list[tuple[str, str, str]] = []
    ext = float(a.extent.max())
    if a.inside_out:
        notes.append(
            (
                "warning",
                "mesh-inside-out",
                "the closed mesh is wound inside out (negative volume); its faces were flipped",
            )
        )
    if a.filled_faces:
        notes.append(("info", "mesh-repaired", f"closed small holes of the mesh with {a.filled_faces} faces"))
    if not a.watertight:
        notes.append(
            (
                "info",
                "mesh-not-watertight",
                "the mesh is not closed, so its volume is unknown; CoACD remeshes it into a manifold first "
                "(check uncovered_max in the report)",
            )
        )
    if ext < TINY_EXTENT_M:
        notes.append(("warning", "mesh-tiny", f"the mesh is only {ext:.3g} m across; check its scale"))
    elif ext > HUGE_EXTENT_M:
        notes.append(
            (
                "warning",
                "mesh-huge",
                f'the mesh is {ext:.3g} m across; is it in millimetres without scale="0.001 0.001 0.001"?',
            )
        )

    hull = canonical_piece(a.hull)
    method: Method = "hull"
    fallback, kind = job.forced_fallback, job.forced_kind
    pieces: list[ConvexPiece] = [hull]
    faces_decomposed: int | None = None
    coacd_s = 0.0
    if fallback is not None:
        pass
    elif a.flat:
        fallback, kind = "the mesh is flat (no volume): its (flat) hull is used", "flat"
        notes.append(("warning", "mesh-flat", "the mesh has no thickness; it is replaced by its flat convex hull"))
    elif a.is_convex(job.convex_tolerance):
        method = "convex"
    elif a.convex_parts(job.convex_tolerance) and (job.max_pieces is None or len(a.parts) <= job.max_pieces):
        method = "convex-parts"  # e.g. a mesh of overlapping boxes: one hull per box, no CoACD
        pieces = [canonical_piece(convex_hull(pv)) for pv, _ in a.parts]
    else:
        v, f = a.vertices, a.faces
        if len(f) > job.face_cap:
            v, f = simplify_to_cap(v, f, job.face_cap)
            notes.append(("info", "mesh-simplified", f"simplified from {len(a.faces)} to {len(f)} faces before CoACD"))
        faces_decomposed = int(len(f))
        t0 = time.perf_counter()
        parts = run_coacd(v, f, job)
        coacd_s = time.perf_counter() - t0
        got: list[ConvexPiece] = []
        for pv, _ in parts:
            try:
                got.append(canonical_piece(convex_hull(pv)))
            except ValueError:  # fewer than 4 points: a degenerate sliver, nothing to keep
                continue
        if got:
            method, pieces = "coacd", got
        else:
            fallback, kind = "CoACD returned no usable pieces", "no-pieces"
    if on_pieces is not None:
        on_pieces()
    rng = np.random.default_rng([int(job.seed), int(job.key[:12], 16)])
    fid = measure_fidelity(a.vertices, a.faces, a.volume, hull, pieces, samples=job.fidelity_samples, rng=rng)
    if method == "coacd" and fid.uncovered_max > min(job.max_uncovered, UNCOVERED_WARNING) * ext:
        lost = f"{fid.uncovered_max * 1000:.1f} mm ({100 * fid.uncovered_max / ext:.1f}% of its size)"
        hint = " or a closed mesh" if not a.watertight else ""
        if fid.uncovered_max > job.max_uncovered * ext:
            # not conservative enough for collision checking: a missed contact would wrongly disable pairs
            method, pieces = "hull", [hull]
            fallback = (
                f"the pieces leave the mesh uncovered by up to {lost}, over the {100 * job.max_uncovered:g}% limit"
            )
            kind = "uncovered"
            fid = measure_fidelity(a.vertices, a.faces, a.volume, hull, pieces, samples=job.fidelity_samples, rng=rng)
        else:
            notes.append(
                (
                    "warning",
                    "decompose-uncovered",
                    f"the pieces leave parts of the mesh uncovered by up to {lost}; a smaller --threshold{hint} may help",
                )
            )
    return MeshOutcome(
        method=method,
        pieces=tuple(pieces),
        fallback=fallback,
        fallback_kind=kind,
        notes=tuple(notes),
        faces=int(len(a.faces)),
        faces_decomposed=faces_decomposed,
        watertight=a.watertight,
        fidelity=fid,
        coacd_s=coacd_s,
    )


__all__ = ["MeshJob", "MeshOutcome", "UnusableMeshError", "process_mesh", "run_coacd"]
