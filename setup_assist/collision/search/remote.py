"""The targeted search on an executor's workers (``--executor dask``): the same search, elsewhere.

A worker on another machine cannot use the forked state the local pool inherits, so it gets a
:class:`SearchContext` through the cluster, once per session: the loaded model (meshes
included), the pairs, the geometry and the options. On first use each worker builds its own
checkers and :class:`~setup_assist.collision.search.searcher.PairSearcher` from it and keeps them,
keyed by the context's content fingerprint, for the session's later tasks and for later runs
of the same search (the last :data:`~setup_assist.executors.WARM_CONTEXTS`; the executor then
ships nothing either). Each task is a strided group of pairs (:func:`~.lockstep.strided_groups`), searched in lockstep from
:data:`~.lockstep.MIN_TASKS` pairs on as locally; outcomes come back in the pairs' order.

Determinism: a pair's search depends only on the seed, the pair and the geometry (its own
generator; no time limit; coal's answers settled per process, see
:func:`setup_assist.collision.backends._settle_coal`), so the results are byte-identical to
the local executor's whichever worker ran which pairs, and a task re-run after a worker died
gives the same outcome.
"""

from __future__ import annotations

import hashlib
import pickle
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from setup_assist.collision.search.lockstep import GROUPS_PER_WORKER, strided_groups
from setup_assist.collision.search.lockstep import MIN_TASKS as LOCKSTEP_MIN_TASKS
from setup_assist.collision.search.searcher import make_searcher
from setup_assist.executors import WARM_CONTEXTS, single_threaded_blas
from setup_assist.model import RobotModel

#: Tasks per worker for searches one after the other (pairs differ a lot in cost: more, smaller
#: tasks balance the load); in lockstep, :data:`~.lockstep.GROUPS_PER_WORKER`.
TASKS_PER_WORKER = 6


@dataclass(frozen=True)
class SearchContext:
    """What a worker needs to search pairs (picklable)."""

    model: RobotModel
    pairs: list[tuple[str, str]]
    geometry: str
    options: Any  # SearchOptions
    fingerprint: str = ""  # of the fields above (:func:`search_context`): the worker's cache key


def search_context(model: RobotModel, pairs: list[tuple[str, str]], geometry: str, options: Any) -> SearchContext:
    """The context of a search, with the content fingerprint its workers keep it under."""
    fp = hashlib.sha256(pickle.dumps((model, pairs, geometry, options), protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()
    return SearchContext(model, pairs, geometry, options, fp)


#: This worker's searchers by context fingerprint (least recently used evicted first).
_SEARCHERS: OrderedDict[str, Any] = OrderedDict()


def _searcher(ctx: SearchContext) -> Any:
    """This worker's searcher for ``ctx`` (built on first use, kept for later tasks and runs)."""
    s = _SEARCHERS.get(ctx.fingerprint)
    if s is None:
        s = make_searcher(ctx.model, ctx.pairs, ctx.geometry, ctx.options)
        _SEARCHERS[ctx.fingerprint] = s
        while len(_SEARCHERS) > WARM_CONTEXTS:
            _SEARCHERS.popitem(last=False)
    _SEARCHERS.move_to_end(ctx.fingerprint)
    return s


def search_tasks(ctx: SearchContext, shared: Any, tasks: tuple) -> list:
    """Worker side: the outcomes of pair tasks, in order (``shared``: True to run them in
    lockstep, :meth:`~.searcher.PairSearcher.run_many`, the same outcomes)."""
    s = _searcher(ctx)
    with single_threaded_blas():
        return s.run_many(list(tasks), None) if shared else [s.run(t, None) for t in tasks]


def run_on_executor(
    executor: Any, searcher: Any, tasks: list, on_progress: Callable[[int, int], None] | None = None
) -> list:
    """Every task's outcome (task order), the searches run on ``executor``'s workers."""
    if on_progress:
        on_progress(0, len(tasks))
    if not tasks:
        return []
    ctx = search_context(searcher.model, list(searcher.pairs), searcher.geometry, searcher.options)
    got: list = [None] * len(tasks)
    done = 0
    with executor.session(ctx, max_tasks=len(tasks)) as session:
        lockstep = len(tasks) >= LOCKSTEP_MIN_TASKS
        per = GROUPS_PER_WORKER if lockstep else TASKS_PER_WORKER
        groups = strided_groups(len(tasks), per * session.workers)
        todo = [tuple(tasks[i] for i in g) for g in groups]
        for res, g in zip(session.map(search_tasks, todo, lockstep or None), groups):
            for i, r in zip(g, res):
                got[i] = r
            done += len(g)
            if on_progress:
                on_progress(done, len(tasks))
    return got
