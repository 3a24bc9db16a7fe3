"""Convex pieces and convex hulls (shared by the decomposition and collision stages)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.model.types import frozen_array


@dataclass(frozen=True, slots=True)
class ConvexPiece:
    """A convex polytope.

    Attributes:
        vertices: ``(n, 3) float`` [m], in the frame of the collision element it approximates.
        faces: ``(m, 3) int64`` outward-oriented triangles.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def volume(self) -> float:
        """Enclosed volume [m³] (divergence theorem; 0 for flat pieces)."""
        v = self.vertices[self.faces]
        return float(abs(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum()) / 6.0)


def convex_hull(points: np.ndarray) -> ConvexPiece:
    """Convex hull of ``points`` ``(n, 3)``, robust to flat and degenerate inputs.

    Flat (coplanar) point sets get a hull of zero thickness via qhull's ``QJ`` joggle, so a
    degenerate mesh still yields usable (conservative) collision geometry instead of failing.
    """
    import warnings

    import trimesh

    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise ValueError(f"need at least 4 points of shape (n, 3), got {pts.shape}")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # trimesh divides by a zero volume on flat hulls
        try:
            hull = trimesh.convex.convex_hull(pts, qhull_options="QbB Pp Qt")
        except Exception:  # noqa: BLE001 - qhull fails on coplanar/degenerate input
            hull = trimesh.convex.convex_hull(pts, qhull_options="QJ Pp")
    return ConvexPiece(frozen_array(hull.vertices), frozen_array(hull.faces, np.int64))
