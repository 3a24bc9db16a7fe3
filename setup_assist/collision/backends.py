"""Narrow-phase backends behind one small interface: coal (default) and python-fcl.

Both answer the same two questions about a pair of :class:`~setup_assist.collision.shapes.Shape`:

* :meth:`Backend.collide_rel`: is shape ``b``, placed at ``(R, t)`` in shape ``a``'s frame,
  closer than ``margin`` to ``a``? Returns ``(hit, lower_bound)`` where ``lower_bound`` is a
  lower bound on their distance [m] when not hit (0.0 when the backend gives none).
* :meth:`Backend.distance`: signed distance (negative = penetration depth) and the closest
  points, for reports and error messages.

**Contact rule** (the same for both backends, so they classify alike): a pair is in collision
when its shapes are closer than :data:`CONTACT_TOLERANCE` (1 µm). Touching counts. coal
implements it with ``security_margin``; python-fcl with ``collide`` and, when that says free,
a distance query. Without the tolerance, a 1e-5 m interpenetration or an exact face-to-face
contact (hulls of links that touch by construction) flips between backends and runs.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from setup_assist.choices import BACKENDS
from setup_assist.collision.shapes import CollisionSetupError, Shape

#: Shapes closer than this [m] are in collision (touching counts); see the module docstring.
CONTACT_TOLERANCE = 1e-6


class Backend(Protocol):
    """What the engine needs from a collision library."""

    name: str

    def make(self, shape: Shape) -> Any:
        """Build the library geometry for ``shape`` (in the shape frame)."""

    def collide_rel(self, ga: Any, gb: Any, R: np.ndarray, t: np.ndarray, margin: float) -> tuple[bool, float]:
        """Whether ``gb`` at ``(R (3, 3), t (3,))`` in ``ga``'s frame is closer than ``margin``.

        Returns:
            ``(hit, lower_bound)``; ``lower_bound`` [m] bounds the distance from below when not hit.
        """

    def last_axis(self) -> np.ndarray | None:
        """Unit separating axis (``a``'s frame, pointing from ``a`` to ``b``) of the last free
        :meth:`collide_rel`, or None. Only a hint: the engine verifies every axis exactly."""

    def distance(self, ga: Any, Ta: np.ndarray, gb: Any, Tb: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Signed distance of ``ga`` at ``Ta (4, 4)`` and ``gb`` at ``Tb``, and the closest points (world)."""


def make_backend(name: str) -> Backend:
    """``coal`` or ``fcl`` (python-fcl).

    Raises:
        CollisionSetupError: unknown name or library not installed.
    """
    if name == "coal":
        return CoalBackend()
    if name == "fcl":
        return FclBackend()
    raise CollisionSetupError(f"unknown collision backend '{name}'; choose one of {', '.join(BACKENDS)}")


_COAL_SETTLED = False


def _settle_coal(coal: Any) -> None:
    """Make coal's distance answers independent of the queries a process ran before.

    Measured with coal 3.0.3: the very first distance query of a process leaves state behind
    that shifts later answers in the last digits (a box pair 44 mm apart: 0.04399999999745 m
    when it is the first query, 0.044000000000000004 after a search on other shapes). That is
    harmless for one answer but not for the targeted search, whose path follows those digits:
    the number of evaluations for a pair depended on which pairs its process had searched
    first, so ``--jobs 1`` and ``--jobs 2`` (and different Dask workers) wrote different
    ``falsify_evaluations``. One fixed first query in every process, before any other, makes
    every later answer the same whatever came before (tested: tests/collision/test_backends.py).
    """
    global _COAL_SETTLED
    if _COAL_SETTLED:
        return
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    coal.distance(
        coal.Box(0.1, 0.1, 0.1),
        coal.Transform3s(),
        coal.Box(0.1, 0.1, 0.1),
        coal.Transform3s(np.eye(3), np.array([0.3, 0.0, 0.0])),
        req,
        coal.DistanceResult(),
    )
    _COAL_SETTLED = True


class CoalBackend:
    """coal (the successor of hpp-fcl) through its Python bindings."""

    name = "coal"

    def __init__(self) -> None:
        try:
            import coal
        except ImportError as e:  # pragma: no cover - coal is a hard dependency
            raise CollisionSetupError("the coal backend needs the 'coal' package: pip install coal") from e
        _settle_coal(coal)
        self._coal = coal
        self._identity = coal.Transform3s()
        self._res = coal.CollisionResult()
        self._reqs: dict[float, Any] = {}
        self._dreq = coal.DistanceRequest()  # configuration only: safe to share between queries
        self._dreq.enable_signed_distance = True
        # Poses handed to coal, refilled per query (like ``_res``: one query at a time per backend).
        # Setting a transform's rotation and translation costs 0.6 us, building one 3 us: the
        # targeted search's distance query went from 12.6 to 7 us on tiago (the values are the same).
        self._tf = (coal.Transform3s(), coal.Transform3s())

    def _request(self, margin: float) -> Any:
        req = self._reqs.get(margin)
        if req is None:
            req = self._coal.CollisionRequest()
            req.security_margin = float(margin)
            req.num_max_contacts = 1
            self._reqs[margin] = req
        return req

    def make(self, shape: Shape) -> Any:
        """Build a coal geometry."""
        coal = self._coal
        k = shape.kind
        if k == "box":
            return coal.Box(*shape.size)
        if k == "sphere":
            return coal.Sphere(shape.size[0])
        if k == "cylinder":
            return coal.Cylinder(shape.size[0], shape.size[1])
        if k == "capsule":
            return coal.Capsule(shape.size[0], shape.size[1])
        if k == "convex":
            pts = coal.StdVec_Vec3s()
            for v in np.asarray(shape.vertices, dtype=np.float64):
                pts.append(v)
            return coal.Convex.convexHull(pts, False, None)
        if k == "mesh":
            b = coal.BVHModelOBBRSS()
            b.beginModel(len(shape.faces), len(shape.vertices))
            b.addVertices(np.ascontiguousarray(shape.vertices, dtype=np.float64))
            b.addTriangles(np.ascontiguousarray(shape.faces, dtype=np.int64))
            b.endModel()
            return b
        raise CollisionSetupError(f"coal backend: unsupported shape kind '{k}'")

    def collide_rel(self, ga: Any, gb: Any, R: np.ndarray, t: np.ndarray, margin: float) -> tuple[bool, float]:
        """See :meth:`Backend.collide_rel`."""
        res = self._res
        res.clear()
        tf = self._tf[1]
        tf.setRotation(R)
        tf.setTranslation(t)
        hit = self._coal.collide(ga, self._identity, gb, tf, self._request(margin), res) > 0
        if hit:
            return True, 0.0
        lb = res.distance_lower_bound + margin  # coal reports the bound relative to the margin
        return False, lb if lb > 0.0 and np.isfinite(lb) else 0.0

    def last_axis(self) -> np.ndarray | None:
        """GJK's last direction (``p_a - p_b`` in ``a``'s frame), negated and normalised."""
        g = np.asarray(self._res.cached_gjk_guess, dtype=np.float64)
        n = float(np.sqrt(g @ g))
        return -g / n if n > 1e-12 else None

    def distance(self, ga: Any, Ta: np.ndarray, gb: Any, Tb: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """See :meth:`Backend.distance`."""
        coal = self._coal
        res = coal.DistanceResult()
        tfa, tfb = self._tf
        Ta, Tb = np.asarray(Ta, dtype=np.float64), np.asarray(Tb, dtype=np.float64)
        tfa.setRotation(Ta[:3, :3])
        tfa.setTranslation(Ta[:3, 3])
        tfb.setRotation(Tb[:3, :3])
        tfb.setTranslation(Tb[:3, 3])
        coal.distance(ga, tfa, gb, tfb, self._dreq, res)
        return float(res.min_distance), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())

    def distances_posed(self, ga: list, Ta: np.ndarray, gb: list, Tb: np.ndarray) -> list[tuple]:
        """``[distance(ga[i], Ta[i], gb[i], Tb[i]) ...]`` for ``Ta``/``Tb`` ``(m, 4, 4)``, in order.

        The same coal queries with the same inputs (rotations and translations are copied, not
        computed), so the same answers bit for bit (tested: tests/collision/test_search_exact.py);
        about 2 us less per query than :meth:`distance` (the targeted search's narrow phase):
        the poses are sliced into contiguous arrays once per call, the wrapper's lookups and
        copies are made once, and coal's fresh nearest-point arrays are returned as they are.
        """
        coal = self._coal
        dist, result, req = coal.distance, coal.DistanceResult, self._dreq
        tfa, tfb = self._tf
        Ta, Tb = np.asarray(Ta, dtype=np.float64), np.asarray(Tb, dtype=np.float64)
        Ra, ta = np.ascontiguousarray(Ta[:, :3, :3]), np.ascontiguousarray(Ta[:, :3, 3])
        Rb, tb = np.ascontiguousarray(Tb[:, :3, :3]), np.ascontiguousarray(Tb[:, :3, 3])
        set_ra, set_ta, set_rb, set_tb = tfa.setRotation, tfa.setTranslation, tfb.setRotation, tfb.setTranslation
        out = []
        for a, ra, pa, b, rb, pb in zip(ga, Ra, ta, gb, Rb, tb):
            res = result()
            set_ra(ra)
            set_ta(pa)
            set_rb(rb)
            set_tb(pb)
            dist(a, tfa, b, tfb, req, res)
            out.append((float(res.min_distance), res.getNearestPoint1(), res.getNearestPoint2()))
        return out


class FclBackend:
    """python-fcl (FCL 0.7)."""

    name = "fcl"

    def __init__(self) -> None:
        try:
            import fcl
        except ImportError as e:
            raise CollisionSetupError("the fcl backend needs python-fcl: pip install python-fcl") from e
        self._fcl = fcl
        self._req = fcl.CollisionRequest(num_max_contacts=1, enable_contact=False)
        self._dreq = fcl.DistanceRequest(enable_nearest_points=True)
        self._last: np.ndarray | None = None

    def make(self, shape: Shape) -> Any:
        """Build two fcl collision objects: one fixed at identity, one to move."""
        fcl = self._fcl
        k = shape.kind

        def geom() -> Any:
            if k == "box":
                return fcl.Box(*shape.size)
            if k == "sphere":
                return fcl.Sphere(shape.size[0])
            if k == "cylinder":
                return fcl.Cylinder(shape.size[0], shape.size[1])
            if k == "capsule":
                return fcl.Capsule(shape.size[0], shape.size[1])
            v = np.ascontiguousarray(shape.vertices, dtype=np.float64)
            f = np.ascontiguousarray(shape.faces, dtype=np.int64)
            if k == "convex":
                flat = np.hstack([np.full((len(f), 1), 3, dtype=np.int64), f]).ravel()
                return fcl.Convex(v, len(f), flat)
            if k == "mesh":
                m = fcl.BVHModel()
                m.beginModel(len(v), len(f))
                m.addSubModel(v, f)
                m.endModel()
                return m
            raise CollisionSetupError(f"fcl backend: unsupported shape kind '{k}'")

        return (fcl.CollisionObject(geom(), fcl.Transform()), fcl.CollisionObject(geom(), fcl.Transform()))

    def collide_rel(self, ga: Any, gb: Any, R: np.ndarray, t: np.ndarray, margin: float) -> tuple[bool, float]:
        """See :meth:`Backend.collide_rel` (a distance query decides the margin band)."""
        fcl = self._fcl
        oa, ob = ga[0], gb[1]
        ob.setTransform(fcl.Transform(R, t))
        res = fcl.CollisionResult()
        self._last = None
        if fcl.collide(oa, ob, self._req, res) > 0:
            return True, 0.0
        if margin > 0.0:
            dres = fcl.DistanceResult()
            d = fcl.distance(oa, ob, self._dreq, dres)
            if d < margin:
                return True, 0.0
            self._last = np.asarray(dres.nearest_points[1], float) - np.asarray(dres.nearest_points[0], float)
            return False, max(float(d), 0.0)
        return False, 0.0

    def last_axis(self) -> np.ndarray | None:
        """From the closest points of the last distance query (``a`` sits at the identity)."""
        if self._last is None:
            return None
        n = float(np.sqrt(self._last @ self._last))
        return self._last / n if n > 1e-12 else None

    def distance(self, ga: Any, Ta: np.ndarray, gb: Any, Tb: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """See :meth:`Backend.distance`; penetration depth from a contact query."""
        fcl = self._fcl
        oa, ob = ga[0], gb[1]
        Ta, Tb = np.asarray(Ta, float), np.asarray(Tb, float)
        oa.setTransform(fcl.Transform(Ta[:3, :3], Ta[:3, 3]))
        ob.setTransform(fcl.Transform(Tb[:3, :3], Tb[:3, 3]))
        try:
            res = fcl.CollisionResult()
            req = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
            if fcl.collide(oa, ob, req, res) > 0 and res.contacts:
                c = res.contacts[0]
                p = np.array(c.pos, dtype=float)
                return -float(c.penetration_depth), p, p
            dres = fcl.DistanceResult()
            d = fcl.distance(oa, ob, fcl.DistanceRequest(enable_nearest_points=True), dres)
            return float(d), np.array(dres.nearest_points[0]), np.array(dres.nearest_points[1])
        finally:
            oa.setTransform(fcl.Transform())
