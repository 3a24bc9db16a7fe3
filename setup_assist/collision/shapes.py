"""Collision shapes for the narrow phase, and the bounds the vectorized prefilter tests first.

A :class:`Shape` is one piece of geometry the backends check: a primitive (box, sphere,
cylinder, capsule; always exact), a convex polytope (the hull of a mesh element, or one piece
of a decomposition) or a triangle mesh (BVH). Every shape also carries conservative bounds in
its own frame: a bounding sphere, an oriented bounding box and support points (whose convex
hull contains the shape). The prefilter only ever *clears* a pair when these bounds prove it
separated, so it can never hide a collision.

Geometry modes (:data:`GEOMETRY_MODES`):

* ``mesh``: as MoveIt checks a URDF: primitives exact, mesh elements as triangle BVHs (surfaces:
  a link fully inside another's mesh is not a collision there).
* ``hull``: mesh elements replaced by their convex hull; primitives exact. The hull contains the
  mesh, so a pair colliding in ``mesh`` mode also collides here.
* ``decomposed``: mesh elements replaced by their convex pieces (from
  :func:`setup_assist.geometry.decompose_robot` / ``load_decomposition``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from setup_assist.choices import GEOMETRY_MODES
from setup_assist.errors import SetupAssistError
from setup_assist.model.types import CollisionElement, RobotModel, frozen_array

GeometryMode = Literal["mesh", "hull", "decomposed"]

ShapeKind = Literal["box", "sphere", "cylinder", "capsule", "convex", "mesh"]


class CollisionSetupError(SetupAssistError):
    """The collision geometry cannot be built (bad mode, missing decomposition, bad option)."""


@dataclass(frozen=True, slots=True)
class Shape:
    """One narrow-phase geometry attached to a body (a link or a world object).

    Attributes:
        body: Link name, or the world object's name.
        element: Index of the collision element in the link (0 for world objects).
        piece: Index of the convex piece within the element (``decomposed``), else 0.
        label: Human-readable id, e.g. ``panda_link3[0]:hull`` or ``panda_link3[0]:piece2``.
        kind: ``box``/``sphere``/``cylinder``/``capsule`` (exact primitives), ``convex`` or ``mesh``.
        size: Box ``(x, y, z)`` full lengths; sphere ``(r,)``; cylinder/capsule ``(r, length)`` [m].
        origin: ``(4, 4) float`` pose of the shape frame in the body frame [m].
        vertices: ``(n, 3) float`` vertices for ``convex``/``mesh`` (shape frame), else ``(0, 3)``.
        faces: ``(m, 3) int64`` triangles for ``convex``/``mesh``, else ``(0, 3)``.
        support: ``(k, 3) float`` points whose convex hull contains the shape (shape frame);
            for curved primitives a circumscribed polytope.
        sphere_center: ``(3,) float`` bounding-sphere centre, shape frame.
        sphere_radius: Bounding-sphere radius [m].
        box_pose: ``(4, 4) float`` oriented bounding box pose in the shape frame.
        box_half: ``(3,) float`` its half extents [m].
    """

    body: str
    element: int
    piece: int
    label: str
    kind: ShapeKind
    size: tuple[float, ...]
    origin: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    support: np.ndarray
    sphere_center: np.ndarray
    sphere_radius: float
    box_pose: np.ndarray
    box_half: np.ndarray


_NO_V = frozen_array(np.zeros((0, 3)))
_NO_F = frozen_array(np.zeros((0, 3)), np.int64)


def primitive_shape(
    body: str, element: int, label: str, kind: str, size: tuple[float, ...], origin: np.ndarray
) -> Shape:
    """An exact primitive with analytic bounds.

    Args:
        body: Owner link or world object name.
        element: Collision element index.
        label: Display label.
        kind: ``box``, ``sphere``, ``cylinder`` or ``capsule``.
        size: As in :class:`Shape`.
        origin: ``(4, 4)`` pose in the body frame.
    """
    if kind == "box":
        h = np.abs(np.asarray(size, float)) / 2.0
        support = np.array([[x, y, z] for x in (-h[0], h[0]) for y in (-h[1], h[1]) for z in (-h[2], h[2])])
        radius = float(np.linalg.norm(h))
    elif kind == "sphere":
        r = float(size[0])
        h = np.array([r, r, r])
        support = _circumscribed_sphere_points(r)
        radius = r
    elif kind in ("cylinder", "capsule"):
        r, length = float(size[0]), float(size[1])
        hz = length / 2.0 + (r if kind == "capsule" else 0.0)
        h = np.array([r, r, hz])
        support = _circumscribed_cylinder_points(r, hz)  # contains the capsule too (its box-cylinder)
        radius = float(np.hypot(r, length / 2.0)) if kind == "cylinder" else length / 2.0 + r
    else:
        raise CollisionSetupError(f"unknown primitive kind '{kind}'")
    return Shape(
        body=body,
        element=element,
        piece=0,
        label=label,
        kind=kind,  # type: ignore[arg-type]
        size=tuple(float(s) for s in size),
        origin=frozen_array(origin),
        vertices=_NO_V,
        faces=_NO_F,
        support=frozen_array(support),
        sphere_center=frozen_array(np.zeros(3)),
        sphere_radius=radius,
        box_pose=frozen_array(np.eye(4)),
        box_half=frozen_array(h),
    )


def polytope_shape(
    body: str,
    element: int,
    piece: int,
    label: str,
    kind: Literal["convex", "mesh"],
    vertices: np.ndarray,
    faces: np.ndarray,
    origin: np.ndarray,
    hull_vertices: np.ndarray | None = None,
) -> Shape:
    """A convex polytope or a triangle mesh, with bounds computed from its (hull) vertices.

    Args:
        body: Owner link or world object name.
        element: Collision element index.
        piece: Piece index within the element.
        label: Display label.
        kind: ``convex`` or ``mesh``.
        vertices: ``(n, 3)`` vertices in the shape frame.
        faces: ``(m, 3)`` triangles.
        origin: ``(4, 4)`` pose in the body frame.
        hull_vertices: Vertices of the convex hull (defaults to ``vertices``); used for bounds.
    """
    v = np.asarray(vertices, dtype=np.float64)
    support = np.asarray(hull_vertices if hull_vertices is not None else v, dtype=np.float64)
    box_pose, box_half = oriented_box(support)
    center, radius = bounding_sphere(support, box_pose[:3, 3])
    return Shape(
        body=body,
        element=element,
        piece=piece,
        label=label,
        kind=kind,
        size=(),
        origin=frozen_array(origin),
        vertices=frozen_array(v),
        faces=frozen_array(faces, np.int64),
        support=frozen_array(support),
        sphere_center=frozen_array(center),
        sphere_radius=radius,
        box_pose=frozen_array(box_pose),
        box_half=frozen_array(box_half),
    )


def oriented_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A tight oriented bounding box of ``points`` ``(n, 3)``: the smaller of PCA and axis-aligned.

    Returns:
        ``(pose (4, 4), half_extents (3,))`` with the box centred at ``pose[:3, 3]``.
    """
    p = np.asarray(points, dtype=np.float64)
    cands = [np.eye(3)]
    if len(p) >= 3:
        c = p - p.mean(axis=0)
        _, vecs = np.linalg.eigh(c.T @ c)
        if np.linalg.det(vecs) < 0:
            vecs[:, 0] = -vecs[:, 0]
        cands.append(vecs)
    best = None
    for R in cands:
        loc = p @ R
        lo, hi = loc.min(axis=0), loc.max(axis=0)
        half = (hi - lo) / 2.0
        vol = float(np.prod(half + 1e-9))
        if best is None or vol < best[0]:
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = R @ ((hi + lo) / 2.0)
            best = (vol, T, half)
    assert best is not None
    return best[1], best[2]


