"""``audit_srdf``: re-check every ``disable_collisions`` entry of an SRDF against the URDF.

Pipeline (each step reuses the collision stage; there is no second collision engine):

1. **Structure**: entries naming missing links, links without collision geometry, a link
   paired with itself, or a pair listed before are flagged (``missing_link``, ``no_geometry``,
   ``duplicate``) and not examined further.
2. **Stage 1, uniform sampling**: :func:`setup_assist.collision.compute_collision_matrix`
   classifies every pair now (Adjacent / Default / Always / Never / colliding sometimes) on the
   search geometry, with one colliding sample per pair seen colliding. All audited pairs share
   these samples. The default state is also checked on the mesh geometry (MoveIt's Default).
3. **Stage 2, targeted search** (:mod:`.search`) for the searched entries (see
   :mod:`.judge`) that stage 1 never saw colliding: minimise the pair's signed distance over
   only the joints on the kinematic path between the two links (:mod:`.kinpath`), with random
   restarts and L-BFGS-B on the analytic gradient, within joint bounds. One generator per pair,
   derived from the seed and the pair's names, so results do not depend on ``jobs``.
4. **Verification on the mesh geometry** (the URDF's collision geometry, what MoveIt checks):
   every witness is re-checked there; a witness that only collides on hulls starts a short
   search on the mesh geometry from it; if that finds nothing the entry is ``hull_only``.
   Closest approaches below the margin are re-measured (and refined) on the mesh geometry too.
5. **Verdicts** (:func:`.judge.judge`).
"""

from __future__ import annotations

import hashlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from setup_assist.audit.checking import make_checker
from setup_assist.audit.judge import PairFacts, judge, needs_search
from setup_assist.audit.kinpath import PairPath, distance_gradient, pair_path, path_forward
from setup_assist.audit.search import minimize_signed_distance
from setup_assist.audit.types import AuditOptions, AuditReport, Contact, EntryAudit
from setup_assist.errors import Diagnostic
from setup_assist.executors import single_threaded_blas
from setup_assist.model import RobotModel
from setup_assist.srdf import Srdf

log = logging.getLogger(__name__)

ProgressCallback = Callable[[int, int], None]

#: Pairs with at most this many shape pairs are searched one shape pair per restart.
MAX_PIECES = 8
#: ``spawn_key`` prefix of the per-pair generators (distinct from the collision stage's phases).
_SEARCH_PHASE = 7


@dataclass(frozen=True, slots=True)
class Task:
    """One pair to search: its index in the checkers and, if stage 1 has one, a colliding sample."""

    index: int  # pair index in the checkers
    link1: str
    link2: str
    stage1_witness: tuple[float, ...] | None  # a colliding sample of stage 1 (search geometry)
    stage1_by: str | None  # sampling / default_state


@dataclass(frozen=True, slots=True)
class _Outcome:
    witness: tuple[float, ...] | None = None
    contact: Contact | None = None
    found_by: str | None = None
    hull_witness: tuple[float, ...] | None = None
    hull_contact: Contact | None = None
    min_distance: float | None = None
    closest: tuple[float, ...] | None = None
    evaluations: int = 0
    exhausted: bool = False


def pair_rng(seed: int, link1: str, link2: str) -> np.random.Generator:
    """The generator of one pair's targeted search (independent of order and process count)."""
    a, b = sorted((link1, link2))
    h = int.from_bytes(hashlib.sha256(f"{a}\0{b}".encode()).digest()[:8], "little")
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(_SEARCH_PHASE, h)))


# ---------------------------------------------------------------------------------------------
# the per-pair search (runs in worker processes; state in module globals set before forking)

_W: dict[str, Any] = {}


