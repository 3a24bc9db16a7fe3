"""Where sampling work runs: this machine's processes, or a Dask cluster.

Every parallel sampling stage (collisions, the ACM of ``generate``, the audit's stage 1,
``batch``) hands its work to an :class:`Executor`:

* :class:`LocalExecutor` (``--executor local``, the default): forked worker processes on this
  machine (``--jobs``), or inline for one job. The only place a sampling process pool is made.
* :class:`DaskExecutor` (``--executor dask --scheduler ADDRESS``): tasks on a Dask distributed
  cluster. Workers on other machines cannot see our files, so the *context* (the collision
  engine: kinematics, shape arrays and hulls) is scattered once to every worker, and each task
  carries only its chunk indices and the round's small shared data. A worker that dies costs a
  retry: Dask re-runs its tasks elsewhere, and since a task is a pure function of its inputs
  the result is the same. Workers stay *warm*: each keeps the last :data:`WARM_CONTEXTS`
  contexts it received (unpickled: engine rebuilt, checkers built on first use), keyed by the
  context's content fingerprint; a later session with the same context (a second
  ``collisions`` of the same robot on the same cluster) ships nothing and builds nothing.

Usage (one session per computation)::

    with executor.session(context) as s:
        for result in s.map(fn, tasks, shared):   # in task order, streamed
            ...

``fn(context, shared, task)`` must be a module-level function. Results come back in task
order whatever finished first, so callers fold them deterministically. ``dask`` is imported
only by :class:`DaskExecutor` (``pip install 'setup-assist[dask]'``).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import pickle
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Protocol

from setup_assist.errors import UsageError
from setup_assist.executors.local import (
    LocalExecutor,
    chunk_groups,
    default_jobs,
    make_process_pool,
    single_threaded_blas,
    tune_malloc,
)

__all__ = [
    "DaskExecutor",
    "LocalExecutor",
    "chunk_groups",
    "default_jobs",
    "make_process_pool",
    "single_threaded_blas",
    "tune_malloc",
]

log = logging.getLogger(__name__)

EXECUTORS = ("local", "dask")
DASK_HINT = "the dask executor needs dask and distributed: pip install 'setup-assist[dask]' (or 'dask[distributed]')"


class Session(Protocol):
    """A running computation with its context in place on every worker."""

    workers: int

    def map(self, fn: Callable, tasks: list, shared: Any = None, *, work: list[float] | None = None) -> Iterator[Any]:
        """``fn(context, shared, task)`` for every task; results in task order, as they come.

        ``work``: each task's size in any unit proportional to its cost (a hint: a remote
        session runs a map whose work is below one round trip to the cluster in this process)."""


class Executor(Protocol):
    """Something that runs sessions (see the module docstring)."""

    name: str

    def session(self, context: Any, *, max_tasks: int | None = None):
        """Context manager: a :class:`Session` with ``context`` on every worker."""

    def preload(self, modules: tuple[str, ...]) -> None:
        """Have the workers import ``modules`` in the background (remote executors; not waited for)."""


# ---------------------------------------------------------------------------------------------
# dask


_PREPARED: dict[str, Any] = {}


def _prepare_worker() -> None:
    """Once per worker process: make its defaults fit numpy-heavy tasks (see docs/scale.md).

    * Dask's nanny sets ``MALLOC_TRIM_THRESHOLD_``, which also turns off glibc's adaptive mmap
      threshold: every temporary array above 128 KB is then mmapped and page-faulted afresh
      (half a million faults and ~1.5x the time on the panda at 2e5 samples). We raise the mmap and
      trim thresholds with ``mallopt`` (glibc only; elsewhere nothing happens).
    * The worker's statistical profiler samples every thread's stack every 10 ms under the GIL,
      which slowed these tasks by ~1.7x; it is paused while our tasks run (restored by
      :func:`_restore_worker` at the end of the session).
    """
    if _PREPARED.get("done"):
        return
    _PREPARED["done"] = True
    tune_malloc(256 << 20, 512 << 20)
    try:
        from distributed import get_worker

        pcs = get_worker().periodic_callbacks
        stopped = []
        for name in ("profile", "profile-cycle"):
            pc = pcs.get(name)
            if pc is not None and pc.is_running():
                pc.stop()
                stopped.append(name)
        _PREPARED["stopped"] = stopped
    except (ImportError, ValueError, AttributeError):  # not on a worker (tests calling directly)
        pass


def _restore_worker(dask_worker=None) -> list[str]:
    """Restart the profiler callbacks :func:`_prepare_worker` paused (run through ``client.run``)."""
    names = _PREPARED.pop("stopped", [])
    _PREPARED.pop("done", None)
    if dask_worker is not None:
        for name in names:
            pc = dask_worker.periodic_callbacks.get(name)
            if pc is not None and not pc.is_running():
                pc.start()
    return names


#: Contexts a Dask worker keeps between sessions and runs (least recently used evicted first).
WARM_CONTEXTS = 2
#: This worker process's warm contexts: fingerprint -> the unpickled context.
_WARM: OrderedDict[str, Any] = OrderedDict()
#: Sessions using each warm context right now (pinned contexts are never evicted).
_PINS: dict[str, int] = {}


def context_fingerprint(context: Any) -> str:
    """The content fingerprint of a session context (sha256 of its pickle): equal contexts, equal keys.

    A context may give its own (a ``fingerprint`` attribute) to spare the pickling.
    """
    own = getattr(context, "fingerprint", None)
    if isinstance(own, str) and own:
        return own
    return hashlib.sha256(pickle.dumps(context, protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()


def _keep_warm(fingerprint: str, context: Any) -> Any:
    """Remember ``context`` on this worker (bounded: the least recently used unpinned one goes;
    running tasks keep their own reference)."""
    _WARM[fingerprint] = context
    _WARM.move_to_end(fingerprint)
    for old in [k for k in _WARM if not _PINS.get(k)][: max(0, len(_WARM) - WARM_CONTEXTS)]:
        del _WARM[old]
    return context


def _warm_up(fingerprint: str, context: Any) -> bool:
    """Task run once per worker of a cold session: keep the context warm even where no task of it runs."""
    if _WARM.get(fingerprint) is not context:
        _keep_warm(fingerprint, context)
    return True


def _preload(modules: tuple[str, ...]) -> bool:
    """Task: import ``modules`` on this worker (a later session's first task then does not)."""
    import importlib

    for m in modules:
        try:
            importlib.import_module(m)
        except ImportError:  # the task that needs it reports it
            pass
    return True


def _has_warm(fingerprint: str) -> bool:
    """Whether this worker keeps the context ``fingerprint`` (run through ``client.run``)."""
    return fingerprint in _WARM


def _pin_if_warm(fingerprint: str) -> bool:
    """Whether this worker keeps ``fingerprint``; if so it is pinned (not evicted) until :func:`_unpin`,
    so another client's sessions cannot evict it from under this session's tasks."""
    if fingerprint not in _WARM:
        return False
    _PINS[fingerprint] = _PINS.get(fingerprint, 0) + 1
    return True


def _unpin(fingerprint: str) -> None:
    n = _PINS.get(fingerprint, 0) - 1
    if n > 0:
        _PINS[fingerprint] = n
    else:
        _PINS.pop(fingerprint, None)


def _dask_call(context: Any, fingerprint: str, shared: Any, fn: Callable, task: Any) -> Any:
    _prepare_worker()
    if context is None:  # a warm session: this worker was chosen because it keeps the context
        context = _WARM.get(fingerprint)
        if context is None:
            raise RuntimeError(f"context {fingerprint[:12]} is no longer warm on this worker")
        _WARM.move_to_end(fingerprint)
    elif _WARM.get(fingerprint) is not context:
        context = _keep_warm(fingerprint, context)
    return fn(context, shared, task)


def _dask_timed(context: Any, fingerprint: str, shared: Any, fn: Callable, task: Any) -> tuple[Any, float]:
    """:func:`_dask_call` and the seconds it took (the session learns its tasks' cost from them)."""
    t = time.perf_counter()
    out = _dask_call(context, fingerprint, shared, fn, task)
    return out, time.perf_counter() - t


#: A round trip to the cluster (submit, run, gather) [s] before a session has measured one.
ROUND_TRIP_S = 0.03


class _DaskSession:
    """Tasks on the cluster; a map too small to pay for a round trip runs in this process.

    Each map of the sampling is a round (the next one needs its result), so a round trip per
    round is a fixed cost: 20-50 ms on a loopback cluster, more than the first rounds' work. A
    map that gives its ``work`` runs here instead when its estimated time (work times the seconds
    per unit measured on earlier maps of the same function, here or on the workers) is below what
    the round trip would save. Results are the same: a task is a pure function of its inputs.
    """

    #: Tasks per worker thread the sampling cuts a round into (fewer than locally: a Dask task
    #: costs a few milliseconds of scheduling and transfer; the scheduler's stealing balances).
    tasks_per_worker = 4

    def __init__(self, client, context_future, workers: int, fingerprint: str, warm: list[str] | None, context: Any):
        self.client = client
        self.context = context_future
        self.workers = workers
        self.fingerprint = fingerprint
        self.warm = warm  # workers that keep the context (tasks go only there), or None
        self.local = context  # the context itself, for maps run in this process
        self.round_trip = ROUND_TRIP_S
        self.unit_s: dict[Callable, float] = {}  # seconds per unit of work, per function

    def _run_here(self, fn: Callable, work: float) -> bool:
        u = self.unit_s.get(fn)
        if u is None:  # nothing measured yet: only a map of at most one unit (the first, small rounds)
            return work <= 1.0
        gain = self.workers / (self.workers - 1) if self.workers > 1 else 1.0
        return u * work <= self.round_trip * gain

    def map(self, fn: Callable, tasks: list, shared: Any = None, *, work: list[float] | None = None) -> Iterator[Any]:
        if not tasks:
            return
        total = float(sum(work)) if work is not None else None
        if total is not None and self._run_here(fn, total):
            spent = 0.0
            for t in tasks:
                t0 = time.perf_counter()
                out = fn(self.local, shared, t)
                spent += time.perf_counter() - t0
                yield out
            self.unit_s[fn] = spent / max(total, 1e-9)
            log.debug("inline %s work %.2f %.3f s", fn.__name__, total, spent)
            return
        yield from self._remote(fn, tasks, shared, total)

    def _remote(self, fn: Callable, tasks: list, shared: Any, total: float | None) -> Iterator[Any]:
        client = self.client
        t0 = time.perf_counter()
        # the round's shared data goes to the cluster once, not once per task
        sh = client.scatter(shared, broadcast=True, hash=False) if shared is not None else None
        where = {"workers": self.warm, "allow_other_workers": False} if self.warm else {}
        futures = [
            client.submit(_dask_timed, self.context, self.fingerprint, sh, fn, t, pure=False, retries=2, **where)
            for t in tasks
        ]
        spent, i = 0.0, 0
        try:
            while i < len(futures):  # in task order; every result already finished in one gather
                futures[i].exception()  # waits (gathers nothing); a task's error is raised below
                j = i + 1
                while j < len(futures) and futures[j].done():
                    j += 1
                got = client.gather(futures[i:j])
                for f in futures[i:j]:
                    f.release()
                i = j
                for out, secs in got:
                    spent += secs
                    yield out
        finally:
            for f in futures[i:]:  # only on an early exit (an error, a caller that stopped reading)
                f.cancel()
            if sh is not None:
                sh.release()
        if total:
            self.unit_s[fn] = spent / total
        overhead = time.perf_counter() - t0 - spent / max(1, self.workers)
        self.round_trip = max(0.005, 0.5 * self.round_trip + 0.5 * overhead)
        log.debug("remote %s work %s spent %.3f overhead %.3f", fn.__name__, total, spent, overhead)


class DaskExecutor:
    """Tasks on a Dask distributed cluster.

    Args:
        scheduler: Scheduler address (``tcp://host:8786``), or a ``distributed.Client`` to reuse.
        timeout: Seconds to wait for the scheduler.
    """

    name = "dask"

    def __init__(self, scheduler: Any, timeout: float = 30.0) -> None:
        self.scheduler = scheduler
        self.timeout = timeout
        self._client = None
        self._own = False

    def client(self):
        """The ``distributed.Client`` (connected on first use)."""
        if self._client is not None:
            return self._client
        distributed = import_distributed()
        if isinstance(self.scheduler, distributed.Client):
            self._client = self.scheduler
            return self._client
        try:
            self._client = distributed.Client(self.scheduler, timeout=self.timeout, set_as_default=False)
        except (OSError, TimeoutError) as e:
            raise UsageError(
                f"cannot reach the Dask scheduler at {self.scheduler}: {e}; start one with 'dask scheduler' "
                "and workers with 'dask worker ADDRESS' (docs/scale.md)"
            ) from e
        self._own = True
        return self._client

    def n_workers(self) -> int:
        """Threads over all workers right now (at least 1)."""
        info = self.client().scheduler_info()
        ws = info.get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in ws.values()))

    def _threads(self, workers: list[str]) -> int:
        ws = self.client().scheduler_info().get("workers", {})
        return max(1, sum(int(ws.get(w, {}).get("nthreads", 1)) for w in workers))

    @contextmanager
    def session(self, context: Any, *, max_tasks: int | None = None) -> Iterator[Session]:
        client = self.client()
        if not client.scheduler_info().get("workers"):
            client.wait_for_workers(1, timeout=self.timeout)
        fp = context_fingerprint(context)
        try:
            have = client.run(_pin_if_warm, fp)
        except Exception as e:  # noqa: BLE001 - a worker that cannot answer is treated as cold
            log.debug("could not ask the workers for warm contexts: %s", e)
            have = {}
        warm = sorted(w for w, ok in have.items() if ok)
        if warm and len(warm) == len(have):  # every worker keeps it: ship nothing, build nothing
            fut, threads = None, self._threads(warm)
            log.debug("context %s warm on %d worker(s)", fp[:12], len(warm))
        else:
            fut, warm, threads = client.scatter(context, broadcast=True, hash=False), None, self.n_workers()
            ups = [  # allowed elsewhere: a worker that died meanwhile must not leave the gather waiting
                client.submit(_warm_up, fp, fut, workers=[w], allow_other_workers=True, pure=False)
                for w in sorted(client.scheduler_info().get("workers", {}))
            ]
            try:
                client.gather(ups)
            except Exception as e:  # noqa: BLE001 - a worker gone: it is simply not warm
                log.debug("warming the workers: %s", e)
        try:
            yield _DaskSession(client, fut, threads, fp, warm, context)
        finally:
            if fut is not None:
                fut.release()
            if any(have.values()):
                try:
                    client.run(_unpin, fp, workers=sorted(w for w, ok in have.items() if ok))
                except Exception as e:  # noqa: BLE001 - best effort: a worker may be gone
                    log.debug("could not unpin the warm context: %s", e)
            try:
                client.run(_restore_worker)
            except Exception as e:  # noqa: BLE001 - best effort: a worker may be gone
                log.debug("could not restore the workers' profilers: %s", e)

    def preload(self, modules: tuple[str, ...]) -> None:
        """One task per worker importing ``modules``, not waited for: a cold worker imports what
        the computation's tasks need while this process prepares them (shapes, hulls, engine)."""
        if not modules:
            return
        client = self.client()
        try:
            from distributed import fire_and_forget

            ws = sorted(client.scheduler_info().get("workers", {}))
            fire_and_forget(
                [client.submit(_preload, tuple(modules), workers=[w], allow_other_workers=True, pure=False) for w in ws]
            )
        except Exception as e:  # noqa: BLE001 - only an optimisation
            log.debug("could not preload the workers: %s", e)

    def close(self) -> None:
        """Disconnect (only a client this executor opened)."""
        if self._own and self._client is not None:
            self._client.close()
        self._client = None

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"DaskExecutor({self.scheduler!r})"


