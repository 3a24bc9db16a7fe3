"""Inferred named poses off the collision: a ``home`` pose that MoveIt's default state would put in collision.

``generate`` infers a ``home`` pose per group from MoveIt's default state (every joint at 0,
or its range's midpoint when 0 is outside the limits). Once the ACM keeps a Default pair
enabled because disabling it would hide collisions elsewhere (docs/collisions.md), that state
is in collision by definition, and a named pose must be collision-free. :class:`HomePlacer`
then moves the inferred pose to a nearby configuration that is collision-free, with a margin,
under the final ACM on the pose geometry (the meshes, as MoveIt checks):

1. *single-joint moves*, smallest first: each variable of the group in turn is moved by
   1 %, 2 %, ... 50 % of its range, up and down (within its limits); the first move that is
   free wins (distance = the move's share of the joint's range; ties: the group's joint order,
   then up before down);
2. if no single joint frees it, *random moves* on growing spheres (radius 2 %, 4 %, ... 50 % of
   every joint's range), seeded by ``seed`` and the group's name; the closest free one of the
   first sphere that has any wins.

A configuration counts as free only if it and its neighbours, each variable moved by
:data:`MARGIN` of its range either way, are all collision-free: the pose does not sit on the
edge of a collision. Values are rounded to 1e-4. Everything is deterministic (same inputs and
seed, same pose, whatever ``--jobs``). Poses given in a spec are never moved (a collision there
is an error: the user's choice).
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.model import RobotModel
from setup_assist.srdf import DisabledPair

#: Single-joint steps and sphere radii, as shares of each joint's range.
STEP = 0.01
MAX_MOVE = 0.5
#: A free pose's neighbours (each variable moved by this share of its range) must be free too.
MARGIN = 0.03
#: Single-joint step sizes evaluated per batch (the search stops at the first batch with a free pose).
STEPS_PER_BATCH = 5
#: Random moves per sphere.
SPHERE_SAMPLES = 256
#: Free candidates whose margin is checked per batch.
MARGIN_BATCH = 16
#: Decimals of the moved values.
DECIMALS = 4


class HomePlacer:
    """Moves inferred poses whose default-state values collide (see the module docstring).

    Call it as ``placer(group, name, {joint: value}) -> {joint: value}`` (the same values when
    they are free). :attr:`diagnostics` says which poses were moved and why; :attr:`failed`
    lists ``(group, name)`` of poses no free configuration was found for (left as they were:
    the pose check then refuses them).

    Args:
        model: The robot.
        disabled: The final ACM (these pairs are not checked).
        geometry: The pose geometry (``mesh``: what MoveIt checks).
        backend: Collision backend.
        seed: Seed of the random moves.
    """

    def __init__(
        self,
        model: RobotModel,
        disabled: Iterable[DisabledPair],
        *,
        geometry: str = "mesh",
        backend: str = "coal",
        seed: int = 0,
    ) -> None:
        self.model = model
        self.geometry, self.backend, self.seed = geometry, backend, int(seed)
        self._off = {p.key for p in disabled}
        self._checker: Any = None
        self._built = False
        self.diagnostics: list[Diagnostic] = []
        self.failed: list[tuple[str, str]] = []

    @property
    def checker(self) -> Any:
        """The pose checker over the pairs the ACM leaves enabled (None: no such pair)."""
        if not self._built:
            from setup_assist.collision import CheckerOptions, build_checker

            links = self.model.collision_links
            pairs = [(a, b) if a < b else (b, a) for i, a in enumerate(links) for b in links[i + 1 :]]
            pairs = [p for p in pairs if p not in self._off]
            if pairs:
                opts = CheckerOptions(geometry=self.geometry, backend=self.backend)
                self._checker = build_checker(self.model, opts, pairs=pairs)
            self._built = True
        return self._checker

    def _free(self, q: np.ndarray) -> np.ndarray:
        hits = np.asarray(self.checker.collide(q), dtype=bool)
        return ~hits.any(axis=1)

    def __call__(self, group: str, name: str, values: Mapping[str, float]) -> dict[str, float]:
        values = {j: float(v) for j, v in values.items()}
        if not values or self.checker is None:
            return values
        model = self.model
        q0 = model.configuration_from_dict(values)
        hits = np.asarray(self.checker.collide(q0[None, :]), dtype=bool)[0]
        if not hits.any():
            return values
        names = model.active_joint_names
        idx = np.array([names.index(j) for j in values], dtype=np.int64)
        bounds = model.bounds[idx]
        lo, hi = bounds[:, 0], bounds[:, 1]
        span = hi - lo
        movable = span > 0
        found = None
        if movable.any():
            found = self._single_joint(q0, idx[movable], lo[movable], hi[movable], span[movable])
            if found is None:
                found = self._spheres(group, q0, idx[movable], lo[movable], hi[movable], span[movable])
        pairs = [tuple(self.checker.pairs[k]) for k in np.flatnonzero(hits)]
        if found is None:
            self.failed.append((group, name))
            return values
        new = {j: float(found[names.index(j)]) for j in values}
        moved = [f"{j} {values[j]:g} -> {new[j]:g}" for j in values if new[j] != values[j]]
        shown = ", ".join(f"{a}/{b}" for a, b in pairs[:4]) + (" ..." if len(pairs) > 4 else "")
        self.diagnostics.append(
            Diagnostic(
                "info",
                "home-pose-moved",
                f"inferred pose '{name}' of group '{group}': MoveIt's default state is in collision under the ACM "
                f"({shown}), so the pose was moved to the closest collision-free configuration found: "
                f"{', '.join(moved)}. Give named_poses.{name} in a spec to choose it yourself",
            )
        )
        return new

    # -----------------------------------------------------------------------------------------
    def _accept(self, cands: np.ndarray, dist: np.ndarray, idx, lo, hi, span) -> np.ndarray | None:
        """The first candidate (by distance, stable) that is free with its margin, rounded; or None."""
        if len(cands) == 0:
            return None
        cands = cands.copy()
        cands[:, idx] = np.clip(np.round(cands[:, idx], DECIMALS), lo, hi)
        free = np.flatnonzero(self._free(cands))
        free = free[np.argsort(dist[free], kind="stable")]
        n = len(idx)
        for start in range(0, len(free), MARGIN_BATCH):
            batch = free[start : start + MARGIN_BATCH]
            nb = np.repeat(cands[batch], 2 * n, axis=0).reshape(len(batch), 2 * n, -1)
            for k in range(n):
                step = MARGIN * span[k]
                nb[:, 2 * k, idx[k]] = np.minimum(nb[:, 2 * k, idx[k]] + step, hi[k])
                nb[:, 2 * k + 1, idx[k]] = np.maximum(nb[:, 2 * k + 1, idx[k]] - step, lo[k])
            ok = self._free(nb.reshape(len(batch) * 2 * n, -1)).reshape(len(batch), 2 * n).all(axis=1)
            if ok.any():
                return cands[batch[int(np.argmax(ok))]]
        return None

    def _single_joint(self, q0: np.ndarray, idx, lo, hi, span) -> np.ndarray | None:
        steps = np.arange(1, int(round(MAX_MOVE / STEP)) + 1) * STEP
        last: dict[tuple[int, float], float] = {}
        for chunk in np.array_split(steps, max(1, len(steps) // STEPS_PER_BATCH)):
            rows, dist = [], []
            for s in chunk:  # smallest move first; then joint order; up before down
                for k in range(len(idx)):
                    for sign in (1.0, -1.0):
                        v = float(np.clip(q0[idx[k]] + sign * s * span[k], lo[k], hi[k]))
                        if last.get((k, sign)) == v:  # held at a limit: tried already
                            continue
                        last[(k, sign)] = v
                        q = q0.copy()
                        q[idx[k]] = v
                        rows.append(q)
                        dist.append(abs(v - q0[idx[k]]) / span[k])
            if rows:
                found = self._accept(np.array(rows), np.array(dist), idx, lo, hi, span)
                if found is not None:
                    return found
        return None

    def _spheres(self, group: str, q0: np.ndarray, idx, lo, hi, span) -> np.ndarray | None:
        rng = np.random.default_rng([self.seed, zlib.crc32(group.encode("utf-8"))])
        n = len(idx)
        for r in np.arange(1, int(round(MAX_MOVE / (2 * STEP))) + 1) * 2 * STEP:
            d = rng.standard_normal((SPHERE_SAMPLES, n))
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
            q = np.repeat(q0[None, :], SPHERE_SAMPLES, axis=0)
            q[:, idx] = np.clip(q0[idx] + r * d * span, lo, hi)
            dist = np.linalg.norm((q[:, idx] - q0[idx]) / span, axis=1)
            found = self._accept(q, dist, idx, lo, hi, span)
            if found is not None:
                return found
        return None


__all__ = ["HomePlacer"]
