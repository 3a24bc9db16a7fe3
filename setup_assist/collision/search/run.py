"""``run_searches``: the targeted search of many pairs, inline, in forked workers or on an executor.

The one entry point of the targeted search: the audit and the collision stage's falsification
(:mod:`.falsify`) both call it. Worker state lives in module globals set before forking.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from setup_assist.collision.search import remote
from setup_assist.collision.search.lockstep import GROUPS_PER_WORKER, strided_groups
from setup_assist.collision.search.lockstep import MIN_TASKS as LOCKSTEP_MIN_TASKS
from setup_assist.collision.search.searcher import PairSearcher
from setup_assist.collision.search.types import Outcome, Task
from setup_assist.executors import single_threaded_blas
from setup_assist.signals import forking, pool_initializer

ProgressCallback = Callable[[int, int], None]

_W: dict[str, Any] = {}


#: Pairs per lockstep group, at most (a group's searches advance together; results do not depend on it).
LOCKSTEP_GROUP = 4096


def _lockstep(n_tasks: int) -> bool:
    """Whether the searches run in lockstep: no time limit (its clock is per pair), enough pairs."""
    return _W["deadline"] is None and _W["per_pair_s"] is None and n_tasks >= LOCKSTEP_MIN_TASKS


def _worker_run_group(tasks: list[Task]) -> list[Outcome]:
    """:meth:`~.searcher.PairSearcher.run_many` of ``tasks`` (no time limit)."""
    return _W["searcher"].run_many(tasks, None)


def _groups(tasks: list[Task], n_groups: int) -> list[list[Task]]:
    """``tasks`` in :func:`~.lockstep.strided_groups` of at least ``n_groups`` groups, none over
    :data:`LOCKSTEP_GROUP` tasks; :func:`_ungroup` puts the outcomes back in task order."""
    n = len(tasks)
    return [[tasks[i] for i in g] for g in strided_groups(n, max(n_groups, -(-n // LOCKSTEP_GROUP)))]


def _ungroup(results: list[list[Outcome]]) -> list[Outcome]:
    """The outcomes of :func:`_groups`' groups, in the order of the tasks."""
    g = len(results)
    out: list[Outcome] = [None] * sum(len(r) for r in results)  # type: ignore[list-item]
    for i, r in enumerate(results):
        out[i::g] = r
    return out


def _worker_run(task: Task) -> Outcome:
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
) -> list[Outcome]:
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
        return remote.run_on_executor(executor, searcher, tasks, on_progress)
    _W.update(searcher=searcher, deadline=deadline, per_pair_s=per_pair_s)
    try:
        return _run_tasks(tasks, jobs, on_progress)
    finally:
        _W.clear()


def _run_tasks(tasks: list[Task], jobs: int, on_progress: ProgressCallback | None) -> list[Outcome]:
    if jobs <= 1 or len(tasks) < 4 * jobs:  # forking costs more than a few searches
        with single_threaded_blas():
            return _run_inline(tasks, on_progress)
    return _run_pool(tasks, jobs, on_progress)


def _run_inline(tasks: list[Task], on_progress: ProgressCallback | None) -> list[Outcome]:
    if on_progress:
        on_progress(0, len(tasks))
    out = []
    if _lockstep(len(tasks)):
        done: list[list[Outcome]] = []
        for group in _groups(tasks, 4 if on_progress else 1):
            done.append(_worker_run_group(group))
            if on_progress:
                on_progress(sum(map(len, done)), len(tasks))
        return _ungroup(done)
    for i, t in enumerate(tasks):
        out.append(_worker_run(t))
        if on_progress:
            on_progress(i + 1, len(tasks))
    return out


def _run_pool(tasks: list[Task], jobs: int, on_progress: ProgressCallback | None) -> list[Outcome]:
    import multiprocessing as mp
    import os

    if on_progress:
        on_progress(0, len(tasks))
    with forking():  # workers ignore Ctrl-C, die on terminate() and with this process
        pool = mp.get_context("fork").Pool(jobs, initializer=pool_initializer, initargs=(os.getpid(), _worker_init))
    try:
        out = []
        if _lockstep(len(tasks)):
            done: list[list[Outcome]] = []
            for rs in pool.imap(_worker_run_group, _groups(tasks, GROUPS_PER_WORKER * jobs), chunksize=1):
                done.append(rs)
                if on_progress:
                    on_progress(sum(map(len, done)), len(tasks))
            return _ungroup(done)
        for i, r in enumerate(pool.imap(_worker_run, tasks, chunksize=1)):
            out.append(r)
            if on_progress:
                on_progress(i + 1, len(tasks))
        return out
    finally:
        pool.terminate()
        pool.join()
