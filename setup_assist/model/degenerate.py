"""Point sets without a proper 3-D hull: a point, colinear or flat (read by the URDF loader's warning).

The loader warns about such a collision mesh (MoveIt checks its triangles as they are); the
geometry stage (:mod:`setup_assist.geometry.hull`) replaces its hull by a thin slab. Both use
the thresholds here, so the warning says what the hull stage does.
"""

from __future__ import annotations

import numpy as np

#: A point set whose thinnest PCA extent is below this fraction of its largest is *flat*: qhull
#: and coal's ``Convex.convexHull`` fail (coal with a segfault) on such sets, so their hull is
#: replaced by a slab (see :func:`slab_hull`).
FLAT_RATIO = 1e-6
#: Thickness of that slab in each degenerate direction: this fraction of the set's size ...
SLAB_RATIO = 1e-4
#: ... and at least this many metres.
SLAB_MIN = 1e-9


def pca_frame(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(centre, axes (3, 3) columns, half extents)`` of the PCA box of ``pts``."""
    c = pts.mean(axis=0)
    d = pts - c
    scale = float(np.abs(d).max())
    if scale == 0.0 or not np.isfinite(scale):
        return c, np.eye(3), np.zeros(3)
    ds = d / scale  # scaled: no overflow or underflow
    _, axes = np.linalg.eigh(ds.T @ ds)  # principal axes (columns), from the 3x3 scatter matrix
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    loc = d @ axes
    lo, hi = loc.min(axis=0), loc.max(axis=0)
    return c + axes @ ((lo + hi) / 2.0), axes, (hi - lo) / 2.0


def degeneracy(points: np.ndarray) -> str | None:
    """Why ``points`` ``(n, 3)`` have no proper 3-D hull (``"a point"``, ``"colinear"``, ``"flat"``), or None.

    Raises:
        ValueError: not an ``(n, 3)`` array of finite numbers.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
        raise ValueError(f"need points of shape (n, 3), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("points contain NaN or inf")
    _, _, h = pca_frame(pts)
    big = float(h.max())
    if big == 0.0:
        return "a point"
    thin = int((h < FLAT_RATIO * big).sum())
    if thin >= 2:
        return "colinear"
    if thin == 1:  # (fewer than 4 points are always flat or colinear)
        return "flat"
    return None