def bounding_sphere(points: np.ndarray, hint: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """A small enclosing sphere of ``points`` ``(n, 3)``: best of the box centre and the AABB centre."""
    p = np.asarray(points, dtype=np.float64)
    cands = [(p.min(axis=0) + p.max(axis=0)) / 2.0]
    if hint is not None:
        cands.append(np.asarray(hint, dtype=np.float64))
    best = None
    for c in cands:
        r = float(np.sqrt(((p - c) ** 2).sum(axis=1).max()))
        if best is None or r < best[1]:
            best = (c, r)
    assert best is not None
    return best[0], best[1]


def _circumscribed_sphere_points(r: float) -> np.ndarray:
    """Corners of the cube circumscribing the sphere of radius ``r`` (contains the sphere)."""
    return np.array([[x, y, z] for x in (-r, r) for y in (-r, r) for z in (-r, r)], dtype=np.float64)


def _circumscribed_cylinder_points(r: float, hz: float, sections: int = 16) -> np.ndarray:
    """Vertices of a prism containing a cylinder of radius ``r`` and half height ``hz``."""
    a = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    rr = r / np.cos(np.pi / sections)  # polygon circumscribing the circle
    ring = np.stack([rr * np.cos(a), rr * np.sin(a)], axis=1)
    top = np.hstack([ring, np.full((sections, 1), hz)])
    bot = np.hstack([ring, np.full((sections, 1), -hz)])
    return np.vstack([top, bot])


def element_shapes(el: CollisionElement, mode: str, pieces: Any = None) -> list[Shape]:
    """The shapes of one collision element in geometry ``mode``.

    Args:
        el: The element.
        mode: One of :data:`GEOMETRY_MODES`.
        pieces: For ``decomposed``: the element's convex pieces (``ConvexPiece`` sequence, element
            frame, scale applied), or None to fall back to the hull.
    """
    from setup_assist.geometry.hull import convex_hull

    if el.kind != "mesh":
        return [primitive_shape(el.link, el.index, el.label, el.kind, el.size, el.origin)]
    mesh = el.mesh
    if mesh is None or mesh.n_faces == 0:
        return []
    base = f"{el.link}[{el.index}]"
    hull = convex_hull(mesh.vertices)
    if mode == "mesh":
        return [
            polytope_shape(
                el.link, el.index, 0, f"{base}:mesh", "mesh", mesh.vertices, mesh.faces, el.origin, hull.vertices
            )
        ]
    if mode == "decomposed" and pieces:
        return [
            polytope_shape(el.link, el.index, k, f"{base}:piece{k}", "convex", p.vertices, p.faces, el.origin)
            for k, p in enumerate(pieces)
        ]
    return [polytope_shape(el.link, el.index, 0, f"{base}:hull", "convex", hull.vertices, hull.faces, el.origin)]


def robot_shapes(model: RobotModel, mode: str, decomposition: Any = None) -> tuple[list[Shape], list[str]]:
    """Every shape of every collision link, in link then element order.

    Args:
        model: The robot.
        mode: One of :data:`GEOMETRY_MODES`.
        decomposition: For ``decomposed``: an object with ``pieces: {(link, element): pieces}``.

    Returns:
        ``(shapes, notes)``: notes list elements that fell back to their hull in ``decomposed`` mode.

    Raises:
        CollisionSetupError: unknown mode, or ``decomposed`` without a decomposition.
    """
    if mode not in GEOMETRY_MODES:
        raise CollisionSetupError(f"unknown geometry mode '{mode}'; choose one of {', '.join(GEOMETRY_MODES)}")
    table = None
    if mode == "decomposed":
        if decomposition is None:
            raise CollisionSetupError(
                "geometry 'decomposed' needs a convex decomposition: run `setup-assist decompose ROBOT -o DIR` "
                "and pass --decomposition-dir DIR, or use --geometry hull"
            )
        table = getattr(decomposition, "pieces", decomposition)
    shapes: list[Shape] = []
    notes: list[str] = []
    for link in model.links:
        for el in link.collisions:
            pieces = None
            if table is not None and el.kind == "mesh":
                pieces = table.get((link.name, el.index))
                if not pieces:
                    notes.append(el.label)
            shapes.extend(element_shapes(el, mode, pieces))
    return shapes, notes


def support(shape: Shape, d: np.ndarray) -> np.ndarray:
    """Support function ``h(d) = max_{x in shape} d·x`` for directions ``d`` ``(m, 3)`` (shape frame).

    Exact for primitives and convex shapes; for meshes the support of their hull (which is the
    same number: a mesh and its hull have the same support function).
    """
    d = np.asarray(d, dtype=np.float64).reshape(-1, 3)
    k = shape.kind
    if k == "box":
        return np.abs(d) @ (np.abs(np.asarray(shape.size)) / 2.0)
    if k == "sphere":
        return shape.size[0] * np.sqrt((d * d).sum(axis=1))
    if k == "cylinder":
        r, length = shape.size
        return r * np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2) + (length / 2.0) * np.abs(d[:, 2])
    if k == "capsule":
        r, length = shape.size
        return r * np.sqrt((d * d).sum(axis=1)) + (length / 2.0) * np.abs(d[:, 2])
    return (d @ shape.support.T).max(axis=1)
