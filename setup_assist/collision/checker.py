"""Collision checker shared by every stage that asks "is this configuration in collision?".

The audit's witness search and the planner runtime use this; please do not write a second
collision engine. The same tiers as the collision matrix run underneath (see
:mod:`setup_assist.collision.engine`), so answers are exact for the chosen geometry::

    from setup_assist.collision.checker import build_checker, CheckerOptions, WorldObject

    chk = build_checker(model, CheckerOptions(geometry="hull"), pairs=enabled_pairs,
                        world=[WorldObject("table", "box", (1.0, 1.0, 0.05), pose)], padding=0.01)
    chk.pairs                  # ((link1, link2), ...) self pairs checked, sorted, link1 < link2
    chk.collide(q)             # (n, n_dof) -> (n, len(chk.pairs)) bool, self pairs only
    chk.any_collision(q)       # (n,) bool: any self pair or any link vs any world object
    chk.distance(q1, k)        # PairDistance of self pair k (signed; negative = penetration)
    chk.colliding(q1)          # [(name_a, name_b), ...] pairs in collision, world objects included

``pairs=None`` checks every pair of links with collision geometry; pass the pairs the SRDF
leaves enabled to get MoveIt's view.

Attached bodies (``attached=[AttachedBody("box", "panda_hand", shapes, touch_links)]``, MoveIt's
``AttachedBody``) are extra bodies rigidly fixed to a link: the checker adds each as a link of
its own (a fixed joint to its link), so every tier and the pinocchio path treat it like robot
geometry. It is checked against every world object and, as MoveIt's FCL callback does, against
every collision link not in its touch links and every other attached body unless both hang on
the same link or one lists the other in its touch links. ``allowed`` pairs (link, world object or
attached body names) are never checked (MoveIt's ACM entries of a planning scene).

``padding`` [m] inflates the robot (attached bodies included) for *world* checks only (the
runtime's ``--padding``). Collision means closer than
:data:`~setup_assist.collision.backends.CONTACT_TOLERANCE` (+ padding for world pairs).

Speed: batches go through the vectorized engine (a few µs per configuration on the panda);
single configurations and short batches (``n < 16``) with the coal backend go through
pinocchio's C++ FK and collision loop with the same coal geometry (about 30 µs on the panda
with 20 enabled pairs and two obstacles).

A checker keeps caches (learned separating axes, pinocchio data): use one per thread; worker
processes each build their own (a checker is cheap to build: milliseconds plus the hulls).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from itertools import combinations
from typing import Any

import numpy as np

from setup_assist.collision.backends import BACKENDS, CONTACT_TOLERANCE, make_backend
from setup_assist.collision.engine import Engine
from setup_assist.collision.fk import SoaKinematics
from setup_assist.collision.shapes import (
    GEOMETRY_MODES,
    CollisionSetupError,
    Shape,
    polytope_shape,
    primitive_shape,
    robot_shapes,
)
from setup_assist.model.kinematics import Kinematics
from setup_assist.model.pinchain import pinocchio_chain
from setup_assist.model.types import RobotModel

log = logging.getLogger(__name__)

#: Batches smaller than this use the pinocchio C++ path in :meth:`Checker.any_collision`.
SMALL_BATCH = 16


@dataclass(frozen=True, slots=True)
class CheckerOptions:
    """Geometry and backend of a :class:`Checker`.

    Attributes:
        geometry: ``hull`` (default), ``mesh`` or ``decomposed``.
        backend: ``coal`` (default) or ``fcl``.
        decomposition: For ``decomposed``: the decomposition result (``.pieces``).
    """

    geometry: str = "hull"
    backend: str = "coal"
    decomposition: Any = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.geometry not in GEOMETRY_MODES:
            raise CollisionSetupError(
                f"unknown geometry mode '{self.geometry}'; choose one of {', '.join(GEOMETRY_MODES)}"
            )
        if self.backend not in BACKENDS:
            raise CollisionSetupError(f"unknown backend '{self.backend}'; choose one of {', '.join(BACKENDS)}")


@dataclass(frozen=True, slots=True)
class WorldObject:
    """A fixed obstacle in the root link's frame.

    Attributes:
        name: Unique name (shown by :meth:`Checker.colliding`).
        kind: ``box`` (size = full x, y, z), ``cylinder`` (radius, length; axis z),
            ``sphere`` (radius,) or ``mesh`` (``vertices``/``faces``, checked as triangles).
        size: Primitive dimensions [m].
        pose: ``(4, 4) float`` pose in the root link's frame.
        vertices: ``(n, 3) float`` for meshes, in the object frame [m].
        faces: ``(m, 3) int`` for meshes.
    """

    name: str
    kind: str
    size: tuple[float, ...] = ()
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def shape(self) -> Shape:
        """The narrow-phase shape of this object."""
        pose = np.asarray(self.pose, dtype=np.float64).reshape(4, 4)
        if self.kind in ("box", "cylinder", "sphere"):
            need = {"box": 3, "cylinder": 2, "sphere": 1}[self.kind]
            if len(self.size) != need or any(float(s) <= 0 for s in self.size):
                raise CollisionSetupError(
                    f"world object '{self.name}': {self.kind} needs {need} positive size value(s), got {self.size}"
                )
            return primitive_shape(self.name, 0, f"{self.name}:{self.kind}", self.kind, tuple(self.size), pose)
        if self.kind == "mesh":
            if self.vertices is None or self.faces is None or len(self.faces) == 0:
                raise CollisionSetupError(f"world object '{self.name}': a mesh needs vertices and faces")
            from setup_assist.geometry.hull import convex_hull

            v = np.asarray(self.vertices, dtype=np.float64)
            hull = convex_hull(v)
            return polytope_shape(
                self.name, 0, 0, f"{self.name}:mesh", "mesh", v, np.asarray(self.faces), pose, hull.vertices
            )
        raise CollisionSetupError(
            f"world object '{self.name}': unknown kind '{self.kind}' (box, cylinder, sphere, mesh)"
        )


@dataclass(frozen=True, slots=True)
class AttachedBody:
    """A body rigidly attached to a robot link (MoveIt's ``AttachedBody``).

    Attributes:
        name: Unique name (neither a link nor a world object name).
        link: The robot link it moves with.
        shapes: Its shapes; each ``pose`` is in ``link``'s frame.
        touch_links: Links (or other attached bodies) it may touch; ``link`` itself always may.
    """

    name: str
    link: str
    shapes: tuple[WorldObject, ...]
    touch_links: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class PairDistance:
    """Closest approach of a link pair.

    Attributes:
        distance: Signed distance [m]; negative = penetration depth.
        element1: Label of the closest shape of the first link (e.g. ``panda_link3[0]:hull``).
        element2: Label of the closest shape of the second link.
        point1: ``(3,) float`` closest point on the first link, root frame [m].
        point2: ``(3,) float`` closest point on the second link, root frame [m].
    """

    distance: float
    element1: str
    element2: str
    point1: np.ndarray
    point2: np.ndarray


class Checker:
    """Collision queries for one robot, a set of self pairs and fixed world objects.

    Build with :func:`build_checker`.
    """

    def __init__(
        self,
        model: RobotModel,
        options: CheckerOptions,
        pairs: tuple[tuple[str, str], ...],
        world: tuple[WorldObject, ...],
        padding: float,
        skip: frozenset[frozenset[str]] = frozenset(),
    ) -> None:
        self.model = model
        self.options = options
        self.padding = float(padding)
        self.world = world
        self.kin = Kinematics.from_model(model)
        self.n_dof = self.kin.n_dof
        shapes, _ = robot_shapes(model, options.geometry, options.decomposition)
        self.links = tuple(sorted({s.body for s in shapes}))
        self.pairs = pairs
        if not world:  # only the pairs' links are ever checked: build no narrow-phase geometry for the rest
            used = {x for p in pairs for x in p}
            shapes = [s for s in shapes if s.body in used]
        link_idx = {n: i for i, n in enumerate(self.kin.link_names)}
        nl = len(self.kin.link_names)
        world_shapes = [w.shape() for w in world]
        all_shapes = shapes + world_shapes
        body = [link_idx[s.body] for s in shapes] + [nl + k for k in range(len(world))]
        wp = [(ln, k) for ln in self.links for k, w in enumerate(world) if frozenset((ln, w.name)) not in skip]
        self._world_pairs = tuple((ln, world[k].name) for ln, k in wp)
        body_pairs = [(link_idx[a], link_idx[b]) for a, b in pairs]
        body_pairs += [(link_idx[ln], nl + k) for ln, k in wp]
        margins = [CONTACT_TOLERANCE] * len(pairs) + [CONTACT_TOLERANCE + self.padding] * len(self._world_pairs)
        self._shapes = all_shapes
        self._engine = Engine(
            self.kin,
            all_shapes,
            np.array(body, dtype=np.int64),
            np.array(body_pairs, dtype=np.int64).reshape(-1, 2),
            np.array(margins, dtype=np.float64),
            make_backend(options.backend),
            n_world=len(world),
            learn=True,
            fk=SoaKinematics.from_model(model, self.kin),
        )
        self._self_idx = np.arange(len(pairs), dtype=np.int64)
        self._pin: _PinPath | None = None
        self._pin_failed = options.backend != "coal"

    # -------------------------------------------------------------------------------------
    @property
    def world_pairs(self) -> tuple[tuple[str, str], ...]:
        """``(link, world object)`` pairs checked by :meth:`any_collision`."""
        return self._world_pairs

    def _q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=np.float64)
        if q.ndim == 1:
            q = q[None, :]
        if q.ndim != 2 or q.shape[1] != self.n_dof:
            raise ValueError(f"q must have shape (n, {self.n_dof}) in model.active_joint_names order, got {q.shape}")
        return q

    def collide(self, q: np.ndarray, subset: np.ndarray | None = None) -> np.ndarray:
        """``(n, n_dof)`` → ``(n, len(pairs)) bool``: which self pairs collide in each configuration.

        ``subset``: indices into :attr:`pairs` to check only those (columns in that order).
        """
        q = self._q(q)
        idx = self._self_idx if subset is None else self._self_idx[np.asarray(subset, dtype=np.int64)]
        hits, _ = self._engine.evaluate(q, idx)
        return hits

    def any_collision(self, q: np.ndarray) -> np.ndarray:
        """``(n, n_dof)`` → ``(n,) bool``: any self pair or link/world-object pair in collision."""
        q = self._q(q)
        if len(q) < SMALL_BATCH and not self._pin_failed:
            pin_path = self._pin_path()
            if pin_path is not None:
                return pin_path.any_collision(q)
        hits, _ = self._engine.evaluate(q, any_only=True)
        return hits

    def colliding(self, q1: np.ndarray) -> list[tuple[str, str]]:
        """Names of the pairs in collision at one configuration (self pairs, then world pairs)."""
        q = self._q(q1)[:1]
        hits, _ = self._engine.evaluate(q)
        names = list(self.pairs) + list(self._world_pairs)
        return [names[k] for k in np.flatnonzero(hits[0])]

    def distance(self, q1: np.ndarray, pair_index: int) -> PairDistance:
        """Signed distance of self pair ``pair_index`` at one configuration, and its closest points."""
        q = self._q(q1)[:1]
        eng = self._engine
        T = eng.body_poses(q)
        sp = eng.shape_pairs_of(np.array([int(pair_index)]))
        best = None
        for g in sp.tolist():
            a, b = int(eng._spa[g]), int(eng._spb[g])
            Ta = eng.shape_poses(T, np.array([a]))[0, 0]
            Tb = eng.shape_poses(T, np.array([b]))[0, 0]
            d, p1, p2 = eng.backend.distance(eng.geoms[a], Ta, eng.geoms[b], Tb)
            if best is None or d < best.distance:
                best = PairDistance(d, self._shapes[a].label, self._shapes[b].label, p1, p2)
        if best is None:
            raise ValueError(f"pair {pair_index} has no shapes")
        return best

    # -------------------------------------------------------------------------------------
    def _pin_path(self) -> _PinPath | None:
        if self._pin is None and not self._pin_failed and not _pin_fits(self._engine):
            self._pin_failed = True  # the numpy engine scales with the shapes and pairs; pinocchio does not
        if self._pin is None and not self._pin_failed:
            try:
                self._pin = _PinPath(self)
            except Exception as e:  # noqa: BLE001 - pinocchio missing or model unsupported: fall back
                log.debug("pinocchio fast path unavailable (%s); using the numpy engine", e)
                self._pin_failed = True
        return self._pin


def build_checker(
    model: RobotModel,
    options: CheckerOptions | None = None,
    pairs: Iterable[tuple[str, str]] | None = None,
    world: Iterable[WorldObject] = (),
    padding: float = 0.0,
    attached: Iterable[AttachedBody] = (),
    allowed: Iterable[tuple[str, str]] = (),
) -> Checker:
    """A :class:`Checker` for ``model``.

    Args:
        model: The robot (meshes loaded).
        options: Geometry mode and backend.
        pairs: Self pairs to check (either order); default every pair of collision links.
        world: Fixed obstacles.
        padding: Robot inflation [m] for world checks, ``>= 0`` (attached bodies too: MoveIt
            pads an attached body as its link).
        attached: Bodies fixed to robot links (see the module docstring).
        allowed: Pairs of names (links, world objects, attached bodies) never checked.

    Raises:
        CollisionSetupError: unknown link in ``pairs``, duplicate world names, bad options,
            an attached body on an unknown link or with a clashing name.
    """
    options = options or CheckerOptions()
    if padding < 0:
        raise CollisionSetupError(f"padding must be >= 0, got {padding}")
    geo = set(model.collision_links)
    if pairs is None:
        norm = list(combinations(sorted(geo), 2))
    else:
        norm = set()
        for a, b in pairs:
            for x in (a, b):
                if not model.has_link(x):
                    raise CollisionSetupError(f"unknown link '{x}' in checker pairs (robot '{model.name}')")
            if a == b or a not in geo or b not in geo:
                continue  # a link without geometry never collides
            norm.add((a, b) if a < b else (b, a))
        norm = sorted(norm)
    world = tuple(world)
    names = [w.name for w in world]
    if len(set(names)) != len(names):
        raise CollisionSetupError(f"world object names must be unique: {names}")
    clash = set(names) & set(model.link_names)
    if clash:
        raise CollisionSetupError(f"world object names clash with link names: {sorted(clash)}")
    skip = frozenset(frozenset((str(a), str(b))) for a, b in allowed)
    attached = tuple(attached)
    if attached:
        model, extra = _with_attached(model, attached, set(names))
        norm = sorted(set(norm) | set(extra))
    norm = [p for p in norm if frozenset(p) not in skip]
    return Checker(model, options, tuple(norm), world, padding, skip)


def _with_attached(
    model: RobotModel, attached: tuple[AttachedBody, ...], world_names: set[str]
) -> tuple[RobotModel, list[tuple[str, str]]]:
    """``model`` with one extra link per attached body (fixed to its link), and the self pairs
    the bodies add: (body, collision link not touched) and (body, body) as MoveIt's FCL callback."""
    from dataclasses import replace

    from setup_assist.model.types import CollisionElement, Joint, Link, MeshData

    links, joints = list(model.links), list(model.joints)
    seen: set[str] = set()
    for ab in attached:
        if not model.has_link(ab.link):
            raise CollisionSetupError(f"attached body '{ab.name}': unknown link '{ab.link}' (robot '{model.name}')")
        if ab.name in seen or ab.name in world_names or model.has_link(ab.name):
            raise CollisionSetupError(f"attached body name '{ab.name}' is not unique (links, world objects, attached)")
        if not ab.shapes:
            raise CollisionSetupError(f"attached body '{ab.name}' has no shapes")
        seen.add(ab.name)
        els = []
        for i, w in enumerate(ab.shapes):
            w.shape()  # validates kind and size with the world object's messages
            mesh = None
            if w.kind == "mesh":
                mesh = MeshData(
                    np.asarray(w.vertices, dtype=np.float64), np.asarray(w.faces, dtype=np.int64), f"attached:{ab.name}", ""
                )
            els.append(CollisionElement(ab.name, i, w.kind, np.asarray(w.pose, dtype=np.float64), tuple(w.size), mesh=mesh))
        links.append(Link(ab.name, tuple(els)))
        joints.append(Joint(f"{ab.name}::attach", "fixed", ab.link, ab.name, np.eye(4), np.array([1.0, 0.0, 0.0])))
    out = replace(model, links=tuple(links), joints=tuple(joints), _link_index={}, _joint_index={}, _parent_joint={})
    geo = model.collision_links
    extra: list[tuple[str, str]] = []
    for i, ab in enumerate(attached):
        touch = set(ab.touch_links) | {ab.link}
        extra += [(ab.name, ln) for ln in geo if ln not in touch]
        for other in attached[i + 1 :]:
            if other.link == ab.link or other.name in touch or ab.name in other.touch_links:
                continue
            extra.append((ab.name, other.name))
    return out, [(a, b) if a < b else (b, a) for a, b in extra]


#: Most geometry objects / collision pairs given to pinocchio's fast path. Beyond them it costs
#: more than it saves: ``GeometryModel.addGeometryObject`` grows superlinearly (4,000 scene
#: spheres: 2 minutes) and ``GeometryData`` keeps a request and a result per pair (125k pairs of a
#: 500-link chain: gigabytes). Larger problems use the vectorized engine, which checks the same pairs.
PIN_MAX_GEOMETRIES = 500
PIN_MAX_PAIRS = 20_000


def _pin_fits(engine) -> bool:  # noqa: ANN001 - the checker's CollisionEngine
    n_geoms, n_pairs = len(engine.shapes), len(engine._spa)
    if n_geoms > PIN_MAX_GEOMETRIES or n_pairs > PIN_MAX_PAIRS:
        log.debug("pinocchio fast path skipped: %d shapes, %d shape pairs", n_geoms, n_pairs)
        return False
    return True


class _PinPath:
    """Single-configuration fast path: pinocchio FK + coal collision loop in C++.

    The pinocchio model is built from our :class:`RobotModel` (one joint per single-DOF joint,
    fixed joints folded into placements), so it poses links exactly as :class:`Kinematics`.
    Geometry objects are the engine's coal geometries; collision pairs and their margins are the
    checker's.
    """

    def __init__(self, chk: Checker) -> None:
        import coal
        import pinocchio as pin

        kin = chk.kin
        chain = pinocchio_chain(chk.model, kin)
        pm, joint_of, in_joint = chain.model, chain.joint_of, chain.in_joint
        self._perm = chain.perm
        self._kin = kin
        gm = pin.GeometryModel()
        eng = chk._engine
        nl = len(kin.link_names)
        for s_idx, (shape, body) in enumerate(zip(eng.shapes, eng.shape_body.tolist())):
            if body < nl:
                ln = kin.link_names[body]
                jid, place = joint_of[ln], in_joint[ln] @ shape.origin
            else:
                jid, place = 0, np.asarray(shape.origin)
            go = pin.GeometryObject(f"s{s_idx}", jid, pin.SE3(np.asarray(place, dtype=np.float64)), eng.geoms[s_idx])
            gm.addGeometryObject(go)
        margins = []
        for g in range(len(eng._spa)):
            gm.addCollisionPair(pin.CollisionPair(int(eng._spa[g]), int(eng._spb[g])))
            margins.append(float(eng._sp_margin[g]))
        self._pm, self._pd = pm, pm.createData()
        self._gm, self._gd = gm, pin.GeometryData(gm)
        for k, m in enumerate(margins):
            req = self._gd.collisionRequests[k]
            req.security_margin = m
            req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
            req.num_max_contacts = 1
        self._pin = pin
        self._empty = len(margins) == 0

    def any_collision(self, q: np.ndarray) -> np.ndarray:
        out = np.zeros(len(q), dtype=bool)
        if self._empty:
            return out
        jv = self._kin.joint_values(q)[:, self._perm]
        pin = self._pin
        for i in range(len(q)):
            out[i] = pin.computeCollisions(self._pm, self._pd, self._gm, self._gd, jv[i], True)
        return out
