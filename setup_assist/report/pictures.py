"""Offline pictures of a robot's collision geometry in one configuration, two links highlighted.

Primitives are triangulated with ``trimesh.creation``, meshes are used as loaded (simplified
above :data:`FACE_CAP` faces per element). Drawing uses matplotlib's object-oriented API with the
Agg renderer (no pyplot, no global state), a fixed view and figure size, and a palette PNG
written by PIL without time or software chunks, so the same inputs give the same bytes.
"""

from __future__ import annotations

import io
import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)

#: Faces per collision element above which a mesh is simplified for drawing.
FACE_CAP = 3000

#: Colours of the first and second highlighted link, and of the others (RGB in [0, 1]).
COLOR_1 = (0.84, 0.15, 0.16)
COLOR_2 = (0.12, 0.47, 0.71)
COLOR_OTHER = (0.70, 0.72, 0.76)

#: Colours of the PNG palette.
PALETTE_COLORS = 160

#: Fixed camera.
ELEVATION_DEG = 22.0
AZIMUTH_DEG = -58.0

_LIGHT = np.array([0.45, -0.55, 0.70])
_LIGHT = _LIGHT / np.linalg.norm(_LIGHT)


@dataclass(frozen=True)
class LinkGeometry:
    """Triangles of every link's collision geometry, in the link frames.

    Attributes:
        meshes: link name → ``(vertices (n, 3) float [m], faces (m, 3) int64)``, all collision
            elements of the link concatenated, ``origin`` applied.
        skipped: Labels of elements that could not be drawn (mesh not loaded), sorted.
    """

    meshes: dict[str, tuple[np.ndarray, np.ndarray]]
    skipped: tuple[str, ...] = ()


def _element_triangles(el) -> tuple[np.ndarray, np.ndarray] | None:
    import trimesh

    if el.kind == "box":
        m = trimesh.creation.box(extents=el.size)
    elif el.kind == "cylinder":
        m = trimesh.creation.cylinder(radius=el.size[0], height=el.size[1], sections=24)
    elif el.kind == "sphere":
        m = trimesh.creation.icosphere(subdivisions=2, radius=el.size[0])
    elif el.kind == "capsule":
        m = trimesh.creation.capsule(height=el.size[1], radius=el.size[0], count=[16, 8])
    elif el.kind == "mesh":
        if el.mesh is None or el.mesh.n_faces == 0:
            return None
        v, f = np.asarray(el.mesh.vertices, dtype=np.float64), np.asarray(el.mesh.faces, dtype=np.int64)
        if len(f) > FACE_CAP:
            import fast_simplification

            # writable copies: the bindings reject the model's read-only arrays
            sv, sf = fast_simplification.simplify(
                np.array(v, dtype=np.float64, order="C"), np.array(f, dtype=np.int32, order="C"), target_count=FACE_CAP
            )
            if len(sf):
                v, f = np.asarray(sv, dtype=np.float64), np.asarray(sf, dtype=np.int64)
        return _transform(v, el.origin), f
    else:
        return None
    return _transform(np.asarray(m.vertices, dtype=np.float64), el.origin), np.asarray(m.faces, dtype=np.int64)


def _transform(v: np.ndarray, T: np.ndarray) -> np.ndarray:
    return v @ np.asarray(T[:3, :3]).T + np.asarray(T[:3, 3])


def link_geometry(model) -> LinkGeometry:
    """Triangulate every collision element of ``model`` (once per report)."""
    meshes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    skipped = []
    for name in model.collision_links:
        vs, fs, off = [], [], 0
        for el in model.link(name).collisions:
            tri = _element_triangles(el)
            if tri is None:
                skipped.append(el.label)
                continue
            vs.append(tri[0])
            fs.append(tri[1] + off)
            off += len(tri[0])
        if vs:
            meshes[name] = (np.concatenate(vs), np.concatenate(fs))
    return LinkGeometry(meshes=meshes, skipped=tuple(sorted(skipped)))


