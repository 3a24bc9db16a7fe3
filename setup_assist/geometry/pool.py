"""Run mesh jobs in worker processes that are killed when a job overruns its time budget.

CoACD is C++ called through ctypes: a thread running it cannot be interrupted. Jobs
therefore run in separate worker processes (``python -m setup_assist.geometry.worker``,
fresh interpreters: no fork of a multi-threaded parent, no re-import of the caller's
``__main__``), each handling one job at a time over a pipe. The parent waits on the workers'
pipes with a timeout and kills a worker whose analysis + CoACD phase overruns the budget;
the mesh then gets a hull-only job whose fallback reason is recorded, and a fresh worker
takes the killed one's place. Results are indexed by job, so they do not depend on the
number of workers or on completion order.
"""

from __future__ import annotations

import logging
import os
import pickle
import selectors
import struct
import subprocess
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from setup_assist.geometry.job import MeshJob, MeshOutcome
from setup_assist.signals import PARENT_ENV

log = logging.getLogger(__name__)

#: A worker that has not finished importing after this long is considered broken [s].
STARTUP_TIMEOUT_S = 120.0
_HEADER = struct.Struct("<Q")
#: Interpreter arguments that start a worker (``python -m setup_assist.geometry.worker``).
WORKER_ARGS: tuple[str, ...] = ("-m", "setup_assist.geometry.worker")


@dataclass(frozen=True)
class JobResult:
    """What a job produced.

    Attributes:
        outcome: The mesh's pieces, fallback and fidelity.
        elapsed_s: Wall time from the first attempt's start to the final result [s]
            (including a killed attempt and the hull fallback).
    """

    outcome: MeshOutcome
    elapsed_s: float


class JobFailedError(RuntimeError):
    """A job failed in a way no fallback covers (unusable mesh, a hull job failed, no worker).

    Attributes:
        index: Position of the job in the list given to :func:`run_jobs` (-1: not job-specific).
        unusable: True when the mesh itself cannot become convex geometry.
    """

    def __init__(self, index: int, message: str, *, unusable: bool = False):
        self.index = index
        self.unusable = unusable
        super().__init__(message)


