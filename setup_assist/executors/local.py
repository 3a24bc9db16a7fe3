"""The local executor: forked worker processes on this machine, and the process tunings every
executor shares (one BLAS thread, glibc's malloc thresholds). Re-exported by :mod:`setup_assist.executors`."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from setup_assist.errors import UsageError

log = logging.getLogger(__name__)


def default_jobs() -> int:
    """Every core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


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

    def map(self, fn: Callable, tasks: list, shared: Any = None, *, work: list[float] | None = None) -> Iterator[Any]:
        for t in tasks:
            yield fn(self.context, shared, t)


class _PoolSession:
    def __init__(self, pool, workers: int) -> None:
        self.pool = pool
        self.workers = workers

    def map(self, fn: Callable, tasks: list, shared: Any = None, *, work: list[float] | None = None) -> Iterator[Any]:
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
    def session(self, context: Any, *, max_tasks: int | None = None) -> Iterator[Any]:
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

    def preload(self, modules: tuple[str, ...]) -> None:
        """Nothing to do: forked workers inherit this process's modules."""

    def close(self) -> None:
        """Nothing to release (pools live only as long as a session)."""

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LocalExecutor(jobs={self.jobs})"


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
