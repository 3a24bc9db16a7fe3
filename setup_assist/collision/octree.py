"""Robot (and attached shapes) against an occupancy octree, and the point-cloud self filter.

Two pieces of MoveIt's perception pipeline that need the robot's collision shapes, so they live
in the collision layer (the runtime's :mod:`setup_assist.runtime.octomap` builds the map):

- :func:`contained` is the self filter of ``point_containment_filter::ShapeMask``: which cloud
  points lie inside a robot link's collision shape grown by ``padding_scale`` and
  ``padding_offset``. As MoveIt's ``bodies`` do, meshes are taken as their convex hull; a
  shape is scaled about its centre and then offset outward by the padding (box, sphere and
  cylinder exactly; a hull by moving each face plane out by ``padding`` after scaling).
- :class:`OctreeCollider` checks configurations against coal's ``OcTree`` (coal is built with
  octomap), the same geometry MoveIt's FCL world collision sees for the ``<octomap>`` object.
  Occupied voxel centres go into a k-d tree first, so a link whose bounding sphere is farther
  than its radius plus half a voxel diagonal from every occupied voxel costs no narrow phase.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from setup_assist.collision.backends import CONTACT_TOLERANCE, CoalBackend
from setup_assist.collision.shapes import Shape, robot_shapes
from setup_assist.model.kinematics import Kinematics


@dataclass(frozen=True)
class OctreeHit:
    """A shape in collision with the octree.

    Attributes:
        body: The link (or attached object id) whose shape collides.
        label: The shape's label.
        point: ``(3,)`` a contact point, planning frame [m].
        attached: The shape belongs to an attached object.
    """

    body: str
    label: str
    point: np.ndarray
    attached: bool = False


def _shape_poses(kin: Kinematics, link_idx: np.ndarray, origins: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``(n, m, 4, 4)`` poses of ``m`` shapes (link ``link_idx[k]``, ``origins[k]`` in it)."""
    T = kin.forward(np.atleast_2d(Q))  # (n, n_links, 4, 4)
    return np.einsum("nkij,kjl->nkil", T[:, link_idx], origins)


class OctreeCollider:
    """Collision of robot links (and shapes attached to links) with occupied octree cells.

    Args:
        model: The robot.
        centers: ``(m, 3)`` occupied voxel centres, planning frame [m].
        resolution: Voxel edge [m].
        geometry: Robot geometry mode (``mesh``, ``hull``, ``decomposed``).
        padding: Extra clearance [m] (the runtime's ``--padding``).
        attached: ``(link, Shape)`` pairs; each ``Shape.origin`` is in the link's frame and
            ``Shape.body`` is the attached object's id.
        decomposition: For ``decomposed`` geometry.
    """

    def __init__(
        self,
        model,
        centers: np.ndarray,
        resolution: float,
        *,
        geometry: str = "mesh",
        padding: float = 0.0,
        attached: Sequence[tuple[str, Shape]] = (),
        decomposition=None,
    ) -> None:
        import coal
        from scipy.spatial import cKDTree

        self.kin = Kinematics.from_model(model)
        self.resolution = float(resolution)
        self.padding = float(padding)
        self.centers = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
        shapes, _ = robot_shapes(model, geometry, decomposition)
        li = {n: i for i, n in enumerate(self.kin.link_names)}
        self.shapes: list[Shape] = list(shapes) + [s for _, s in attached]
        self._n_robot = len(shapes)
        self._link = np.array([li[s.body] for s in shapes] + [li[ln] for ln, _ in attached], dtype=np.int64)
        self._origins = np.array([np.asarray(s.origin, float) for s in self.shapes]).reshape(-1, 4, 4)
        self._sc = np.array([np.asarray(s.sphere_center, float) for s in self.shapes]).reshape(-1, 3)
        half_diag = 0.5 * np.sqrt(3.0) * self.resolution
        self._reach = np.array([s.sphere_radius for s in self.shapes]) + half_diag + self.padding + CONTACT_TOLERANCE
        self._tree = cKDTree(self.centers) if len(self.centers) else None
        self._octree = coal.makeOctree(self.centers, self.resolution) if len(self.centers) else None
        backend = CoalBackend()
        self._geoms = [backend.make(s) for s in self.shapes]
        self._coal = coal
        self._req = coal.CollisionRequest()
        self._req.security_margin = self.padding + CONTACT_TOLERANCE
        self._req.num_max_contacts = 1
        self._identity = coal.Transform3s()
        self.n_cells = len(self.centers)

    def _candidates(self, P: np.ndarray) -> np.ndarray:
        """``(n, m) bool``: shapes whose bounding sphere reaches an occupied voxel centre."""
        n, m = P.shape[:2]
        if self._tree is None or m == 0:
            return np.zeros((n, m), dtype=bool)
        c = np.einsum("nkij,kj->nki", P[:, :, :3, :3], self._sc) + P[:, :, :3, 3]
        d, _ = self._tree.query(c.reshape(-1, 3), k=1, distance_upper_bound=float(self._reach.max()))
        return d.reshape(n, m) <= self._reach[None, :]

    def _collide(self, k: int, T: np.ndarray):
        res = self._coal.CollisionResult()
        tf = self._coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))
        if self._coal.collide(self._geoms[k], tf, self._octree, self._identity, self._req, res) > 0:
            return res
        return None

    def hits(self, Q: np.ndarray) -> np.ndarray:
        """``(n,) bool``: some shape of the configuration collides with an occupied cell."""
        Q = np.atleast_2d(np.asarray(Q, dtype=np.float64))
        out = np.zeros(len(Q), dtype=bool)
        if self._octree is None or not self.shapes:
            return out
        P = _shape_poses(self.kin, self._link, self._origins, Q)
        cand = self._candidates(P)
        for i in np.flatnonzero(cand.any(axis=1)):
            for k in np.flatnonzero(cand[i]):
                if self._collide(int(k), P[i, k]) is not None:
                    out[i] = True
                    break
        return out

    def colliding(self, q: np.ndarray) -> list[OctreeHit]:
        """Every shape of configuration ``q`` in collision, with a contact point."""
        if self._octree is None or not self.shapes:
            return []
        P = _shape_poses(self.kin, self._link, self._origins, np.asarray(q, dtype=np.float64)[None])
        cand = self._candidates(P)[0]
        out = []
        for k in np.flatnonzero(cand):
            res = self._collide(int(k), P[0, k])
            if res is not None:
                s = self.shapes[int(k)]
                pt = np.array(res.getContacts()[0].pos) if res.numContacts() else P[0, k, :3, 3]
                out.append(OctreeHit(s.body, s.label, pt, attached=int(k) >= self._n_robot))
        return out

    def describe(self, q: np.ndarray) -> list[str]:
        """``link L collides with the octomap near (x, y, z)``, one line per colliding body."""
        out, seen = [], set()
        for h in self.colliding(q):
            if h.body in seen:
                continue
            seen.add(h.body)
            what = f"attached object '{h.body}'" if h.attached else f"link {h.body}"
            x, y, z = (float(v) for v in h.point)
            out.append(f"{what} collides with the octomap near ({x:.3f}, {y:.3f}, {z:.3f})")
        return out


