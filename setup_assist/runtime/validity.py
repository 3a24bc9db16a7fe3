"""State validity for planning: within bounds, no ACM-enabled self-collision, no world collision.

A thin adapter over the collision stage's checker (``setup_assist.collision.build_checker``);
this module adds bounds, batching of full configurations and readable reasons ("links A and B
collide", "link L is inside world object 'box'"). It does not implement collision checking.

The world is a :class:`~setup_assist.runtime.scene.PlanningScene` (a plain list of scene objects
is turned into one): attached objects become the checker's attached bodies (they move with their
link, are checked against the world and every link not in their touch links), and the scene's
allowed pairs are left out of every check. Everything that checks states (the planner's dense
re-check, Cartesian paths, Pilz, the IK collision filter) goes through this class.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.scene import PlanningScene, SceneObject, object_id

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
    """Batched validity of full configurations ``(n, n_dof)`` for one planning model.

    Args:
        pm: The planning model.
        world: A :class:`PlanningScene`, or scene objects (``PlanningScene.of(world, pm)``).
        options: Geometry, backend, padding.
        constraints: Path constraints (``.satisfied(pm, Q)``/``.explain(pm, q)``), kept as
            :attr:`constraints` for the path-constraints hook.

    Attributes:
        scene: The :class:`PlanningScene` checked against.
        world: ``scene.world``.
    """

    def __init__(
        self,
        pm,
        world: PlanningScene | list[SceneObject] | tuple = (),
        options: ValidityOptions | None = None,
        constraints=None,
    ):
        self.pm = pm
        self.options = options or ValidityOptions()
        self.scene = PlanningScene.of(world, pm)
        self.world = self.scene.world
        self.constraints = constraints
        self.lo = pm.limits.position[:, 0] - BOUNDS_EPS
        self.hi = pm.limits.position[:, 1] + BOUNDS_EPS
        self.n_checks = 0
        self.n_states = 0
        self._checker = _make_checker(pm, self.scene, self.options)
        self._world_names = {o.name for o in self.world}
        self._attached = {a.name: a.link for a in self.scene.attached}
        self._octomap = _octomap_collider(pm, self.scene, self.options)  # 22b: links and attached shapes vs scene.octomap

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
            if self._octomap is not None and (~hit).any():  # 22b
                rest = idx[~hit]
                ok[rest[self._octomap.hits(Q[rest])]] = False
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
        hit = np.asarray(self._checker.any_collision(Q), dtype=bool)
        if self._octomap is not None and (~hit).any():  # 22b
            hit[~hit] = self._octomap.hits(Q[~hit])
        return hit

    def line_valid(self, base: np.ndarray, idx, a: np.ndarray, b: np.ndarray, seg: float) -> bool:
        """Whether the straight joint-space line from ``a`` to ``b`` (the values of the joints
        ``idx``; the others as in ``base``) is valid at ``k = ceil(|b - a| / seg)`` (at least 1)
        evenly spaced states, ``a`` itself excluded: OMPL's discrete motion check."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        k = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / seg)))
        t = np.arange(1, k + 1)[:, None] / k
        Q = np.repeat(base[None], k, axis=0)
        Q[:, idx] = a + (b - a) * t
        return bool(np.all(self.valid(Q)))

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
        octo = [] if self._octomap is None else self._octomap.describe(q)  # 22b
        if not pairs and not octo:
            return self.constraints.explain(self.pm, q) if self.constraints else None
        robot, world = [], []
        for a, b in pairs:
            if a in self._world_names or b in self._world_names:
                obj, link = (a, b) if a in self._world_names else (b, a)
                world.append(f"{self._what(link)} collides with world object '{obj}'")
            elif a in self._attached or b in self._attached:
                x, y = (a, b) if a in self._attached else (b, a)
                robot.append(f"{self._what(x)} collides with {self._what(y)}")
            else:
                robot.append(f"links {a} and {b} collide")
        return "; ".join(world + octo + robot)

    def _what(self, name: str) -> str:
        if name in self._attached:
            return f"attached object '{name}' (on {self._attached[name]})"
        return f"link {name}"

    def world_objects_hit(self, q: np.ndarray) -> list[str]:
        """Names of world objects configuration ``q`` collides with."""
        out = []
        for a, b in self._checker.colliding(np.asarray(q, dtype=float)):
            for x in (a, b):
                if x in self._world_names and x not in out:
                    out.append(x)
        return out


def _octomap_collider(pm, scene: PlanningScene, options: ValidityOptions):
    """22b: the octree collider of ``scene.octomap`` (None without a map)."""
    if scene.octomap is None:
        return None
    from setup_assist.runtime.octomap import scene_collider

    return scene_collider(pm, scene, scene.octomap, options.geometry, options.padding)


def _make_checker(pm, scene: PlanningScene, options: ValidityOptions):
    from setup_assist.collision.checker import AttachedBody, CheckerOptions, WorldObject, build_checker
    from setup_assist.errors import SetupAssistError

    def obj(o: SceneObject) -> WorldObject:
        return WorldObject(o.name, o.kind, tuple(o.size), np.asarray(o.pose, dtype=float), o.vertices, o.faces)

    attached = [AttachedBody(a.name, a.link, tuple(obj(o) for o in a.shapes), a.touch_links) for a in scene.attached]
    shapes_of: dict[str, list[str]] = {}
    for o in scene.world:
        shapes_of.setdefault(object_id(o.name), []).append(o.name)
    allowed = [
        (x, y)
        for pair in scene.allowed
        for a, b in [tuple(pair)]
        for x in shapes_of.get(a, [a])
        for y in shapes_of.get(b, [b])
    ]
    try:
        return build_checker(
            pm.model,
            CheckerOptions(geometry=options.geometry, backend=options.backend),
            pairs=list(pm.enabled_pairs),
            world=[obj(o) for o in scene.world],
            padding=options.padding,
            attached=attached,
            allowed=allowed,
        )
    except SetupAssistError as e:
        raise PlanningError(f"cannot build the collision checker: {e.message}") from e
