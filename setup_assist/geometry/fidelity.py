"""How well a set of convex pieces approximates a mesh: volumes and one-sided surface distances."""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from setup_assist.geometry.hull import ConvexPiece
from setup_assist.geometry.meshops import sample_surface

#: Relative growth of each piece, for sampling the union's outer surface only (see measure_fidelity).
SLIT_CLOSING = 1e-4


@dataclass(frozen=True, slots=True)
class Fidelity:
    """Volumes and distances of an approximation (the pieces) against the original mesh.

    Attributes:
        original_volume: Volume of the original [m³] when it is watertight, else None.
        hull_volume: Volume of the single convex hull [m³].
        union_volume: Volume of the union of the pieces [m³] (overlaps counted once; exact
            boolean union with manifold3d).
        outward_max: Largest distance [m] from a sample point on the surface of the union of the
            pieces to the original surface: how far the approximation pushes the surface out
            (a sampled one-sided Hausdorff distance, so a lower bound of the true maximum). For
            a closed original, only points outside it count; for an open one the pieces are
            grown by SLIT_CLOSING to hide hairline slits between them.
        outward_mean: Mean of those distances [m].
        hull_outward_max: The same for the single hull [m], for comparison.
        uncovered_max: Largest distance [m] by which a sample point of the original surface lies
            outside the union of the pieces (0 when the pieces cover the original).
        samples: Points sampled per surface.
    """

    original_volume: float | None
    hull_volume: float
    union_volume: float
    outward_max: float
    outward_mean: float
    hull_outward_max: float
    uncovered_max: float
    samples: int

    def to_dict(self) -> dict[str, object]:
        """JSON-serialisable dict."""
        return {
            "original_volume": self.original_volume,
            "hull_volume": self.hull_volume,
            "union_volume": self.union_volume,
            "outward_max": self.outward_max,
            "outward_mean": self.outward_mean,
            "hull_outward_max": self.hull_outward_max,
            "uncovered_max": self.uncovered_max,
            "samples": self.samples,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Fidelity:
        """Inverse of :meth:`to_dict`."""
        ov = d.get("original_volume")
        return cls(
            original_volume=None if ov is None else float(ov),
            hull_volume=float(d["hull_volume"]),
            union_volume=float(d["union_volume"]),
            outward_max=float(d["outward_max"]),
            outward_mean=float(d["outward_mean"]),
            hull_outward_max=float(d["hull_outward_max"]),
            uncovered_max=float(d["uncovered_max"]),
            samples=int(d["samples"]),
        )


def union_mesh(pieces: Sequence[ConvexPiece]) -> tuple[np.ndarray, np.ndarray, float]:
    """Boolean union of convex pieces with manifold3d.

    Returns:
        ``(n, 3) float`` vertices, ``(m, 3) int64`` faces of the union's surface, and its volume
        [m³]. Flat pieces have no volume and are left out (empty arrays when all are flat).
    """
    import manifold3d

    solids = []
    for p in pieces:
        m = manifold3d.Manifold.hull_points(np.ascontiguousarray(p.vertices, dtype=np.float64))
        if not m.is_empty():
            solids.append(m)
    if not solids:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), 0.0
    u = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add) if len(solids) > 1 else solids[0]
    mesh = u.to_mesh64() if hasattr(u, "to_mesh64") else u.to_mesh()
    v = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    f = np.asarray(mesh.tri_verts, dtype=np.int64)
    return v, f, float(u.volume())


def measure_fidelity(
    vertices: np.ndarray,
    faces: np.ndarray,
    original_volume: float | None,
    hull: ConvexPiece,
    pieces: Sequence[ConvexPiece],
    *,
    samples: int,
    rng: np.random.Generator,
) -> Fidelity:
    """Compare ``pieces`` (and the single ``hull``) with the original mesh.

    Args:
        vertices: ``(n, 3) float`` [m] original (cleaned) mesh.
        faces: ``(m, 3) int64``.
        original_volume: Its volume [m³] if watertight, else None.
        hull: Its convex hull.
        pieces: The approximation.
        samples: Points sampled on each surface.
        rng: Source of the sample points (fixed seed → identical figures).
    """
    import trimesh

    original = trimesh.Trimesh(vertices, faces, process=False)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        # every hull surface point is outside (or on) the original: unsigned distance is outward
        hull_out = _distance_to(original, sample_surface(hull.vertices, hull.faces, samples, rng))
        if len(pieces) == 1 and _same(pieces[0], hull):
            # the approximation is the hull: it covers the original by construction
            return Fidelity(
                original_volume=original_volume,
                hull_volume=hull.volume,
                union_volume=hull.volume,
                outward_max=_max(hull_out),
                outward_mean=float(hull_out.mean()) + 0.0 if len(hull_out) else 0.0,
                hull_outward_max=_max(hull_out),
                uncovered_max=0.0,
                samples=int(samples),
            )
        uv, uf, union_volume = union_mesh(pieces)
        if len(uf) == 0:  # every piece is flat: measure on the pieces' own surfaces
            sv = np.concatenate([p.vertices for p in pieces])
            offs = np.cumsum([0] + [len(p.vertices) for p in pieces[:-1]])
            sf = np.concatenate([p.faces + o for p, o in zip(pieces, offs)])
        elif original_volume is not None:
            sv, sf = uv, uf
        else:
            # Pieces that meet face to face leave hairline slits in the exact union. For a closed
            # original the walls of those slits lie inside it and count 0 below; for an open one,
            # sample a union of slightly grown pieces instead (bias <= SLIT_CLOSING x piece size).
            sv, sf, _ = union_mesh([_grown(p, SLIT_CLOSING) for p in pieces])
        pts = sample_surface(sv, sf, samples, rng)
        if original_volume is not None and len(pts):
            # closed original: only points outside it push the surface out
            out = np.maximum(0.0, -np.asarray(trimesh.proximity.signed_distance(original, pts), dtype=np.float64))
        else:
            out = _distance_to(original, pts)
        uncovered = 0.0
        if len(uf) > 0:
            union = trimesh.Trimesh(uv, uf, process=False)
            pts = sample_surface(vertices, faces, samples, rng)
            if len(pts):
                sd = trimesh.proximity.signed_distance(union, pts)  # > 0 inside the union
                uncovered = float(max(0.0, -float(np.min(sd)))) + 0.0
    return Fidelity(
        original_volume=original_volume,
        hull_volume=hull.volume,
        union_volume=union_volume,
        outward_max=_max(out),
        outward_mean=float(out.mean()) + 0.0 if len(out) else 0.0,  # + 0.0: no "-0.0" in reports
        hull_outward_max=_max(hull_out),
        uncovered_max=uncovered,
        samples=int(samples),
    )


def _max(d: np.ndarray) -> float:
    return float(d.max()) + 0.0 if len(d) else 0.0


def _same(a: ConvexPiece, b: ConvexPiece) -> bool:
    return a.vertices.shape == b.vertices.shape and bool(np.array_equal(a.vertices, b.vertices))


def _grown(piece: ConvexPiece, factor: float) -> ConvexPiece:
    c = piece.vertices.mean(axis=0)
    return ConvexPiece(c + (piece.vertices - c) * (1.0 + factor), piece.faces)


def _distance_to(mesh, points: np.ndarray) -> np.ndarray:
    import trimesh

    if len(points) == 0:
        return np.zeros(0)
    _, dist, _ = trimesh.proximity.closest_point(mesh, points)
    return np.asarray(dist, dtype=np.float64)