class PairSearcher:
    """Targeted search and mesh verification for pairs of two checkers (search and mesh geometry).

    Args:
        model: The robot.
        pairs: Link pairs, in the checkers' order.
        search: Checker on the search geometry.
        mesh: Checker on the mesh geometry (may be ``search`` itself).
        options: Audit options.
        geometry: Name of the search geometry.
    """

    def __init__(
        self,
        model: RobotModel,
        pairs: list[tuple[str, str]],
        search: Any,
        mesh: Any,
        options: AuditOptions,
        geometry: str,
    ):
        from setup_assist.collision import CONTACT_TOLERANCE
        from setup_assist.model import Kinematics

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

            f.value_only = value_only  # type: ignore[attr-defined]

        return f, cols

    def full(self, k: int, x: np.ndarray) -> np.ndarray:
        q = self.base.copy()
        q[np.array(self.path(k).columns, dtype=np.int64)] = x
        return q

    def collides_mesh(self, k: int, q: np.ndarray) -> bool:
        return bool(self.mesh.collide(np.asarray(q, float)[None, :])[0, k])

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

    def _minimize(
        self, checker: Any, k: int, rng, *, restarts: int, starts=None, min_depth: float, deadline, pieces: bool = True
    ) -> tuple:
        """Targeted search of pair ``k`` on ``checker``; the result's value is the pair's distance at its ``x``.

        With ``pieces`` (and 2..:data:`MAX_PIECES` shape pairs), restarts cycle over the shape
        pairs, each followed on its own (see :func:`minimize_signed_distance`).
        """
        f, cols = self._objective(checker, k)
        fun: Any = f
        elems = checker.element_pairs(k) if pieces and hasattr(checker, "element_pairs") else []
        if 1 < len(elems) <= MAX_PIECES:
            fun = [self._objective(checker, k, e)[0] for e in elems]
        res = minimize_signed_distance(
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
        )
        if fun is not f and not res.hit:  # a piece's value bounds the pair's distance from above
            res = replace(res, value=min(res.value, f(res.x)[0]), evaluations=res.evaluations + 1)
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

    def _targeted_witness(self, k, q, evals: int, exhausted: bool) -> _Outcome:
        """Outcome for a configuration ``q`` the targeted search found colliding on the mesh geometry."""
        return _Outcome(
            witness=tuple(q), contact=self.contact(k, q), found_by="targeted", evaluations=evals, exhausted=exhausted
        )

    def refine_on_mesh(
        self, k: int, q_start: np.ndarray, rng, deadline
    ) -> tuple[np.ndarray | None, float, np.ndarray, int, bool]:
        """Search the mesh geometry from ``q_start``: ``(witness q or None, best value, best q, evaluations, exhausted)``."""
        cols = np.array(self.path(k).columns, dtype=np.int64)
        res, _ = self._minimize(
            self.mesh,
            k,
            rng,
            restarts=2,
            starts=np.asarray(q_start, float)[cols][None, :],
            min_depth=0.0,
            deadline=deadline,
            pieces=False,
        )
        q = self.full(k, res.x)
        if res.hit and self.collides_mesh(k, q):
            q = self.full(k, self.push_in(k, res.x, res.x_before_hit))
            return q, res.value, q, res.evaluations, res.exhausted
        return None, res.value, q, res.evaluations, res.exhausted

    def run(self, task: Task, deadline: float | None) -> _Outcome:
        """Everything stages 2-4 do for one pair."""
        k = task.index
        rng = pair_rng(self.options.seed, task.link1, task.link2)
        same = self.search is self.mesh
        evals = 0
        exhausted = False
        hull_q = None
        if task.stage1_witness is not None:
            q = np.array(task.stage1_witness, dtype=float)
            if self.collides_mesh(k, q):
                return _Outcome(witness=tuple(q), contact=self.contact(k, q), found_by=task.stage1_by)
            hull_q, found_by = q, task.stage1_by
        else:
            res, cols = self._minimize(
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
                    return _Outcome(
                        min_distance=max(res.value, 0.0), closest=tuple(q), evaluations=evals, exhausted=exhausted
                    )
                hull_q = q
            elif same or res.value >= self.options.margin:
                return _Outcome(min_distance=res.value, closest=tuple(q), evaluations=evals, exhausted=exhausted)
            else:  # a near miss on the search geometry: measure it on the mesh geometry
                hull_q = None
                wq, v, bq, n, ex = self.refine_on_mesh(k, q, rng, deadline)
                evals += n
                exhausted |= ex
                if wq is not None:
                    return self._targeted_witness(k, wq, evals, exhausted)
                return _Outcome(min_distance=v, closest=tuple(bq), evaluations=evals, exhausted=exhausted)
        # a witness on the search geometry that the mesh geometry does not confirm
        hull_contact = self.search_contact(k, hull_q)
        wq, v, bq, n, ex = self.refine_on_mesh(k, hull_q, rng, deadline)
        evals += n
        exhausted |= ex
        if wq is not None:
            return self._targeted_witness(k, wq, evals, exhausted)
        return _Outcome(
            hull_witness=tuple(hull_q),
            hull_contact=hull_contact,
            found_by=found_by,
            min_distance=max(v, 0.0),
            closest=tuple(bq),
            evaluations=evals,
            exhausted=exhausted,
        )


def _worker_run(task: Task) -> _Outcome:
    searcher: PairSearcher = _W["searcher"]
    deadline = _W["deadline"]
    cap = _W["per_pair_s"]
    if cap is not None:
        own = time.monotonic() + cap
        deadline = own if deadline is None else min(deadline, own)
    return searcher.run(task, deadline)


def _worker_init() -> None:
    """Pool initializer: one BLAS thread for the worker's lifetime (see :func:`single_threaded_blas`)."""
    _W["blas_limit"] = single_threaded_blas()
    _W["blas_limit"].__enter__()


def run_searches(
    searcher: PairSearcher,
    tasks: list[Task],
    *,
    jobs: int = 1,
    on_progress: ProgressCallback | None = None,
    deadline: float | None = None,
    per_pair_s: float | None = None,
    executor: Any = None,
) -> list[_Outcome]:
    """Stages 2-4 for every task (in forked workers when there are enough), in task order.

    The one entry point of the targeted search: the audit and the collision stage's
    falsification (:mod:`.falsify`) both call it. With a remote ``executor`` (Dask) and no time
    limit, the searches run on its workers (:mod:`.remote`); a time budget stays local (the
    workers' clocks are not this process's).
    """
    if (
        executor is not None
        and getattr(executor, "name", "local") != "local"
        and deadline is None
        and per_pair_s is None
    ):
        from setup_assist.audit.remote import run_on_executor

        return run_on_executor(executor, searcher, tasks, on_progress)
    _W.update(searcher=searcher, deadline=deadline, per_pair_s=per_pair_s)
    try:
        return _run_tasks(tasks, jobs, on_progress)
    finally:
        _W.clear()


def _run_tasks(tasks: list[Task], jobs: int, on_progress: ProgressCallback | None) -> list[_Outcome]:
    if jobs <= 1 or len(tasks) < 4 * jobs:  # forking costs more than a few searches
        with single_threaded_blas():
            return _run_inline(tasks, on_progress)
    return _run_pool(tasks, jobs, on_progress)


def _run_inline(tasks: list[Task], on_progress: ProgressCallback | None) -> list[_Outcome]:
    if on_progress:
        on_progress(0, len(tasks))
    out = []
    for i, t in enumerate(tasks):
        out.append(_worker_run(t))
        if on_progress:
            on_progress(i + 1, len(tasks))
    return out


def _run_pool(tasks: list[Task], jobs: int, on_progress: ProgressCallback | None) -> list[_Outcome]:
    import multiprocessing as mp
    import os

    if on_progress:
        on_progress(0, len(tasks))
    from setup_assist.signals import forking, pool_initializer

    with forking():  # workers ignore Ctrl-C, die on terminate() and with this process
        pool = mp.get_context("fork").Pool(jobs, initializer=pool_initializer, initargs=(os.getpid(), _worker_init))
    try:
        out = []
        for i, r in enumerate(pool.imap(_worker_run, tasks, chunksize=1)):
            out.append(r)
            if on_progress:
                on_progress(i + 1, len(tasks))
        return out
    finally:
        pool.terminate()
        pool.join()


# ---------------------------------------------------------------------------------------------

#: ``phase`` of the stage-1b mesh samples (the collision stage uses 0 and 1).
_MESH_PHASE = 8
_MESH_CHUNK = 2000


def _mesh_sampling(
    model: RobotModel, pairs: list[tuple[str, str]], opts: AuditOptions
) -> dict[tuple[str, str], tuple[int, int, tuple[float, ...] | None]]:
    """Uniform samples on the mesh geometry for pairs that collided only on the search geometry.

    Each pair is sampled until its first mesh collision or ``max(opts.samples, 200)`` samples;
    chunk ``c`` always holds the same samples (``(seed, phase 8, c)``), so the result does not
    depend on anything else.

    Returns:
        ``{pair: (collisions, samples, first colliding configuration or None)}``.
    """
    from setup_assist.collision.sampling import sample_batch

    n_total = max(int(opts.samples), 200)
    chk = make_checker(model, "mesh", opts.backend, pairs)
    out: dict[tuple[str, str], tuple[int, int, tuple[float, ...] | None]] = {}
    active = list(range(len(pairs)))
    done, c = 0, 0
    while active and done < n_total:
        n = min(_MESH_CHUNK, n_total - done)
        q = sample_batch(model.bounds, n, opts.seed, _MESH_PHASE, c)
        hits = chk.collide(q)
        still = []
        for k in active:
            col = hits[:, k]
            if col.any():
                out[pairs[k]] = (int(col.sum()), done + n, tuple(float(v) for v in q[int(np.argmax(col))]))
            else:
                still.append(k)
        active = still
        done += n
        c += 1
    for k in active:
        out[pairs[k]] = (0, done, None)
    return out


def _structural(model: RobotModel, srdf: Srdf, geo_links: set[str]) -> list[EntryAudit | None]:
    """Verdicts that need only the model; None for entries to examine further."""
    out: list[EntryAudit | None] = []
    seen: dict[tuple[str, str], int | None] = {}
    for d in srdf.disabled:
        base = dict(link1=d.link1, link2=d.link2, reason=d.reason, line=d.line, current_reason="")
        missing = [x for x in (d.link1, d.link2) if not model.has_link(x)]
        if missing:
            out.append(
                EntryAudit(
                    verdict="missing_link",
                    message=f"no link {' or '.join(repr(x) for x in missing)} in the URDF",
                    **base,
                )
            )
            continue
        if d.link1 == d.link2:
            out.append(EntryAudit(verdict="duplicate", message="pairs a link with itself", **base))
            continue
        bare = [x for x in (d.link1, d.link2) if x not in geo_links]
        if bare:
            out.append(
                EntryAudit(
                    verdict="no_geometry",
                    message=f"{' and '.join(repr(x) for x in bare)} {'has' if len(bare) == 1 else 'have'} no collision geometry: the entry does nothing",
                    **base,
                )
            )
            continue
        if d.key in seen:
            where = f" (line {seen[d.key]})" if seen[d.key] else ""
            out.append(EntryAudit(verdict="duplicate", message=f"the pair is already listed{where}", **base))
            continue
        seen[d.key] = d.line
        out.append(None)
    return out


def audit_srdf(
    model: RobotModel,
    srdf: Srdf,
    options: AuditOptions | None = None,
    on_progress: ProgressCallback | None = None,
) -> AuditReport:
    """Judge every ``disable_collisions`` entry of ``srdf`` against ``model``.

    Args:
        model: The robot (meshes loaded).
        srdf: The parsed SRDF (:func:`setup_assist.srdf.parse_srdf`).
        options: Samples, seed, geometry, margin, budget, jobs, ...
        on_progress: ``callback(done, total)``: first over the uniform samples, then over the
            pairs of the targeted search.

    Returns:
        One :class:`EntryAudit` per entry, in file order.
    """
    from setup_assist.collision import CollisionOptions, adjacent_pairs, compute_collision_matrix
    from setup_assist.collision.matrix import default_jobs

    opts = options or AuditOptions()
    t0 = time.perf_counter()
    timing: dict[str, float] = {}
    diags: list[Diagnostic] = []
    if srdf.robot_name != model.name:
        diags.append(
            Diagnostic(
                "warning",
                "srdf-robot-name",
                f"the SRDF is for robot '{srdf.robot_name}', the URDF is '{model.name}'",
                srdf.path,
                None,
            )
        )
    struct = _structural(model, srdf, set(model.collision_links))
    todo = [i for i, v in enumerate(struct) if v is None]
    if not todo:
        timing["total"] = time.perf_counter() - t0
        return AuditReport(model.name, srdf.path, srdf.robot_name, tuple(struct), opts, 0, tuple(diags), timing)  # type: ignore[arg-type]

    # ---- stage 1: the ACM stage over every pair --------------------------------------------
    matrix = compute_collision_matrix(
        model,
        CollisionOptions(
            samples=opts.samples,
            seed=opts.seed,
            min_collision_fraction=opts.min_collision_fraction,
            geometry=opts.geometry,
            backend=opts.backend,
            jobs=opts.jobs,
            decomposition=opts.decomposition,
            falsify=False,  # stage 2 below is that search
            default_hide_limit=None,  # measured below for the entries that need it
            executor=opts.executor,
        ),
        on_progress=on_progress,
    )
    timing["sampling"] = matrix.elapsed_s
    diags.extend(matrix.diagnostics)
    usable = set(matrix.links)
    entries = list(srdf.disabled)
    for i in list(todo):
        d = entries[i]
        bare = [x for x in (d.link1, d.link2) if x not in usable]
        if bare:
            struct[i] = EntryAudit(
                link1=d.link1,
                link2=d.link2,
                reason=d.reason,
                line=d.line,
                verdict="no_geometry",
                current_reason="",
                message=f"{' and '.join(repr(x) for x in bare)}: collision geometry could not be used (see diagnostics)",
            )
            todo.remove(i)
    keys = sorted({entries[i].key for i in todo})
    pos = {k: i for i, k in enumerate(keys)}  # list.index per key is quadratic (96k keys on a 500-link chain)
    adjacent = adjacent_pairs(model)
    acm = {k: matrix.pair(*k) for k in keys}

    # ---- default state on the mesh geometry, and which pairs to search ----------------------
    t1 = time.perf_counter()
    mesh = make_checker(model, "mesh", opts.backend, keys)
    search = (
        mesh if opts.geometry == "mesh" else make_checker(model, opts.geometry, opts.backend, keys, opts.decomposition)
    )
    timing["setup"] = time.perf_counter() - t1
    t1 = time.perf_counter()
    q0 = model.default_configuration()
    default_hits = mesh.collide(q0[None, :])[0] if keys else np.zeros(0, bool)
    pre: dict[tuple[str, str], PairFacts] = {}
    for k, key in enumerate(keys):
        pr = acm[key]
        pre[key] = PairFacts(
            adjacent=key in adjacent,
            default_collides=bool(default_hits[k]),
            acm_reason=pr.reason,
            collisions=pr.collisions,
            samples=pr.samples,
        )
    # the collisions a Default / Always / User entry hides: uniform samples on the meshes
    from setup_assist.audit.judge import effective_reason, justification
    from setup_assist.collision.safety import mesh_collision_rates

    rate_keys = sorted(
        {
            entries[i].key
            for i in todo
            if not pre[entries[i].key].adjacent
            and (
                effective_reason(entries[i].reason) in ("Default", "Always", "User")
                or (entries[i].reason is None and justification(None, pre[entries[i].key]) in ("Default", "Always"))
            )
        }
    )
    rates = mesh_collision_rates(
        model, rate_keys, backend=opts.backend, seed=opts.seed, thresholds=(0.001, 0.01, 0.5), checker=mesh
    )
    for key, rt in rates.items():
        pre[key] = replace(pre[key], hidden=(rt.collisions, rt.samples))
    timing["rates"] = time.perf_counter() - t1
    to_search = sorted(
        {
            entries[i].key
            for i in todo
            if needs_search(entries[i].reason, pre[entries[i].key], check_user=opts.check_user)
        }
    )
    stage1: dict[tuple[str, str], tuple[tuple[float, ...], str]] = {}
    for key in to_search:
        pr = acm[key]
        if pr.witness is not None:
            stage1[key] = (tuple(v for _, v in pr.witness), "default_state" if pr.reason == "Default" else "sampling")
    # stage 1b: pairs seen colliding only on the search geometry get uniform samples on the meshes
    mesh_stats = {}
    if search is not mesh and stage1:
        wkeys = sorted(stage1)
        W = np.array([stage1[k][0] for k in wkeys])
        # each witness against its own pair only (the full answer is witnesses x pairs: 9 GB on
        # a 500-link chain, for its diagonal)
        ok = [bool(mesh.collide(W[i][None, :], only=[pos[k]])[0, 0]) for i, k in enumerate(wkeys)]
        unverified = [k for k, good in zip(wkeys, ok) if not good]
        if unverified:
            mesh_stats = _mesh_sampling(model, unverified, opts)
            for k, (_, _, first) in mesh_stats.items():
                if first is not None:
                    stage1[k] = (first, "sampling")
    tasks = [Task(pos[key], key[0], key[1], *(stage1[key] if key in stage1 else (None, None))) for key in to_search]

    # ---- stages 2-4 ---------------------------------------------------------------------------
    jobs = min(int(opts.jobs) if opts.jobs else default_jobs(), max(1, len(tasks)))
    searcher = PairSearcher(model, keys, search, mesh, opts, opts.geometry)
    n_targeted = sum(1 for t in tasks if t.stage1_witness is None)
    deadline = per_pair = None
    if opts.budget_s is not None:
        deadline = time.monotonic() + opts.budget_s
        per_pair = max(4.0 * opts.budget_s * jobs / max(1, n_targeted), 0.5)
    outcomes = dict(
        zip(
            to_search,
            run_searches(
                searcher,
                tasks,
                jobs=jobs,
                on_progress=on_progress,
                deadline=deadline,
                per_pair_s=per_pair,
                executor=opts.executor,
            ),
        )
    )
    timing["search"] = time.perf_counter() - t1

    names = model.active_joint_names

    def as_dict(q: tuple[float, ...] | None) -> dict[str, float] | None:
        return None if q is None else {n: float(v) for n, v in zip(names, q)}

    results: list[EntryAudit | None] = list(struct)
    for i in todo:
        d = entries[i]
        facts = pre[d.key]
        o = outcomes.get(d.key)
        if o is not None:
            col, ns = (
                (mesh_stats[d.key][0], mesh_stats[d.key][1])
                if d.key in mesh_stats
                else (facts.collisions, facts.samples)
            )
            facts = PairFacts(
                adjacent=facts.adjacent,
                default_collides=facts.default_collides,
                acm_reason=facts.acm_reason,
                collisions=col,
                samples=ns,
                witness=as_dict(o.witness),
                contact=o.contact,
                found_by=o.found_by,
                hull_witness=as_dict(o.hull_witness),
                hull_contact=o.hull_contact,
                # inf when the time budget ran out before the first evaluation: nothing measured
                min_distance=o.min_distance if o.min_distance is not None and np.isfinite(o.min_distance) else None,
                closest=as_dict(o.closest) if o.min_distance is not None and np.isfinite(o.min_distance) else None,
                searched=True,
                search_evaluations=o.evaluations,
                budget_exhausted=o.exhausted,
                hidden=facts.hidden,
            )
        results[i] = judge(d.link1, d.link2, d.reason, d.line, facts, margin=opts.margin, check_user=opts.check_user)
    if any(r is not None and r.budget_exhausted for r in results):
        diags.append(
            Diagnostic(
                "warning",
                "audit-budget",
                f"the time budget ({opts.budget_s} s) cut the targeted search short for some pairs; raise --budget-s "
                "for a complete (and reproducible) search",
            )
        )
    timing["total"] = time.perf_counter() - t0
    log.info("audit: %d entries, %d searched, %.2f s", len(entries), len(tasks), timing["total"])
    return AuditReport(
        robot=model.name,
        srdf_path=srdf.path,
        srdf_robot=srdf.robot_name,
        entries=tuple(r for r in results if r is not None),
        options=opts,
        uniform_samples=matrix.samples + matrix.always_samples,
        diagnostics=tuple(diags),
        timing=timing,
    )