def _shade(tris: np.ndarray, rgb: tuple[float, float, float], alpha: float) -> np.ndarray:
    """``(m, 3, 3)`` triangles → ``(m, 4)`` RGBA with a fixed directional light."""
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    k = 0.45 + 0.55 * np.abs(n @ _LIGHT)
    out = np.empty((len(tris), 4))
    out[:, :3] = np.clip(np.outer(k, rgb), 0.0, 1.0)
    out[:, 3] = alpha
    return out


def _cube_limits(points: np.ndarray, pad: float) -> tuple[np.ndarray, float]:
    lo, hi = points.min(axis=0), points.max(axis=0)
    center = (lo + hi) / 2
    half = max(float((hi - lo).max()) / 2 * (1 + pad), 1e-3)
    return center, half


def _draw(ax, tris: np.ndarray, colors: np.ndarray, center: np.ndarray, half: float, title: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    # hairline edges on opaque faces hide antialiasing seams; none on translucent ones
    widths = np.where(colors[:, 3] >= 1.0, 0.15, 0.0)
    pc = Poly3DCollection(tris, facecolors=colors, edgecolors=colors, linewidths=widths)
    ax.add_collection3d(pc)
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=1.3)
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)
    ax.set_axis_off()
    ax.set_title(title, fontsize=9)


def render_pair_png(
    geometry: LinkGeometry,
    link_names: Sequence[str],
    poses: np.ndarray,
    link1: str,
    link2: str,
    *,
    width_px: int = 760,
    height_px: int = 380,
) -> bytes:
    """Draw the robot with ``link1`` (red) and ``link2`` (blue) highlighted; return PNG bytes.

    Left panel: the whole robot, other links translucent grey. Right panel: the two links alone,
    zoomed in, same view direction.

    Args:
        geometry: From :func:`link_geometry`.
        link_names: Order of ``poses`` (``Kinematics.link_names``).
        poses: ``(n_links, 4, 4) float`` link poses in the root frame [m].
        link1: First highlighted link.
        link2: Second highlighted link.
        width_px: Image width [px].
        height_px: Image height [px].
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    index = {n: k for k, n in enumerate(link_names)}
    all_tris, all_cols, pair_tris, pair_cols = [], [], [], []
    for name, (v, f) in geometry.meshes.items():
        tris = _transform(v, poses[index[name]])[f]
        if name == link1:
            cols = _shade(tris, COLOR_1, 1.0)
        elif name == link2:
            cols = _shade(tris, COLOR_2, 1.0)
        else:
            all_tris.append(tris)
            all_cols.append(_shade(tris, COLOR_OTHER, 0.28))
            continue
        pair_tris.append(tris)
        pair_cols.append(cols)
    # highlighted links last so that, at equal depth, they are painted over the others
    tris_all = np.concatenate(all_tris + pair_tris) if (all_tris or pair_tris) else np.zeros((0, 3, 3))
    cols_all = np.concatenate(all_cols + pair_cols) if (all_cols or pair_cols) else np.zeros((0, 4))

    dpi = 100
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.93, wspace=0.0)
    ax1 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    if len(tris_all):
        c, h = _cube_limits(tris_all.reshape(-1, 3), 0.02)
        _draw(ax1, tris_all, cols_all, c, h, "whole robot")
    if pair_tris:
        pt = np.concatenate(pair_tris)
        c, h = _cube_limits(pt.reshape(-1, 3), 0.05)
        _draw(ax2, pt, np.concatenate(pair_cols), c, h, "the two links")
    return _png(fig)


def _png(fig) -> bytes:
    """Rasterise with Agg and encode as a palette PNG (median cut, no dithering: flat shaded
    polygons need few colours; a third of the RGBA size). PIL writes no time or software chunks."""
    from PIL import Image

    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    im = Image.fromarray(np.ascontiguousarray(rgba[:, :, :3]))
    pal = im.quantize(colors=PALETTE_COLORS, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    pal.save(buf, format="PNG", optimize=True)
    return buf.getvalue()
