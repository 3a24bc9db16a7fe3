"""One pair's targeted search and mesh verification: :class:`PairSearcher`.

Given a pair of links, find a configuration where they touch: minimise the pair's signed
distance over only the joints on the kinematic path between the two links (:mod:`.kinpath`),
with random restarts and the bounded optimiser of :mod:`.minimize` on the analytic gradient,
within joint bounds; then verify every witness on the mesh geometry (the URDF's collision
geometry, what MoveIt checks): a witness that only collides on hulls starts a short search on
the meshes from it, and near misses are re-measured there. One generator per pair
(:func:`pair_rng`), derived from the seed and the pair's names, so results do not depend on how
pairs are grouped or which process runs them.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import replace
from typing import Any

import numpy as np

from setup_assist.collision.backends import CONTACT_TOLERANCE
from setup_assist.collision.search.checking import LazyChecker, make_checker
from setup_assist.collision.search.kinbatch import slots
from setup_assist.collision.search.kinpath import PairPath, distance_gradient, pair_path, path_forward
from setup_assist.collision.search.lockstep import Lockstep, groups
from setup_assist.collision.search.minimize import drive, search_steps
from setup_assist.collision.search.types import Contact, Outcome, SearchOptions, Task
from setup_assist.model import Kinematics, RobotModel

log = logging.getLogger(__name__)

#: Pairs with at most this many shape pairs are searched one shape pair per restart.
MAX_PIECES = 8
#: ``spawn_key`` prefix of the per-pair generators (distinct from the collision stage's phases).
_SEARCH_PHASE = 7


def pair_rng(seed: int, link1: str, link2: str) -> np.random.Generator:
    """The generator of one pair's targeted search (independent of order and process count)."""
    a, b = sorted((link1, link2))
    h = int.from_bytes(hashlib.sha256(f"{a}\0{b}".encode()).digest()[:8], "little")
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(_SEARCH_PHASE, h)))


