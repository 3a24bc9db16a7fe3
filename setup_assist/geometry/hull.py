"""Convex pieces and convex hulls (shared by the decomposition and collision stages)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.model.degenerate import FLAT_RATIO, SLAB_MIN, SLAB_RATIO, degeneracy, pca_frame
from setup_assist.model.types import frozen_array

__all__ = ["FLAT_RATIO", "SLAB_MIN", "SLAB_RATIO", "ConvexPiece", "convex_hull", "degeneracy", "slab_hull"]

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


def slab_hull(points: np.ndarray) -> ConvexPiece:
    """A box containing ``points``: their PCA box, thickened to :data:`SLAB_RATIO` of its size
    (at least :data:`SLAB_MIN`) in every direction thinner than that.

    The conservative stand-in for the hull of a flat, colinear or single-point set: it contains
    the points (so it hides no collision) and is a proper solid every library handles.
    """
    pts = np.asarray(points, dtype=np.float64)
    c, axes, h = pca_frame(pts)
    # (and at least 1e-10 of the distance from the origin, so the corners stay apart in floating point)
    t = max(SLAB_RATIO * float(h.max()), SLAB_MIN, 1e-10 * float(np.abs(c).max()))
    h = np.maximum(h, t)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64)
    vertices = c + (signs * h) @ axes.T
    # corner index = 4*ix + 2*iy + iz; outward triangles of the 6 faces (axes are right-handed)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
            [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
            [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
        ],
        dtype=np.int64,
    )  # fmt: skip
    return ConvexPiece(frozen_array(vertices), frozen_array(faces, np.int64))


def convex_hull(points: np.ndarray) -> ConvexPiece:
    """Convex hull of ``points`` ``(n, 3)``, robust to flat and degenerate inputs.

    qhull (scipy) with ``QbB Pp Qt``; unreferenced points dropped, zero-area triangles removed and
    every triangle wound outward (the same steps, and the same result, as
    ``trimesh.convex.convex_hull``, without importing trimesh on the collision path). Flat,
    colinear and single-point sets (see :func:`degeneracy`), and any set qhull rejects, get the
    box of :func:`slab_hull` instead: it contains the points, so a degenerate mesh still yields
    conservative collision geometry instead of failing (or crashing a geometry library).

    Raises:
        ValueError: not an ``(n, 3)`` array of finite numbers.
    """
    from scipy.spatial import ConvexHull, QhullError

    pts = np.asarray(points, dtype=np.float64)
    if degeneracy(pts) is not None:
        return slab_hull(pts)
    try:
        hull = ConvexHull(pts, qhull_options="QbB Pp Qt")
    except QhullError:
        return slab_hull(pts)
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
