"""The package's start state off the collision, when MoveIt's default state collides under the ACM.

``generate`` infers a ``home`` pose per group from MoveIt's default state (every joint at 0, or
its range's midpoint when 0 is outside the limits), and ``initial_positions.yaml`` (where the
demo's ros2_control hardware starts) follows ``home``. Once the ACM keeps a Default pair
enabled because disabling it would hide collisions elsewhere (docs/collisions.md), that state
is in collision by definition, and a named pose must be collision-free. :func:`place_start_state`
then finds a *start state* close to the default state that is collision-free, with a margin,
under the final ACM on the pose geometry (the meshes, as MoveIt checks). The inferred ``home``
poses take their group's values from it, the other named poses are checked with it as the
robot's state, and ``initial_positions.yaml`` starts from it.

The search moves only joints on the kinematic path between the two links of a colliding pair
(no other joint changes their relative pose):

1. *single-joint moves*, smallest first: each such joint (in the robot's joint order) moved by
   1 %, 2 %, ... of its range, up before down, up to its limits; the first move that
   frees some colliding pairs and puts none in collision is taken, and the search repeats from
   there until nothing collides (two grippers closed onto themselves: one move each);
2. if that gets stuck, *random moves* of all those joints on growing spheres (radius 2 %,
   4 %, ... 100 % of every joint's range), seeded by ``seed``; the closest free one of the first
   sphere that has any wins.

A move counts only if its neighbours (the moved joints each :data:`MARGIN` of their range
either way) are no worse: the start state does not sit on the edge of a collision. Values are
rounded to 1e-4. Everything is deterministic: same inputs and seed, same state, whatever
``--jobs``. Poses given in a spec are never moved (a collision there is an error: the user's
choice).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.model import RobotModel
from setup_assist.srdf import DisabledPair

#: Single-joint steps and sphere radii, as shares of each joint's range.
STEP = 0.01
MAX_MOVE = 1.0
#: Step sizes evaluated per batch (the search stops at the first batch with a move).
STEPS_PER_BATCH = 5
#: A move's neighbours (each moved joint this share of its range either way) must be no worse.
MARGIN = 0.03
#: Random moves per sphere.
SPHERE_SAMPLES = 256
#: Free random moves whose margin is checked per batch.
MARGIN_BATCH = 16
#: Decimals of the moved values.
DECIMALS = 4


@dataclass(frozen=True)
class StartState:
    """Where the package's robot starts.

    Attributes:
        q: ``(n_dof,)`` configuration (MoveIt's default state when that is free).
        values: ``{active joint: value}`` of ``q``.
        colliding: ``(link1, link2)`` in collision at MoveIt's default state (enabled pairs).
        moved: ``{joint: (default value, start value)}`` of the joints moved.
        found: False when the default state collides and no free state was found (``q`` is
            then the default state; the pose check refuses the inferred poses).
        diagnostics: The info line saying what was moved and why.
        checker: The pose checker over the pairs the ACM leaves enabled (None: no such pair).
    """

    q: np.ndarray
    values: dict[str, float]
    colliding: tuple[tuple[str, str], ...] = ()
    moved: dict[str, tuple[float, float]] = field(default_factory=dict)
    found: bool = True
    diagnostics: tuple[Diagnostic, ...] = ()
    checker: Any = None


def pose_checker(model: RobotModel, disabled: Iterable[DisabledPair], *, geometry: str, backend: str) -> Any:
    """A checker over every pair of collision links ``disabled`` leaves enabled (None: none is)."""
    from setup_assist.collision import CheckerOptions, build_checker

    off = {p.key for p in disabled}
    links = model.collision_links
    pairs = [(a, b) if a < b else (b, a) for i, a in enumerate(links) for b in links[i + 1 :]]
    pairs = [p for p in pairs if p not in off]
    if not pairs:
        return None
    return build_checker(model, CheckerOptions(geometry=geometry, backend=backend), pairs=pairs)


def place_start_state(
    model: RobotModel,
    disabled: Iterable[DisabledPair],
    *,
    geometry: str = "mesh",
    backend: str = "coal",
    seed: int = 0,
) -> StartState:
    """The start state (see the module docstring)."""
    q0 = model.default_configuration()
    names = model.active_joint_names
    checker = pose_checker(model, disabled, geometry=geometry, backend=backend)
    if checker is None or not len(names):
        return StartState(q0, model.configuration_dict(q0), checker=checker)
    search = _Search(model, checker, seed)
    hits0 = search.hits(q0[None, :])[0]
    if not hits0.any():
        return StartState(q0, model.configuration_dict(q0), checker=checker)
    colliding = tuple(tuple(checker.pairs[k]) for k in np.flatnonzero(hits0))
    q = search.greedy(q0, hits0)
    if q is None:
        q = search.spheres(q0, search.columns(hits0))
    if q is None:
        return StartState(q0, model.configuration_dict(q0), colliding, found=False, checker=checker)  # type: ignore[arg-type]
    moved = {names[i]: (float(q0[i]), float(q[i])) for i in range(len(names)) if q[i] != q0[i]}
    shown = ", ".join(f"{a}/{b}" for a, b in colliding[:4]) + (" ..." if len(colliding) > 4 else "")
    diag = Diagnostic(
        "info",
        "home-pose-moved",
        f"MoveIt's default state is in collision under the ACM ({shown}): the inferred 'home' poses and "
        "initial_positions.yaml start from the closest collision-free state found instead: "
        + ", ".join(f"{j} {a:g} -> {b:g}" for j, (a, b) in moved.items())
        + ". Give named_poses.home in a spec to choose a pose yourself",
    )
    return StartState(q, model.configuration_dict(q), colliding, moved, True, (diag,), checker)  # type: ignore[arg-type]


class _Search:
    def __init__(self, model: RobotModel, checker: Any, seed: int) -> None:
        self.model, self.checker, self.seed = model, checker, int(seed)
        b = model.bounds
        self.lo, self.hi = b[:, 0], b[:, 1]
        self.span = self.hi - self.lo
        self._columns: dict[int, tuple[int, ...]] = {}

    def pair_columns(self, k: int) -> tuple[int, ...]:
        """Movable columns of ``q`` on the kinematic path between the links of pair ``k``."""
        if k not in self._columns:
            from setup_assist.collision.search.kinpath import pair_path

            a, b = self.checker.pairs[k]
            self._columns[k] = tuple(c for c in pair_path(self.model, a, b).columns if self.span[c] > 0)
        return self._columns[k]

    def hits(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.checker.collide(q), dtype=bool)

    def columns(self, hits: np.ndarray) -> list[int]:
        """Sorted columns that move some pair in ``hits``."""
        return sorted({c for k in np.flatnonzero(hits) for c in self.pair_columns(int(k))})

    def _round(self, q: np.ndarray, cols) -> np.ndarray:
        q = q.copy()
        q[..., cols] = np.clip(np.round(q[..., cols], DECIMALS), self.lo[cols], self.hi[cols])
        return q

    def _neighbours(self, q: np.ndarray, cols) -> np.ndarray:
        """``(len(q) * 2 * len(cols), n_dof)``: each row of ``q`` with one column moved by the margin."""
        n = len(cols)
        nb = np.repeat(q, 2 * n, axis=0).reshape(len(q), 2 * n, -1)
        for k, c in enumerate(cols):
            step = MARGIN * self.span[c]
            nb[:, 2 * k, c] = np.minimum(nb[:, 2 * k, c] + step, self.hi[c])
            nb[:, 2 * k + 1, c] = np.maximum(nb[:, 2 * k + 1, c] - step, self.lo[c])
        return nb.reshape(len(q) * 2 * n, -1)

    # ---- 1. single-joint moves, repeated --------------------------------------------------
    def greedy(self, q0: np.ndarray, hits0: np.ndarray) -> np.ndarray | None:
        q, hits, moved = q0, hits0, set()
        for _ in range(2 * int(hits0.sum()) + 2):
            step = self._single_move(q, hits)
            if step is None:
                return None
            q, hits, col = step
            moved.add(col)
            if not hits.any():
                cols = sorted(moved)
                return q if not self.hits(self._neighbours(q[None, :], cols)).any() else None
        return None

    def _single_move(self, q: np.ndarray, hits: np.ndarray):
        """The smallest single-joint move from ``q`` that frees some pairs of ``hits`` and puts no
        other pair in collision (its margin neighbours no worse): ``(q', hits', column)`` or None."""
        cols = self.columns(hits)
        steps = np.arange(1, int(round(MAX_MOVE / STEP)) + 1) * STEP
        last: dict[tuple[int, float], float] = {}
        for chunk in np.array_split(steps, max(1, len(steps) // STEPS_PER_BATCH)):
            rows, cand_cols = [], []
            for s in chunk:  # smallest move first; then joint order; up before down
                for c in cols:
                    for sign in (1.0, -1.0):
                        v = float(np.clip(q[c] + sign * s * self.span[c], self.lo[c], self.hi[c]))
                        if last.get((c, sign)) == v:  # held at a limit: tried already
                            continue
                        last[(c, sign)] = v
                        r = q.copy()
                        r[c] = v
                        rows.append(r)
                        cand_cols.append(c)
            if not rows:
                continue
            cands = np.stack([self._round(r, [c]) for r, c in zip(rows, cand_cols, strict=True)])
            h = self.hits(cands)
            better = ~(h & ~hits).any(axis=1) & (h.sum(axis=1) < hits.sum())
            for k in np.flatnonzero(better):  # in order: the smallest move first
                nb = self.hits(self._neighbours(cands[k][None, :], [cand_cols[k]]))
                if not (nb & ~h[k]).any():
                    return cands[k], h[k], cand_cols[k]
        return None

    # ---- 2. random moves on spheres -------------------------------------------------------
    def spheres(self, q0: np.ndarray, cols: list[int]) -> np.ndarray | None:
        if not cols:
            return None
        rng = np.random.default_rng([self.seed, 13])
        n, span = len(cols), self.span[cols]
        for r in np.arange(1, int(round(MAX_MOVE / (2 * STEP))) + 1) * 2 * STEP:
            d = rng.standard_normal((SPHERE_SAMPLES, n))
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
            q = np.repeat(q0[None, :], SPHERE_SAMPLES, axis=0)
            q[:, cols] = q0[cols] + r * d * span
            q = self._round(q, cols)
            dist = np.linalg.norm((q[:, cols] - q0[cols]) / span, axis=1)
            free = np.flatnonzero(~self.hits(q).any(axis=1))
            free = free[np.argsort(dist[free], kind="stable")]
            for start in range(0, len(free), MARGIN_BATCH):
                batch = free[start : start + MARGIN_BATCH]
                nb = self.hits(self._neighbours(q[batch], cols)).any(axis=1).reshape(len(batch), -1)
                ok = ~nb.any(axis=1)
                if ok.any():
                    return q[batch[int(np.argmax(ok))]]
        return None


__all__ = ["StartState", "place_start_state", "pose_checker"]
