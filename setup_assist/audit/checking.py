"""The audit's view of the collision stage's checker: batch collisions and one pair's distance.

The audit needs two queries on a fixed set of link pairs, on a chosen geometry:
``collide(q (n, n_dof)) -> (n, n_pairs) bool`` and ``distance(q (n_dof,), pair) -> PairDistance``.
The collision stage provides them as :func:`setup_assist.collision.build_checker`; until it does,
:class:`_EngineChecker` builds them from the same pieces (the stage's shapes, vectorized
:class:`~setup_assist.collision.engine.Engine` and backends) so there is still only one
collision engine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from setup_assist.model import RobotModel


@dataclass(frozen=True, slots=True)
class PairDistance:
    """Signed distance of one link pair in one configuration.

    Attributes:
        distance: [m] negative = penetration depth (0 for overlapping triangle meshes, whose
            depth the backends do not measure).
        element1, element2: Labels of the closest (or colliding) shapes, e.g. ``link3[0]:hull``.
        point1, point2: ``(3,)`` closest points in the root frame [m].
    """

    distance: float
    element1: str
    element2: str
    point1: np.ndarray
    point2: np.ndarray


class PairChecker(Protocol):
    """What the audit uses (the collision stage's ``Checker``)."""

    pairs: Any

    def collide(self, q: np.ndarray) -> np.ndarray:
        """``(n, n_dof)`` → ``(n, n_pairs) bool``."""

    def distance(self, q: np.ndarray, pair_index: int) -> Any:
        """Signed distance of pair ``pair_index`` at ``q`` ``(n_dof,)``."""


def make_checker(
    model: RobotModel, geometry: str, backend: str, pairs: list[tuple[str, str]], decomposition: Any = None
) -> PairChecker:
    """A checker of ``pairs`` on ``geometry``: the collision stage's if it has one, else the adapter."""
    try:
        from setup_assist.collision import CheckerOptions, build_checker  # type: ignore[attr-defined]
    except ImportError:
        return _EngineChecker(model, geometry, backend, pairs, decomposition)
    kw: dict[str, Any] = {"geometry": geometry, "backend": backend}
    if decomposition is not None:
        kw["decomposition"] = decomposition
    return build_checker(model, CheckerOptions(**kw), pairs=list(pairs))


class _EngineChecker:
    """Collision and distance queries on ``pairs`` built from the collision stage's engine."""

    def __init__(
        self, model: RobotModel, geometry: str, backend: str, pairs: list[tuple[str, str]], decomposition: Any = None
    ):
        from setup_assist.collision.backends import CONTACT_TOLERANCE, make_backend
        from setup_assist.collision.engine import Engine
        from setup_assist.collision.shapes import robot_shapes
        from setup_assist.model.kinematics import Kinematics

        shapes, _ = robot_shapes(model, geometry, decomposition)
        kin = Kinematics.from_model(model)
        idx = {n: i for i, n in enumerate(kin.link_names)}
        self.pairs = tuple(tuple(p) for p in pairs)
        self._backend = make_backend(backend)
        self._engine = Engine(
            kin,
            shapes,
            np.array([idx[s.body] for s in shapes], dtype=np.int64),
            np.array([(idx[a], idx[b]) for a, b in self.pairs], dtype=np.int64).reshape(-1, 2),
            np.full(len(self.pairs), CONTACT_TOLERANCE),
            self._backend,
        )
        by_body: dict[str, list[int]] = {}
        for i, s in enumerate(shapes):
            by_body.setdefault(s.body, []).append(i)
        self._shape_pairs = [[(x, y) for x in by_body.get(a, []) for y in by_body.get(b, [])] for a, b in self.pairs]
        self._shapes = shapes

    def collide(self, q: np.ndarray) -> np.ndarray:
        """``(n, n_dof)`` → ``(n, n_pairs) bool`` (contact tolerance of the collision stage)."""
        hits, _ = self._engine.evaluate(np.asarray(q, dtype=np.float64).reshape(-1, self._engine.kin.n_dof))
        return hits

    def distance(self, q: np.ndarray, pair_index: int) -> PairDistance:
        """Smallest signed distance over the pair's shape pairs at ``q`` ``(n_dof,)`` (root frame)."""
        eng = self._engine
        T = eng.body_poses(np.asarray(q, dtype=np.float64)[None, :])[0]
        i, j = eng.pairs[pair_index]
        return self.distance_link_poses(T[i], T[j], pair_index)

    def distance_link_poses(self, T1: np.ndarray, T2: np.ndarray, pair_index: int) -> PairDistance:
        """Like :meth:`distance`, with the two links placed at ``T1``, ``T2`` ``(4, 4)`` (any common frame)."""
        sp = self._shape_pairs[pair_index]
        geoms, shapes = self._engine.geoms, self._shapes
        best = None
        for a, b in sp:
            d, p1, p2 = self._backend.distance(geoms[a], T1 @ shapes[a].origin, geoms[b], T2 @ shapes[b].origin)
            if best is None or d < best.distance:
                best = PairDistance(float(d), shapes[a].label, shapes[b].label, p1, p2)
        if best is None:
            raise ValueError(f"pair {self.pairs[pair_index]} has no shapes")
        return best
