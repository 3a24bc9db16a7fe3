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
import os
import pickle
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any, Protocol

from setup_assist.errors import UsageError

log = logging.getLogger(__name__)

EXECUTORS = ("local", "dask")
DASK_HINT = "the dask executor needs dask and distributed: pip install 'setup-assist[dask]' (or 'dask[distributed]')"


def default_jobs() -> int:
    """Every core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Session(Protocol):
    """A running computation with its context in place on every worker."""

    workers: int

    def map(self, fn: Callable, tasks: list, shared: Any = None) -> Iterator[Any]:
        """``fn(context, shared, task)`` for every task; results in task order, as they come."""


class Executor(Protocol):
    """Something that runs sessions (see the module docstring)."""

    name: str

    def session(self, context: Any, *, max_tasks: int | None = None):
        """Context manager: a :class:`Session` with ``context`` on every worker."""


# ---------------------------------------------------------------------------------------------
# local: forked processes (the context is inherited, never pickled)

_CTX: dict[str, Any] = {}


def _local_call(item: tuple[Callable, Any, Any]) -> Any:
    fn, shared, task = item
    return fn(_CTX["context"], shared, task)


class _InlineSession:
    workers = 1

    def __init__(self, context: Any) -> None:
        self.context = context

    def map(self, fn: Callable, tasks: list, shared: Any = None) -> Iterator[Any]:
        for t in tasks:
            yield fn(self.context, shared, t)


class _PoolSession:
    def __init__(self, pool, workers: int) -> None:
        self.pool = pool
        self.workers = workers

    def map(self, fn: Callable, tasks: list, shared: Any = None) -> Iterator[Any]:
        if len(tasks) <= 1:
            for t in tasks:
                yield _local_call((fn, shared, t))
            return
        # imap streams results in order: nothing waits in memory beyond the pool's queue
        yield from self.pool.imap(_local_call, [(fn, shared, t) for t in tasks], chunksize=1)


def make_process_pool(jobs: int, initializer: Callable | None = None):
    """A forked ``multiprocessing`` pool of ``jobs`` workers, or None where there is no fork.

    The one place sampling pools are created (so signal handling can wrap it). The garbage
    collector is frozen while forking so the children do not touch (and copy) inherited pages.
    """
    import gc
    import multiprocessing as mp

    try:
        ctx = mp.get_context("fork")
    except ValueError:  # pragma: no cover - no fork (Windows): run inline
        log.warning("no 'fork' start method on this platform: computing in one process")
        return None
    from setup_assist.signals import forking, pool_initializer

    gc.freeze()
    try:
        # workers ignore Ctrl-C, die on terminate() and with this process (setup_assist.signals)
        with forking():
            return ctx.Pool(jobs, initializer=pool_initializer, initargs=(os.getpid(), initializer))
    finally:
        gc.unfreeze()


class LocalExecutor:
    """Worker processes on this machine (``jobs``; None = every core, 1 = inline)."""

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        if jobs is not None and int(jobs) < 1:
            raise UsageError(f"--jobs must be >= 1, got {jobs}")
        self.jobs = int(jobs) if jobs else default_jobs()

    @contextmanager
    def session(self, context: Any, *, max_tasks: int | None = None) -> Iterator[Session]:
        jobs = self.jobs if max_tasks is None else max(1, min(self.jobs, int(max_tasks)))
        if jobs <= 1:
            yield _InlineSession(context)
            return
        _CTX["context"] = context  # inherited by the forked workers
        pool = make_process_pool(jobs)
        try:
            if pool is None:  # pragma: no cover - no fork
                yield _InlineSession(context)
            else:
                yield _PoolSession(pool, jobs)
        finally:
            if pool is not None:
                pool.terminate()
                pool.join()
            _CTX.clear()

    def close(self) -> None:
        """Nothing to release (pools live only as long as a session)."""

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LocalExecutor(jobs={self.jobs})"


# ---------------------------------------------------------------------------------------------
# dask


_PREPARED: dict[str, Any] = {}


def single_threaded_blas():
    """A context limiting BLAS to one thread (``threadpoolctl``), or a no-op without it.

    The collision engine's and the targeted search's matrix products are small: OpenBLAS's
    thread pool gains nothing on them, and its spinning threads fight the worker processes for
    the cores (threaded OpenBLAS cost about 50 % more CPU time on talos' sampling; the panda
    audit's L-BFGS-B search, thousands of tiny calls, ran 3-10x slower on a busy 2-core machine).
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


_MALLOC_TUNED: dict[str, tuple[int, int]] = {}


def tune_malloc(mmap_threshold: int = 64 << 20, trim_threshold: int = 128 << 20) -> None:
    """Keep numpy's temporary arrays below ``mmap_threshold`` on the heap (glibc ``mallopt``).

    glibc serves every allocation above its mmap threshold (128 KB until the adaptive rule
    raises it) with a fresh ``mmap``, and page-faults it in again on every use: the collision
    engine's per-slice arrays (a few MB) then cost 1.1 million minor faults and 1.6 s of system
    time per 200,000 talos samples, 11 % of the wall time; with 64 MB, 29,000 faults, 0.1 s, and
    the same peak memory (160 vs 163 MB). Inherited by forked workers;
    elsewhere than glibc nothing happens. Repeated calls with the same thresholds do nothing.
    """
    if _MALLOC_TUNED.get("thresholds") == (mmap_threshold, trim_threshold):
        return
    _MALLOC_TUNED["thresholds"] = (mmap_threshold, trim_threshold)
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-3, int(mmap_threshold))  # M_MMAP_THRESHOLD
        libc.mallopt(-1, int(trim_threshold))  # M_TRIM_THRESHOLD
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        pass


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


class _DaskSession:
    def __init__(self, client, context_future, workers: int, fingerprint: str, warm: list[str] | None) -> None:
        self.client = client
        self.context = context_future
        self.workers = workers
        self.fingerprint = fingerprint
        self.warm = warm  # workers that keep the context (tasks go only there), or None

    def map(self, fn: Callable, tasks: list, shared: Any = None) -> Iterator[Any]:
        if not tasks:
            return
        client = self.client
        # the round's shared data goes to the cluster once, not once per task
        sh = client.scatter(shared, broadcast=True, hash=False) if shared is not None else None
        where = {"workers": self.warm, "allow_other_workers": False} if self.warm else {}
        futures = [
            client.submit(_dask_call, self.context, self.fingerprint, sh, fn, t, pure=False, retries=2, **where)
            for t in tasks
        ]
        try:
            for f in futures:
                yield f.result()
                f.release()
        finally:
            for f in futures:
                f.cancel()
            if sh is not None:
                sh.release()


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
            ups = [
                client.submit(_warm_up, fp, fut, workers=[w], allow_other_workers=False, pure=False)
                for w in sorted(client.scheduler_info().get("workers", {}))
            ]
            try:
                client.gather(ups)
            except Exception as e:  # noqa: BLE001 - a worker gone: it is simply not warm
                log.debug("warming the workers: %s", e)
        try:
            yield _DaskSession(client, fut, threads, fp, warm)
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


def chunk_groups(items: Iterable[int], n_groups: int) -> list[list[int]]:
    """Split ``items`` into at most ``n_groups`` contiguous, nearly equal runs (order kept)."""
    items = list(items)
    n = max(1, min(int(n_groups), len(items)))
    out, start = [], 0
    for k in range(n):
        size = len(items) // n + (1 if k < len(items) % n else 0)
        out.append(items[start : start + size])
        start += size
    return [g for g in out if g]
