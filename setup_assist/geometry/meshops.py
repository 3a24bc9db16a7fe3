"""Mesh preparation for decomposition: cleaning, analysis, simplification, sampling.

Everything here is deterministic (no global random state) and works on plain
``(n, 3) float`` vertex / ``(m, 3) int64`` face arrays in metres.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from setup_assist.geometry.hull import ConvexPiece, convex_hull

#: Meshes whose largest extent is below this [m] get a ``mesh-tiny`` warning (likely a scale error).
TINY_EXTENT_M = 1e-3
#: Meshes whose largest extent is above this [m] get a ``mesh-huge`` warning (likely millimetres).
HUGE_EXTENT_M = 10.0
#: A hull whose mean thickness (2 volume / area) is below this fraction of its largest extent is flat.
FLAT_RELATIVE_THICKNESS = 1e-4
#: Closed meshes made of at most this many shells are checked shell by shell.
MAX_PARTS = 64
#: At most this many surface points are tested for convexity of open (non-watertight) meshes.
_DEPTH_TEST_VERTICES = 8192
#: At most this many hull planes (the largest faces) are used for that test.
_DEPTH_TEST_PLANES = 4096


class UnusableMeshError(ValueError):
    """The mesh cannot be turned into any convex geometry (fewer than 4 points, collinear)."""


@dataclass(frozen=True, slots=True)
class MeshAnalysis:
    """What :func:`analyze_mesh` found out about a cleaned mesh.

    Attributes:
        vertices: ``(n, 3) float`` [m] cleaned vertices (merged duplicates).
        faces: ``(m, 3) int64`` cleaned faces (no degenerate triangles), outward if closed.
        watertight: Every edge is shared by exactly two consistently wound faces.
        volume: Enclosed volume [m³] when watertight, else None (the union's volume when the
            mesh is several, possibly overlapping, closed shells).
        inside_out: The closed mesh's signed volume was negative (faces were flipped).
        hull: Convex hull of the vertices.
        hull_volume: Its volume [m³].
        extent: ``(3,) float`` [m] axis-aligned bounding-box size.
        flat: The hull has (almost) no thickness: decomposition is meaningless.
        concavity: ``hull_volume / volume`` for watertight meshes, else None.
        filled_faces: Faces added to close small holes (then ``watertight`` is True and the
            volume is the repaired mesh's), 0 if none.
        parts: For a closed mesh of several shells (at most ``MAX_PARTS``): each shell's
            ``(vertices, faces)``, wound outward; empty otherwise.
        part_concavity: ``hull volume / volume`` of each shell.
        max_depth: Largest depth of a surface point (vertices, face centroids, 4096 seeded
            samples) below the hull surface, relative to the hull's largest extent (open meshes;
            0 for convex sets), else None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    watertight: bool
    volume: float | None
    inside_out: bool
    hull: ConvexPiece
    hull_volume: float
    extent: np.ndarray
    flat: bool
    concavity: float | None
    max_depth: float | None
    filled_faces: int = 0
    parts: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    part_concavity: tuple[float, ...] = ()

    def convex_parts(self, tolerance: float) -> bool:
        """Whether the mesh is several closed shells that are each convex within ``tolerance``."""
        return bool(self.parts) and all(c <= 1.0 + tolerance for c in self.part_concavity)

    def is_convex(self, tolerance: float) -> bool:
        """Whether the mesh is convex within ``tolerance`` (``hull/volume <= 1 + tol``).

        Open meshes have no volume; they count as convex when no surface point lies deeper
        than ``tolerance`` times the largest extent below the hull surface.
        """
        if self.flat:
            return True
        if self.concavity is not None:
            return self.concavity <= 1.0 + tolerance
        return self.max_depth is not None and self.max_depth <= tolerance


def check_usable(vertices: np.ndarray) -> None:
    """Raise :class:`UnusableMeshError` unless the points span at least a plane.

    Args:
        vertices: ``(n, 3) float`` [m].
    """
    pts = np.unique(np.asarray(vertices, dtype=np.float64), axis=0)
    if len(pts) < 4:
        raise UnusableMeshError(f"it has only {len(pts)} distinct vertices; a convex shape needs at least 4")
    centered = pts - pts.mean(axis=0)
    s = np.linalg.svd(centered, compute_uv=False)
    if s[0] <= 0.0 or s[1] <= 1e-9 * s[0]:
        raise UnusableMeshError("all its vertices lie on one line (or one point)")


def clean_mesh(vertices: np.ndarray, faces: np.ndarray):
    """Merge coincident vertices (also across normals/UV seams) and drop degenerate faces.

    Returns:
        A ``trimesh.Trimesh`` (not processed further).
    """
    import trimesh

    tm = trimesh.Trimesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), process=False)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        tm.merge_vertices(merge_tex=True, merge_norm=True)
        tm.update_faces(tm.nondegenerate_faces())
        tm.update_faces(tm.unique_faces())
        tm.remove_unreferenced_vertices()
    return tm


