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

    qhull (scipy) with ``QbB Pp Qt``; unreferenced points dropped, zero-area triangles removed and
    every triangle wound outward (the same steps, and the same result, as
    ``trimesh.convex.convex_hull``, without importing trimesh on the collision path). Flat
    (coplanar) point sets get a hull of zero thickness via qhull's ``QJ`` joggle, so a degenerate
    mesh still yields usable (conservative) collision geometry instead of failing.
    """
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise ValueError(f"need at least 4 points of shape (n, 3), got {pts.shape}")
    try:
        hull = ConvexHull(pts, qhull_options="QbB Pp Qt")
    except QhullError:
        hull = ConvexHull(pts, qhull_options="QJ")
    vid = np.sort(hull.vertices)
    remap = np.zeros(len(hull.points), dtype=np.int64)
    remap[vid] = np.arange(len(vid))
    faces = remap[hull.simplices]
    vertices = hull.points[vid]
    with np.errstate(all="ignore"):
        tri = vertices[faces]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(cross, axis=1)
        valid = norm > np.finfo(np.float64).resolution * 100  # trimesh's TOL_ZERO
        if valid.any():
            faces, cross, norm = faces[valid], cross[valid], norm[valid]
        area = norm / 2.0
        centers = vertices[faces].mean(axis=1)
        centroid = np.average(centers, weights=area, axis=0) if area.sum() > 0 else vertices.mean(axis=0)
        backwards = np.einsum("ij,ij->i", cross, centers - centroid) < 0.0
    faces = faces.copy()
    faces[backwards] = faces[backwards][:, ::-1]
    return ConvexPiece(frozen_array(vertices), frozen_array(faces, np.int64))