def contained(
    model,
    q: np.ndarray,
    points: np.ndarray,
    *,
    scale: float,
    padding: float,
    extra: Sequence[tuple[str | None, Shape]] = (),
) -> np.ndarray:
    """``(n,) bool``: which ``points`` (planning frame) lie inside a padded robot shape at ``q``.

    Args:
        model: The robot.
        q: ``(n_dof,)`` configuration the robot is seen at (the start state).
        points: ``(n, 3)``.
        scale: ``padding_scale`` (multiplies each shape's dimensions about its centre).
        padding: ``padding_offset`` [m], added after scaling.
        extra: More shapes to filter: ``(link, Shape)`` with the origin in the link's frame
            (attached objects), or ``(None, Shape)`` with the origin in the planning frame
            (world objects, which MoveIt also excludes from the octomap).
    """
    kin = Kinematics.from_model(model)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    inside = np.zeros(len(pts), dtype=bool)
    if not len(pts):
        return inside
    shapes, _ = robot_shapes(model, "hull")  # MoveIt's bodies take a mesh as its convex hull
    T = kin.forward(np.asarray(q, dtype=np.float64)[None])[0]
    li = {n: i for i, n in enumerate(kin.link_names)}
    posed = [(T[li[s.body]] @ np.asarray(s.origin, float), s) for s in shapes]
    for link, s in extra:
        base = T[li[link]] if link is not None else np.eye(4)
        posed.append((base @ np.asarray(s.origin, float), s))
    for P, s in posed:
        c = P[:3, :3] @ np.asarray(s.sphere_center, float) + P[:3, 3]
        r = s.sphere_radius * scale + padding
        near = np.flatnonzero(np.einsum("ij,ij->i", pts - c, pts - c) <= r * r)
        near = near[~inside[near]]
        if not len(near):
            continue
        local = (pts[near] - P[:3, 3]) @ P[:3, :3]  # into the shape frame
        inside[near[_inside_shape(s, local, scale, padding)]] = True
    return inside


def _inside_shape(s: Shape, p: np.ndarray, scale: float, pad: float) -> np.ndarray:
    """Containment of shape-frame points ``p`` in ``s`` scaled by ``scale`` then grown by ``pad``."""
    if s.kind == "box":
        h = np.asarray(s.size, float) / 2.0 * scale + pad
        return np.all(np.abs(p) <= h, axis=1)
    if s.kind == "sphere":
        r = s.size[0] * scale + pad
        return np.einsum("ij,ij->i", p, p) <= r * r
    if s.kind in ("cylinder", "capsule"):
        r, hz = s.size[0] * scale + pad, s.size[1] / 2.0 * scale + pad
        if s.kind == "capsule":
            z = np.clip(p[:, 2], -s.size[1] / 2.0 * scale, s.size[1] / 2.0 * scale)
            d = p - np.c_[np.zeros(len(p)), np.zeros(len(p)), z]
            return np.einsum("ij,ij->i", d, d) <= r * r
        return (p[:, 0] ** 2 + p[:, 1] ** 2 <= r * r) & (np.abs(p[:, 2]) <= hz)
    v = np.asarray(s.vertices, float)
    f = np.asarray(s.faces, np.int64)
    if not len(v) or not len(f):
        return np.zeros(len(p), dtype=bool)
    c = v.mean(axis=0)
    nrm = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    ln = np.linalg.norm(nrm, axis=1)
    ok = ln > 1e-15
    nrm, f = nrm[ok] / ln[ok, None], f[ok]
    d = np.einsum("ij,ij->i", nrm, v[f[:, 0]] - c)
    flip = d < 0
    nrm[flip], d[flip] = -nrm[flip], -d[flip]
    return np.all((p - c) @ nrm.T <= d * scale + pad, axis=1)


__all__ = ["OctreeCollider", "OctreeHit", "contained"]