class PairSearcher:
    """Targeted search and mesh verification for pairs of two checkers (search and mesh geometry).

    Args:
        model: The robot.
        pairs: Link pairs, in the checkers' order.
        search: Checker on the search geometry.
        mesh: Checker on the mesh geometry (may be ``search`` itself).
        options: Seed, restarts, iterations, margin, ... (:class:`~.types.SearchOptions`).
        geometry: Name of the search geometry.
    """

    def __init__(
        self,
        model: RobotModel,
        pairs: list[tuple[str, str]],
        search: Any,
        mesh: Any,
        options: SearchOptions,
        geometry: str,
    ):
        self.model = model
        self.kin = Kinematics.from_model(model)
        self.pairs = pairs
        self.search = search
        self.mesh = mesh
        self.options = options
        self.geometry = geometry
        self.tol = CONTACT_TOLERANCE
        self.base = model.default_configuration()
        self.bounds = model.bounds
        self.paths: dict[int, PairPath] = {}
        self._fcl_mesh: Any = None

    def path(self, k: int) -> PairPath:
        if k not in self.paths:
            self.paths[k] = pair_path(self.model, *self.pairs[k])
        return self.paths[k]

    def _objective(self, checker: Any, k: int, element: tuple[int, int] | None = None):
        """``f(x) -> (signed distance, gradient)`` over the path columns of pair ``k``.

        With ``element=(i, j)``: the distance of that one shape pair (see ``element_pairs``).
        """
        path = self.path(k)
        cols = np.array(path.columns, dtype=np.int64)
        base = self.base
        by_poses = getattr(checker, "distance_link_poses", None)
        anc = self.model.link_index(path.ancestor)

        def f(x: np.ndarray):
            q = base.copy()
            q[cols] = x
            pose = path_forward(path, q)
            if element is not None:
                pd = by_poses(pose.T1, pose.T2, k, element)
                p1, p2 = pd.point1, pd.point2
            elif by_poses is not None:  # only the path's FK, in the ancestor's frame
                pd = by_poses(pose.T1, pose.T2, k)
                p1, p2 = pd.point1, pd.point2
            else:  # the checker's own FK (root frame): bring the points into the ancestor's frame
                pd = checker.distance(q, k)
                Ta = self.kin.forward(q)[anc]
                R, t = Ta[:3, :3], Ta[:3, 3]
                p1, p2 = R.T @ (np.asarray(pd.point1) - t), R.T @ (np.asarray(pd.point2) - t)
            return float(pd.distance), distance_gradient(path, pose, p1, p2, float(pd.distance))

        if by_poses is not None:

            def value_only(x: np.ndarray) -> float:
                """``f(x)[0]`` without the gradient (the restarts' uniform probes need no slope)."""
                q = base.copy()
                q[cols] = x
                pose = path_forward(path, q, frames=False)
                pd = by_poses(pose.T1, pose.T2, k) if element is None else by_poses(pose.T1, pose.T2, k, element)
                return float(pd.distance)

            def values(X: np.ndarray) -> list[float]:
                """``[value_only(x) for x in X]`` for the rows of ``X (m, len(cols))`` in one call."""
                Q = np.repeat(base[None, :], len(X), axis=0)
                Q[:, cols] = X
                out = []
                for q in Q.tolist():
                    pose = path_forward(path, q, frames=False)
                    pd = by_poses(pose.T1, pose.T2, k) if element is None else by_poses(pose.T1, pose.T2, k, element)
                    out.append(float(pd.distance))
                return out

            f.value_only = value_only  # type: ignore[attr-defined]
            f.values = values  # type: ignore[attr-defined]
            f.lockstep = (checker, k, element)  # type: ignore[attr-defined] # what :class:`.Lockstep` batches

        return f, cols

    def full(self, k: int, x: np.ndarray) -> np.ndarray:
        q = self.base.copy()
        q[np.array(self.path(k).columns, dtype=np.int64)] = x
        return q

    def collides_mesh(self, k: int, q: np.ndarray) -> bool:
        return bool(self.mesh.collide(np.asarray(q, float)[None, :], only=[k])[0, 0])  # this pair only

    def contact(self, k: int, q: np.ndarray) -> Contact:
        """Elements and depth of a mesh-verified witness, the depth measured on the meshes too.

        coal reports overlapping triangle meshes at distance 0 (no depth); python-fcl's contact
        query gives the deepest triangle contact, so that is asked then. The hull's depth in the
        same configuration is *not* used: it measures another geometry.
        """
        pm = self.mesh.distance(np.asarray(q, float), k)
        depth: float | None = -float(pm.distance) if pm.distance < 0 else None
        if depth is None:
            depth = self._fcl_mesh_depth(k, q)
        return Contact(depth, str(pm.element1), str(pm.element2), "mesh", "mesh" if depth is not None else "")

    def _fcl_mesh_depth(self, k: int, q: np.ndarray) -> float | None:
        """Penetration depth of pair ``k`` on the meshes from python-fcl's triangle contacts (None if unavailable)."""
        if self.options.backend == "fcl":
            return None  # the mesh checker is fcl already: it found no depth
        if self._fcl_mesh is None:
            try:
                self._fcl_mesh = make_checker(self.model, "mesh", "fcl", list(self.pairs))
            except Exception as e:  # noqa: BLE001 - python-fcl missing: depth not measurable
                log.debug("no python-fcl for mesh depths (%s)", e)
                self._fcl_mesh = False
        if self._fcl_mesh is False:
            return None
        d = float(self._fcl_mesh.distance(np.asarray(q, float), k).distance)
        return -d if d < 0 else None

    def search_contact(self, k: int, q: np.ndarray) -> Contact:
        ps = self.search.distance(np.asarray(q, float), k)
        depth = -float(ps.distance) if ps.distance < 0 else None
        return Contact(
            depth, str(ps.element1), str(ps.element2), self.geometry, self.geometry if depth is not None else ""
        )

    def _minimize_steps(
        self,
        checker: Any,
        k: int,
        rng,
        *,
        restarts: int,
        starts=None,
        min_depth: float,
        deadline,
        pieces: bool = True,
        spent: int = 0,
    ) -> tuple:
        """Coroutine (see :func:`.search_steps`): targeted search of pair ``k`` on ``checker``; the result's value is the pair's distance at its ``x``.

        With ``pieces`` (and 2..:data:`MAX_PIECES` shape pairs), restarts cycle over the shape
        pairs, each followed on its own (see :func:`minimize_signed_distance`). ``spent``:
        evaluations the pair already used (counted against ``options.max_evaluations``).
        """
        f, cols = self._objective(checker, k)
        cap = self.options.max_evaluations
        fun: Any = f
        elems = checker.element_pairs(k) if pieces and hasattr(checker, "element_pairs") else []
        if 1 < len(elems) <= MAX_PIECES:
            fun = [self._objective(checker, k, e)[0] for e in elems]
        res = yield from search_steps(
            fun,
            self.bounds[cols],
            rng,
            restarts=restarts,
            max_iter=self.options.max_iter,
            min_depth=min_depth,
            starts=starts,
            deadline=deadline,
            hit_below=self.tol,
            patience=self.options.patience,
            max_evaluations=None if cap is None else max(0, cap - spent),
        )
        if fun is not f and not res.hit:  # a piece's value bounds the pair's distance from above
            v = yield ("one", f, res.x, False)  # the value of f(res.x) (tested equal), no gradient
            res = replace(res, value=min(res.value, v[0]), evaluations=res.evaluations + 1)
        return res, cols

    def push_in(self, k: int, x_hit: np.ndarray, x_prev: np.ndarray | None) -> np.ndarray:
        """Move a just-touching mesh witness into the overlap (triangle meshes have no depth to minimise).

        Steps from ``x_hit`` away from ``x_prev`` (doubling from 0.002 rad or m) while the mesh
        geometry still collides, then takes the step nearest the middle of that interval, so the
        witness survives small numerical differences between collision checkers.
        """
        if x_prev is None or len(x_hit) == 0:
            return x_hit
        d = np.asarray(x_hit, float) - np.asarray(x_prev, float)
        n = float(np.linalg.norm(d))
        if n == 0.0:
            return x_hit
        d /= n
        cols = np.array(self.path(k).columns, dtype=np.int64)
        lo, hi = self.bounds[cols, 0], self.bounds[cols, 1]
        inside, s = [0.0], 0.002
        while s <= 0.128:
            if not self.collides_mesh(k, self.full(k, np.clip(x_hit + s * d, lo, hi))):
                break
            inside.append(s)
            s *= 2.0
        best = max(v for v in inside if v <= s / 2.0) if s <= 0.128 else inside[-1]
        return np.clip(x_hit + best * d, lo, hi)

    def _targeted_witness(self, k, q, evals: int, exhausted: bool) -> Outcome:
        """Outcome for a configuration ``q`` the targeted search found colliding on the mesh geometry."""
        return Outcome(
            witness=tuple(q), contact=self.contact(k, q), found_by="targeted", evaluations=evals, exhausted=exhausted
        )

    def refine_on_mesh(self, k: int, q_start: np.ndarray, rng, deadline, spent: int = 0):
        """Coroutine: search the mesh geometry from ``q_start``.

        Returns ``(witness q or None, best value, best q, evaluations, exhausted)``.
        """
        cols = np.array(self.path(k).columns, dtype=np.int64)
        res, _ = yield from self._minimize_steps(
            self.mesh,
            k,
            rng,
            restarts=2,
            starts=np.asarray(q_start, float)[cols][None, :],
            min_depth=0.0,
            deadline=deadline,
            pieces=False,
            spent=spent,
        )
        q = self.full(k, res.x)
        if res.hit and self.collides_mesh(k, q):
            q = self.full(k, self.push_in(k, res.x, res.x_before_hit))
            return q, res.value, q, res.evaluations, res.exhausted
        return None, res.value, q, res.evaluations, res.exhausted

    def run(self, task: Task, deadline: float | None) -> Outcome:
        """Everything stages 2-4 do for one pair."""
        return drive(self.run_steps(task, deadline))

    def run_many(self, tasks: list[Task], deadline: float | None = None) -> list[Outcome]:
        """``[self.run(t, deadline) for t in tasks]``, the searches of all tasks in lockstep.

        Without a deadline every pair's search (:meth:`run_steps`) advances one request at a
        time and the requests of all pairs are evaluated together (:class:`.Lockstep`: the
        path kinematics and the gradient vectorised over all points); each pair's decisions
        depend only on its own answers, which are bit-identical to one call per point, so the
        outcomes are exactly those of :meth:`run` whatever the grouping (tested). With a
        deadline the pairs run one after the other (the time limit's per-pair clock).
        """
        if deadline is not None:
            return [self.run(t, deadline) for t in tasks]
        out: list[Outcome] = []
        for a, b in groups([slots(self.path(t.index)) for t in tasks]):  # bounded table memory
            lock = Lockstep(self)
            lock.prepare([t.index for t in tasks[a:b]])
            out.extend(lock.run([self.run_steps(t, None) for t in tasks[a:b]]))
        return out

    def run_steps(self, task: Task, deadline: float | None):
        """Coroutine (see :func:`.search_steps`) of :meth:`run`: its requests are the pair's evaluations."""
        k = task.index
        rng = pair_rng(self.options.seed, task.link1, task.link2)
        same = self.search is self.mesh
        evals = 0
        exhausted = False
        hull_q = None
        if task.stage1_witness is not None:
            q = np.array(task.stage1_witness, dtype=float)
            if self.collides_mesh(k, q):
                return Outcome(witness=tuple(q), contact=self.contact(k, q), found_by=task.stage1_by)
            hull_q, found_by = q, task.stage1_by
        else:
            res, cols = yield from self._minimize_steps(
                self.search, k, rng, restarts=self.options.restarts, min_depth=self.options.min_depth, deadline=deadline
            )
            evals += res.evaluations
            exhausted |= res.exhausted
            q = self.full(k, res.x)
            found_by = "targeted"
            if res.hit:
                if same and self.collides_mesh(k, q):
                    q = self.full(k, self.push_in(k, res.x, res.x_before_hit))
                if self.collides_mesh(k, q):
                    return self._targeted_witness(k, q, evals, exhausted)
                if same:  # distance says touching but the collision query disagrees (at the tolerance)
                    return Outcome(
                        min_distance=max(res.value, 0.0), closest=tuple(q), evaluations=evals, exhausted=exhausted
                    )
                hull_q = q
            elif same or res.value >= self.options.margin:
                return Outcome(min_distance=res.value, closest=tuple(q), evaluations=evals, exhausted=exhausted)
            else:  # a near miss on the search geometry: measure it on the mesh geometry
                hull_q = None
                wq, v, bq, n, ex = yield from self.refine_on_mesh(k, q, rng, deadline, evals)
                evals += n
                exhausted |= ex
                if wq is not None:
                    return self._targeted_witness(k, wq, evals, exhausted)
                return Outcome(min_distance=v, closest=tuple(bq), evaluations=evals, exhausted=exhausted)
        # a witness on the search geometry that the mesh geometry does not confirm
        hull_contact = self.search_contact(k, hull_q)
        wq, v, bq, n, ex = yield from self.refine_on_mesh(k, hull_q, rng, deadline, evals)
        evals += n
        exhausted |= ex
        if wq is not None:
            return self._targeted_witness(k, wq, evals, exhausted)
        return Outcome(
            hull_witness=tuple(hull_q),
            hull_contact=hull_contact,
            found_by=found_by,
            min_distance=max(v, 0.0),
            closest=tuple(bq),
            evaluations=evals,
            exhausted=exhausted,
        )


def make_searcher(model: RobotModel, pairs: list[tuple[str, str]], geometry: str, options: Any, mesh: Any = None):
    """The :class:`PairSearcher` for ``pairs`` on ``geometry``.

    ``mesh``: a checker on the meshes for ``pairs`` to reuse (default: one built on first use).
    The local falsification and the remote workers (:mod:`.remote`) both build theirs here.
    """
    o = options
    mesh = mesh or LazyChecker(lambda: make_checker(model, "mesh", o.backend, pairs))
    search = mesh if geometry == "mesh" else make_checker(model, geometry, o.backend, pairs, o.decomposition)
    return PairSearcher(model, pairs, search, mesh, o, geometry)