def analyze_mesh(vertices: np.ndarray, faces: np.ndarray) -> MeshAnalysis:
    """Clean the mesh and measure what the decomposition needs to decide.

    Args:
        vertices: ``(n, 3) float`` [m], scale applied.
        faces: ``(m, 3) int64``.

    Raises:
        UnusableMeshError: fewer than 4 distinct vertices, or all collinear.
    """
    check_usable(vertices)
    tm = clean_mesh(vertices, faces)
    v = np.asarray(tm.vertices, dtype=np.float64)
    f = np.asarray(tm.faces, dtype=np.int64)
    hull = convex_hull(v if len(v) >= 4 else np.asarray(vertices, dtype=np.float64))
    hull_volume = hull.volume
    extent = np.ptp(hull.vertices, axis=0)
    watertight = bool(len(f) > 0 and tm.is_watertight and tm.is_winding_consistent)
    filled = 0
    if not watertight and len(f) > 0:
        repaired = _fill_small_holes(tm)
        if repaired is not None:
            filled = len(repaired.faces) - len(f)
            v = np.asarray(repaired.vertices, dtype=np.float64)
            f = np.asarray(repaired.faces, dtype=np.int64)
            watertight = True
    volume: float | None = None
    inside_out = False
    parts: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    part_concavity: tuple[float, ...] = ()
    if watertight:
        parts, inside_out = _closed_parts(v, f)
        if len(parts) == 1:
            v, f = parts[0]
            volume = _signed_volume(v, f)
            parts = ()
        else:
            # several closed shells may overlap: the solid is their union, not the sum
            v = np.concatenate([p[0] for p in parts])
            offs = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
            f = np.concatenate([p[1] + o for p, o in zip(parts, offs)])
            volume = _union_volume(parts)
            if len(parts) <= MAX_PARTS:
                part_concavity = tuple(_part_concavity(pv, pf) for pv, pf in parts)
            else:
                parts = ()
    thickness = _thickness(hull)
    flat = bool(thickness <= FLAT_RELATIVE_THICKNESS * max(float(extent.max()), 1e-300))
    concavity = None
    if volume is not None and volume > 0.0 and not flat:
        concavity = hull_volume / volume
    max_depth = None
    if not watertight and not flat:
        # vertices alone can all lie on the hull (any extruded profile): test surface points
        pts = np.concatenate([v, v[f].mean(axis=1), sample_surface(v, f, 4096, np.random.default_rng(0))])
        max_depth = _max_depth_below_hull(pts, hull) / float(extent.max())
    return MeshAnalysis(
        v, f, watertight, volume, inside_out, hull, hull_volume, extent, flat, concavity, max_depth, filled,
        parts, part_concavity,
    )  # fmt: skip


def _closed_parts(v: np.ndarray, f: np.ndarray) -> tuple[tuple[tuple[np.ndarray, np.ndarray], ...], bool]:
    """Connected shells of a closed mesh, each wound outward; and whether any had to be flipped."""
    import trimesh

    tm = trimesh.Trimesh(v, f, process=False)
    labels = trimesh.graph.connected_component_labels(tm.face_adjacency, node_count=len(f))
    out, flipped = [], False
    for lab in range(int(labels.max()) + 1 if len(labels) else 0):
        pf = f[labels == lab]
        used, inv = np.unique(pf, return_inverse=True)
        pv, pf = v[used], inv.reshape(-1, 3).astype(np.int64)
        if _signed_volume(pv, pf) < 0.0:
            pf, flipped = pf[:, ::-1].copy(), True
        out.append((pv, pf))
    return tuple(out), flipped


def _union_volume(parts) -> float:
    """Volume of the union of closed shells (manifold3d), or their sum if it cannot be built."""
    import manifold3d

    solids = []
    for pv, pf in parts:
        m = manifold3d.Manifold(
            manifold3d.Mesh(np.ascontiguousarray(pv, np.float32), np.ascontiguousarray(pf, np.uint32))
        )
        if m.status() != manifold3d.Error.NoError or m.is_empty():
            return float(sum(_signed_volume(a, b) for a, b in parts))
        solids.append(m)
    return float(manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add).volume())


def _part_concavity(pv: np.ndarray, pf: np.ndarray) -> float:
    vol = _signed_volume(pv, pf)
    if len(np.unique(pv, axis=0)) < 4 or vol <= 0.0:
        return float("inf")
    try:
        return convex_hull(pv).volume / vol
    except ValueError:
        return float("inf")