def send_message(stream, obj: Any) -> None:
    """Write one length-prefixed pickle to a binary stream and flush it."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def _read_exact(fd: int, n: int) -> bytes | None:
    chunks, got = [], 0
    while got < n:
        b = os.read(fd, min(n - got, 1 << 20))
        if not b:
            return None
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


def _read_message(fd: int) -> Any:
    """Read one message; raise EOFError when the worker is gone."""
    head = _read_exact(fd, _HEADER.size)
    if head is None:
        raise EOFError
    body = _read_exact(fd, _HEADER.unpack(head)[0])
    if body is None:
        raise EOFError
    return pickle.loads(body)  # noqa: S301 - our own child process's output


class _Worker:
    def __init__(self) -> None:
        import setup_assist

        env = dict(os.environ)
        src = str(Path(setup_assist.__file__).resolve().parents[1])
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env[PARENT_ENV] = str(os.getpid())
        self.proc = subprocess.Popen(
            [sys.executable, *WORKER_ARGS],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            bufsize=0,
            # its own session: a terminal's Ctrl-C reaches only us (we stop the workers), never a
            # worker still importing; the worker dies with us (signals.worker_init)
            start_new_session=True,
        )
        self.fd = self.proc.stdout.fileno()  # type: ignore[union-attr]
        self.started = time.monotonic()
        self.ready = False
        self.index: int | None = None
        self.job: MeshJob | None = None
        self.deadline: float | None = None

    def send(self, index: int, job: MeshJob, budget: float | None) -> None:
        self.index, self.job = index, job
        self.deadline = time.monotonic() + budget if budget is not None and job.forced_fallback is None else None
        send_message(self.proc.stdin, job)

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        self._close()

    def close(self) -> None:
        try:
            self.proc.stdin.close()  # type: ignore[union-attr]
        except OSError:
            pass
        try:
            self.proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._close()

    def _close(self) -> None:
        for s in (self.proc.stdin, self.proc.stdout):
            try:
                s.close()  # type: ignore[union-attr]
            except OSError:
                pass

    def exit_reason(self) -> str:
        code = self.proc.wait()
        return f"killed by signal {-code}" if code < 0 else f"exit code {code}"


def run_jobs(
    jobs: Sequence[MeshJob],
    *,
    workers: int,
    time_budget_s: float | None,
    on_done: Callable[[int, JobResult], None] | None = None,
) -> list[JobResult]:
    """Run every job in worker processes, at most ``workers`` at a time.

    Args:
        jobs: The jobs; results come back in the same order.
        workers: Maximum number of concurrent worker processes (>= 1).
        time_budget_s: Per-job budget for the analysis + CoACD phase [s]; None for no limit.
            A job over budget is killed and replaced by a hull-only job (fallback ``timeout``).
        on_done: Called in this process as ``on_done(index, result)`` when a job finishes.

    Raises:
        JobFailedError: a mesh is unusable, a hull-only job failed, or no worker could start.
    """
    results: dict[int, JobResult] = {}
    first_start: dict[int, float] = {}
    budget_hit: set[int] = set()
    queue: deque[tuple[int, MeshJob]] = deque(enumerate(jobs))
    n_workers = max(1, min(workers, len(jobs)))
    pool: list[_Worker] = []
    sel = selectors.DefaultSelector()

    def spawn() -> None:
        w = _Worker()
        pool.append(w)
        sel.register(w.fd, selectors.EVENT_READ, w)

    def retire(w: _Worker, *, kill: bool) -> None:
        sel.unregister(w.fd)
        pool.remove(w)
        w.kill() if kill else w.close()

    def retry_as_hull(index: int, job: MeshJob, reason: str, kind) -> None:
        if job.forced_fallback is not None:
            raise JobFailedError(index, f"{job.label}: even its convex hull failed: {reason}")
        log.warning("%s: %s; using its convex hull", job.label, reason)
        queue.appendleft((index, job.fallback(reason, kind)))

    def busy() -> bool:
        return any(w.job is not None for w in pool)

    try:
        for _ in range(n_workers):
            spawn()
        while queue or busy():
            while len(pool) < n_workers and len(pool) < len(queue) + sum(w.job is not None for w in pool):
                spawn()
            for w in list(pool):
                if w.ready and w.job is None and queue:
                    index, job = queue.popleft()
                    first_start.setdefault(index, time.monotonic())
                    try:
                        w.send(index, job, time_budget_s)
                    except OSError:  # the idle worker died (broken pipe): give the job to another one
                        queue.appendleft((index, job))
                        retire(w, kill=True)
            now = time.monotonic()
            limits = [w.deadline for w in pool if w.deadline is not None]
            limits += [w.started + STARTUP_TIMEOUT_S for w in pool if not w.ready]
            timeout = max(0.0, min(limits) - now) if limits else None
            for key, _ in sel.select(timeout):
                w: _Worker = key.data
                try:
                    msg = _read_message(w.fd)
                except EOFError:
                    msg = ("crash",)
                kind = msg[0]
                if kind == "ready":
                    w.ready = True
                    continue
                if kind == "pieces":
                    w.deadline = None  # CoACD finished: the budget no longer applies
                    continue
                index, job = w.index, w.job
                w.index, w.job, w.deadline = None, None, None
                if kind == "crash":
                    why, was_ready = w.exit_reason(), w.ready
                    retire(w, kill=True)
                    if not was_ready:
                        raise JobFailedError(
                            -1, f"a decomposition worker failed to start ({why}); see its output above"
                        )
                    if job is None:
                        continue  # an idle worker died: a new one is started if work remains
                    retry_as_hull(index, job, f"the CoACD worker died ({why})", "coacd-error")  # type: ignore[arg-type]
                elif kind == "done":
                    outcome: MeshOutcome = msg[1]
                    if index in budget_hit:
                        outcome = replace(outcome, budget_s=float(time_budget_s))  # type: ignore[arg-type]
                    res = JobResult(outcome, time.monotonic() - first_start[index])  # type: ignore[index]
                    results[index] = res  # type: ignore[index]
                    if on_done is not None:
                        on_done(index, res)  # type: ignore[arg-type]
                elif kind == "unusable":
                    raise JobFailedError(index, str(msg[1]), unusable=True)  # type: ignore[arg-type]
                else:
                    retry_as_hull(index, job, f"CoACD failed ({msg[1]})", "coacd-error")  # type: ignore[arg-type]
            now = time.monotonic()
            for w in list(pool):
                if w.job is not None and w.deadline is not None and now >= w.deadline:
                    index, job = w.index, w.job
                    retire(w, kill=True)
                    budget_hit.add(index)  # type: ignore[arg-type]
                    retry_as_hull(index, job, f"time budget of {time_budget_s:g} s exceeded", "timeout")  # type: ignore[arg-type]
                elif not w.ready and now >= w.started + STARTUP_TIMEOUT_S:
                    retire(w, kill=True)
                    raise JobFailedError(-1, f"a decomposition worker did not start within {STARTUP_TIMEOUT_S:g} s")
    finally:
        for w in list(pool):
            retire(w, kill=w.job is not None)
        sel.close()
    return [results[i] for i in range(len(jobs))]


__all__ = ["JobFailedError", "JobResult", "run_jobs", "send_message"]
