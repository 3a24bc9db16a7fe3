"""State validity for planning: within bounds, no ACM-enabled self-collision, no world collision.

A thin adapter over the collision stage's checker (``setup_assist.collision.build_checker``);
this module adds bounds, batching of full configurations and readable reasons ("links A and B
collide", "link L is inside world object 'box'"). It does not implement collision checking.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.scene import SceneObject

log = logging.getLogger(__name__)

#: Tolerance on joint bounds [rad]/[m] (MoveIt's ``enforceBounds`` margin is of this order).
BOUNDS_EPS = 1e-9


@dataclass(frozen=True)
class ValidityOptions:
    """Options of :class:`StateValidity`.

    Attributes:
        geometry: Collision geometry of the robot: ``mesh`` (the URDF's, as MoveIt checks),
            ``hull`` or ``decomposed`` (see the collision stage).
        backend: ``coal`` or ``fcl``.
        padding: Extra clearance [m] required between robot links and world objects.
    """

    geometry: str = "mesh"
    backend: str = "coal"
    padding: float = 0.0


class StateValidity:
    """Batched validity of full configurations ``(n, n_dof)`` for one planning model."""

    def __init__(self, pm, world: list[SceneObject] | tuple = (), options: ValidityOptions | None = None, constraints=None):
        self.pm = pm
        self.constraints = constraints  # runtime.constraints.PathConstraints: valid() also requires them
        self.options = options or ValidityOptions()
        self.world = tuple(world)
        self.lo = pm.limits.position[:, 0] - BOUNDS_EPS
        self.hi = pm.limits.position[:, 1] + BOUNDS_EPS
        self.n_checks = 0
        self.n_states = 0
        self._checker = _make_checker(pm, self.world, self.options)
        self._world_names = {o.name for o in self.world}

    def in_bounds(self, Q: np.ndarray) -> np.ndarray:
        """``(n,) bool``: every joint within its bounds."""
        Q = np.atleast_2d(Q)
        return np.all((Q >= self.lo) & (Q <= self.hi), axis=1)

    def valid(self, Q: np.ndarray) -> np.ndarray:
        """``(n,) bool``: within bounds and collision-free."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.n_checks += 1
        self.n_states += len(Q)
        ok = self.in_bounds(Q)
        if ok.any():
            idx = np.flatnonzero(ok)
            hit = np.asarray(self._checker.any_collision(Q[idx]), dtype=bool)
            ok[idx[hit]] = False
        if self.constraints and ok.any():
            idx = np.flatnonzero(ok)
            ok[idx] = self.constraints.satisfied(self.pm, Q[idx])
        return ok

    def with_constraints(self, constraints) -> StateValidity:
        """The same checker (shared, not rebuilt) that also requires ``constraints`` (None: none)."""
        import copy

        v = copy.copy(self)
        v.constraints = constraints
        return v

    def in_collision(self, Q: np.ndarray) -> np.ndarray:
        """``(n,) bool``: in collision (bounds not considered), as MoveIt's ``isStateColliding``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.n_checks += 1
        self.n_states += len(Q)
        return np.asarray(self._checker.any_collision(Q), dtype=bool)

    def first_invalid(self, Q: np.ndarray) -> int:
        """Index of the first invalid row of ``Q`` (-1 if all are valid)."""
        ok = self.valid(Q)
        bad = np.flatnonzero(~ok)
        return int(bad[0]) if len(bad) else -1

    def explain(self, q: np.ndarray) -> str | None:
        """Why configuration ``q`` is invalid (None if it is valid)."""
        q = np.asarray(q, dtype=float)
        names = self.pm.limits.joint_names
        out = []
        for i in np.flatnonzero((q < self.lo) | (q > self.hi)):
            out.append(f"joint {names[i]} = {q[i]:.6g} is outside its bounds [{self.lo[i] + BOUNDS_EPS:.6g}, {self.hi[i] - BOUNDS_EPS:.6g}]")
        if out:
            return "; ".join(out)
        pairs = self._checker.colliding(q)
        if not pairs:
            return self.constraints.explain(self.pm, q) if self.constraints else None
        robot, world = [], []
        for a, b in pairs:
            if a in self._world_names or b in self._world_names:
                obj, link = (a, b) if a in self._world_names else (b, a)
                world.append(f"link {link} collides with world object '{obj}'")
            else:
                robot.append(f"links {a} and {b} collide")
        return "; ".join(world + robot)

    def world_objects_hit(self, q: np.ndarray) -> list[str]:
        """Names of world objects configuration ``q`` collides with."""
        out = []
        for a, b in self._checker.colliding(np.asarray(q, dtype=float)):
            for x in (a, b):
                if x in self._world_names and x not in out:
                    out.append(x)
        return out


def _make_checker(pm, world: tuple[SceneObject, ...], options: ValidityOptions):
    from setup_assist.collision.checker import CheckerOptions, WorldObject, build_checker
    from setup_assist.errors import SetupAssistError

    objs = [
        WorldObject(
            name=o.name,
            kind=o.kind,
            size=tuple(o.size),
            pose=np.asarray(o.pose, dtype=float),
            vertices=o.vertices,
            faces=o.faces,
        )
        for o in world
    ]
    try:
        return build_checker(
            pm.model,
            CheckerOptions(geometry=options.geometry, backend=options.backend),
            pairs=list(pm.enabled_pairs),
            world=objs,
            padding=options.padding,
        )
    except SetupAssistError as e:
        raise PlanningError(f"cannot build the collision checker: {e.message}") from e