def _fill_small_holes(tm):
    """A copy of ``tm`` with its triangle and quad holes filled, if that closes it.

    Only small repairs are accepted (at most ``max(4, 2 %)`` added faces): big openings are
    left to CoACD's own remeshing rather than guessed at.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        t = tm.copy()
        t.fill_holes()
        added = len(t.faces) - len(tm.faces)
        if not (t.is_watertight and t.is_winding_consistent) or added > max(4, int(0.02 * len(tm.faces))):
            return None
    return t


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    t = v[f]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def hull_planes(piece: ConvexPiece) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals ``(k, 3)`` and offsets ``(k,)`` of a hull's faces (``n·x <= d`` inside)."""
    t = piece.vertices[piece.faces]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 0.0
    n = n[ok] / norm[ok, None]
    d = np.einsum("ij,ij->i", n, t[ok, 0])
    return n, d


def _thickness(hull: ConvexPiece) -> float:
    """Mean thickness ``2 V / S`` of the hull [m] (a slab of thickness t gives t; 0 when flat)."""
    t = hull.vertices[hull.faces]
    area = 0.5 * float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())
    return 2.0 * hull.volume / area if area > 0.0 else 0.0


def _max_depth_below_hull(v: np.ndarray, hull: ConvexPiece) -> float:
    """Largest distance of a point inside the hull to the hull's boundary [m].

    At most ``_DEPTH_TEST_VERTICES`` points and ``_DEPTH_TEST_PLANES`` face planes (the largest)
    are used. Fewer planes bound a larger polytope, so the depth can only be over-estimated
    (towards "concave": a CoACD run rather than a wrong hull); the excess is tiny, e.g. 0.08 %
    of the radius for a sphere's hull cut to 4096 planes.
    """
    n, d = hull_planes(hull)
    if len(n) == 0:
        return 0.0
    if len(n) > _DEPTH_TEST_PLANES:
        t = hull.vertices[hull.faces]
        area = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
        area = area[area > 0.0]
        keep = np.sort(np.argsort(-area, kind="stable")[:_DEPTH_TEST_PLANES])
        n, d = n[keep], d[keep]
    step = max(1, -(-len(v) // _DEPTH_TEST_VERTICES))
    pts = v[::step]
    best = 0.0
    for i in range(0, len(pts), 2048):
        depth = (d[None, :] - pts[i : i + 2048] @ n.T).min(axis=1)
        best = max(best, float(depth.max()))
    return best


def simplify_to_cap(vertices: np.ndarray, faces: np.ndarray, face_cap: int) -> tuple[np.ndarray, np.ndarray]:
    """Quadric decimation (fast-simplification) down to about ``face_cap`` faces.

    Returns the input unchanged when it already has at most ``face_cap`` faces.
    """
    if len(faces) <= face_cap:
        return vertices, faces
    import fast_simplification

    v, f = fast_simplification.simplify(
        # copies: fast-simplification refuses read-only arrays (the model's meshes are read-only)
        np.array(vertices, dtype=np.float64, order="C", copy=True),
        np.array(faces, dtype=np.int32, order="C", copy=True),
        target_count=int(face_cap),
    )
    return np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int64)


def normalization(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre ``(3,)`` and scale of the bounding box, to map a mesh into the unit cube."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    scale = float((hi - lo).max())
    return 0.5 * (lo + hi), scale if scale > 0.0 else 1.0


def sample_surface(vertices: np.ndarray, faces: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``(count, 3) float`` points uniformly distributed over the triangles' area."""
    t = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    total = float(area.sum())
    if total <= 0.0 or count <= 0:
        return np.zeros((0, 3))
    idx = rng.choice(len(faces), size=count, p=area / total)
    r1 = np.sqrt(rng.random(count))
    r2 = rng.random(count)
    a, b, c = t[idx, 0], t[idx, 1], t[idx, 2]
    return (1.0 - r1)[:, None] * a + (r1 * (1.0 - r2))[:, None] * b + (r1 * r2)[:, None] * c


def canonical_piece(piece: ConvexPiece) -> ConvexPiece:
    """Round vertices to float32 and index them by first appearance in the faces.

    Pieces are written to binary STL (float32) and read back with :func:`index_triangles`,
    so a canonical piece survives an STL round trip bit for bit.
    """
    tris = np.asarray(piece.vertices, dtype=np.float32).astype(np.float64)[piece.faces]
    v, f = index_triangles(tris)
    return _frozen_piece(v, f)


def index_triangles(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shared-vertex form of a triangle soup.

    Args:
        triangles: ``(m, 3, 3) float`` corner coordinates.

    Returns:
        ``(n, 3) float`` vertices, numbered by first appearance of each exact coordinate
        triple, and ``(m, 3) int64`` faces.
    """
    flat = np.asarray(triangles, dtype=np.float64).reshape(-1, 3)
    uniq, first, inverse = np.unique(flat, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return uniq[order], rank[inverse.reshape(-1)].reshape(-1, 3)


def _frozen_piece(v: np.ndarray, f: np.ndarray) -> ConvexPiece:
    from setup_assist.model.types import frozen_array

    return ConvexPiece(frozen_array(v), frozen_array(f, np.int64))