def import_distributed():
    """``distributed``, or a :class:`UsageError` with the install hint."""
    try:
        import distributed
    except ImportError as e:
        raise UsageError(DASK_HINT) from e
    return distributed


# ---------------------------------------------------------------------------------------------
# CLI


def add_executor_arguments(group: argparse._ActionGroup | argparse.ArgumentParser) -> None:
    """``--executor`` and ``--scheduler`` (``--jobs`` stays with each command)."""
    group.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="local",
        help="where sampling runs: local worker processes (default, --jobs) or a Dask cluster (--scheduler)",
    )
    group.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="with --executor dask: the scheduler, e.g. tcp://10.0.0.5:8786 (docs/scale.md)",
    )


def executor_from_args(args: argparse.Namespace) -> LocalExecutor | DaskExecutor:
    """The executor the parsed options ask for (usage error for a bad combination)."""
    kind = getattr(args, "executor", "local") or "local"
    scheduler = getattr(args, "scheduler", None)
    if kind == "local":
        if scheduler:
            raise UsageError("--scheduler is only used with --executor dask")
        return LocalExecutor(getattr(args, "jobs", None))
    if not scheduler:
        raise UsageError("--executor dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
    if getattr(args, "jobs", None):
        log.warning("--jobs is ignored with --executor dask (the cluster's workers do the work)")
    import_distributed()
    return DaskExecutor(scheduler)


def resolve(executor: Any, jobs: int | None) -> Any:
    """``executor`` if given, else a :class:`LocalExecutor` of ``jobs``."""
    return executor if executor is not None else LocalExecutor(jobs)
