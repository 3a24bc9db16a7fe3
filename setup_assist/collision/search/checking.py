"""The targeted search's view of the collision stage: batch collisions and one pair's distance.

The search (and the audit) asks two questions about a fixed list of link pairs on one geometry:

* ``collide(q (n, n_dof)) -> (n, n_pairs) bool``: answered by the collision stage's
  :class:`~setup_assist.collision.checker.Checker` (:func:`~setup_assist.collision.checker.build_checker`);
* ``distance_link_poses(T1, T2, k) -> PairDistance``: the signed distance of pair ``k`` with
  its two links placed at ``T1``/``T2`` in any common frame. The targeted search computes only
  the path's kinematics (:mod:`.kinpath`), so it needs the distance from link poses rather
  than from a full configuration. The stage's ``Checker.distance(q, k)`` runs the whole
  robot's FK per call (about 4x the cost on the panda); until it offers a pose-based variant,
  :class:`_PoseDistance` computes it from the *same* pieces: the stage checker's own shapes
  and backend geometries (built once) and ``Backend.distance``.

Pairs keep the caller's order and orientation here (the stage's checker sorts them).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from setup_assist.collision.checker import CheckerOptions, build_checker
from setup_assist.model import RobotModel


@dataclass(frozen=True, slots=True)
class PairDistance:
    """Signed distance of one link pair in one configuration.

    Attributes:
        distance: [m] negative = penetration depth (0 for overlapping triangle meshes, whose
            depth the backends do not measure).
        element1, element2: Labels of the closest (or colliding) shapes of ``link1`` /
            ``link2``, e.g. ``link3[0]:hull``.
        point1, point2: ``(3,)`` closest points on ``link1`` / ``link2`` [m], in the frame
            of the poses given (the root frame for :meth:`PairChecker.distance`).
    """

    distance: float
    element1: str
    element2: str
    point1: np.ndarray
    point2: np.ndarray


class _PoseDistance:
    """Distances between two links' shapes placed at given link poses (stage shapes + backend)."""

    def __init__(self, shapes: list, geoms: list, backend: Any, links: set[str]):
        """``shapes`` and their backend ``geoms`` (the stage checker's own: no second build)."""
        self.backend = backend
        self.by_link: dict[str, list[tuple[Any, Any, np.ndarray | None]]] = {}
        for s, g in zip(shapes, geoms):
            if s.body in links:
                o = np.asarray(s.origin, dtype=np.float64)
                self.by_link.setdefault(s.body, []).append((s, g, None if np.array_equal(o, np.eye(4)) else o))

    def n_elements(self, link: str) -> int:
        return len(self.by_link.get(link, []))

    def distance(
        self, link1: str, link2: str, T1: np.ndarray, T2: np.ndarray, element: tuple[int, int] | None = None
    ) -> PairDistance:
        la, lb = self.by_link.get(link1, []), self.by_link.get(link2, [])
        if element is not None:
            la, lb = [la[element[0]]], [lb[element[1]]]
        placed = [(sb, gb, T2 if ob is None else T2 @ ob) for sb, gb, ob in lb]  # an identity origin costs nothing
        best = None
        for sa, ga, oa in la:
            Ta = T1 if oa is None else T1 @ oa
            for sb, gb, Tb in placed:
                d, p1, p2 = self.backend.distance(ga, Ta, gb, Tb)
                if best is None or d < best.distance:
                    best = PairDistance(float(d), sa.label, sb.label, np.asarray(p1), np.asarray(p2))
        if best is None:
            raise ValueError(f"pair ({link1}, {link2}) has no shapes")
        return best

    def distances(self, queries: list[tuple[str, str, np.ndarray, np.ndarray, tuple[int, int] | None]]) -> list[tuple]:
        """``(distance, point1, point2)`` of :meth:`distance` for each ``(link1, link2, T1, T2, element)``.

        The same backend queries in the same order and the same choice of the closest shape
        pair (the first strictly smallest), without building a :class:`PairDistance` per query.
        """
        dist = self.backend.distance
        by_link = self.by_link
        out = []
        for link1, link2, T1, T2, element in queries:
            la, lb = by_link.get(link1, []), by_link.get(link2, [])
            if element is not None:
                la, lb = [la[element[0]]], [lb[element[1]]]
            placed = [(gb, T2 if ob is None else T2 @ ob) for _, gb, ob in lb]
            best = None
            for _, ga, oa in la:
                Ta = T1 if oa is None else T1 @ oa
                for gb, Tb in placed:
                    d, p1, p2 = dist(ga, Ta, gb, Tb)
                    if best is None or d < best[0]:
                        best = (float(d), p1, p2)
            if best is None:
                raise ValueError(f"pair ({link1}, {link2}) has no shapes")
            out.append(best)
        return out


class PairChecker:
    """Collision and distance queries on ``pairs`` (caller's order) on one geometry.

    Args:
        model: The robot (meshes loaded).
        geometry: ``mesh``, ``hull`` or ``decomposed``.
        backend: ``coal`` or ``fcl``.
        pairs: Link pairs, both links with collision geometry, no duplicates.
        decomposition: For ``decomposed``.
    """

    def __init__(
        self, model: RobotModel, geometry: str, backend: str, pairs: list[tuple[str, str]], decomposition: Any = None
    ):
        self.pairs = tuple((str(a), str(b)) for a, b in pairs)
        self.geometry = geometry
        self._chk = build_checker(model, CheckerOptions(geometry, backend, decomposition), pairs=list(self.pairs))
        index = {p: i for i, p in enumerate(self._chk.pairs)}
        try:
            self._cols = np.array([index[(a, b) if a < b else (b, a)] for a, b in self.pairs], dtype=np.int64)
        except KeyError as e:
            raise ValueError(f"pair {e.args[0]} has no usable collision geometry") from None
        eng = self._chk._engine
        self._dist = _PoseDistance(eng.shapes, eng.geoms, eng.backend, {x for p in self.pairs for x in p})
        self._kin = self._chk.kin
        self._link_index = {n: i for i, n in enumerate(self._kin.link_names)}

    def collide(self, q: np.ndarray, only: Any = None) -> np.ndarray:
        """``(n, n_dof)`` → ``(n, n_pairs) bool`` in this checker's pair order.

        ``only``: indices into :attr:`pairs`: check just those (columns in that order).
        """
        q = np.asarray(q, dtype=np.float64)
        q = q if q.ndim == 2 else q.reshape(1, -1)
        if only is not None:
            return self._chk.collide(q, self._cols[np.asarray(only, dtype=np.int64)])
        return self._chk.collide(q)[:, self._cols]

    def element_pairs(self, pair_index: int) -> list[tuple[int, int]]:
        """``(i, j)`` of every shape pair of pair ``pair_index`` (shape ``i`` of link1, ``j`` of link2)."""
        a, b = self.pairs[pair_index]
        return [(i, j) for i in range(self._dist.n_elements(a)) for j in range(self._dist.n_elements(b))]

    def distance_link_poses(
        self, T1: np.ndarray, T2: np.ndarray, pair_index: int, element: tuple[int, int] | None = None
    ) -> PairDistance:
        """Pair ``pair_index`` with ``link1`` at ``T1`` and ``link2`` at ``T2`` ``(4, 4)`` (common frame).

        ``element=(i, j)`` restricts it to one shape pair (see :meth:`element_pairs`).
        """
        a, b = self.pairs[pair_index]
        return self._dist.distance(a, b, T1, T2, element)

    def distances_link_poses(
        self, queries: list[tuple[np.ndarray, np.ndarray, int, tuple[int, int] | None]]
    ) -> list[tuple]:
        """``(distance, point1, point2)`` of :meth:`distance_link_poses` for each ``(T1, T2, pair_index, element)``.

        The same numbers (the same backend queries), many at once: the lockstep search's
        narrow phase (:mod:`.lockstep`).
        """
        pairs = self.pairs
        return self._dist.distances([(*pairs[k], T1, T2, e) for T1, T2, k, e in queries])

    def distance(self, q: np.ndarray, pair_index: int) -> PairDistance:
        """Pair ``pair_index`` at configuration ``q`` ``(n_dof,)``; points in the root frame."""
        T = self._kin.forward(np.asarray(q, dtype=np.float64))
        a, b = self.pairs[pair_index]
        return self._dist.distance(a, b, T[self._link_index[a]], T[self._link_index[b]])


def make_checker(
    model: RobotModel, geometry: str, backend: str, pairs: list[tuple[str, str]], decomposition: Any = None
) -> PairChecker:
    """An :class:`PairChecker` for ``pairs`` on ``geometry``."""
    return PairChecker(model, geometry, backend, pairs, decomposition)


class LazyChecker:
    """A checker built on first use (the mesh BVHs cost more than a search that finds nothing)."""

    def __init__(self, build: Callable[[], Any]) -> None:
        self._build = build
        self._chk: Any = None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if self._chk is None:
            self._chk = self._build()
        return getattr(self._chk, name)
