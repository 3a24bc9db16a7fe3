"""Signals: Ctrl-C and SIGTERM end a run with one line, and no worker outlives its parent.

* The CLI process calls :func:`install_handlers`: SIGTERM (and SIGHUP) raise
  :class:`Terminated`, a ``KeyboardInterrupt``, so the ``finally`` blocks that stop worker
  pools run exactly as for Ctrl-C; the CLI prints one line and exits 130.
* Every worker process calls :func:`worker_init` first (a ``multiprocessing`` pool's
  ``initializer``, or the start of a worker program): it ignores SIGINT (Ctrl-C reaches the
  whole process group; the parent decides and stops the pool), takes SIGTERM's default action
  (``Pool.terminate`` sends it), and asks the kernel to SIGKILL it when its parent dies, so a
  parent killed with SIGKILL leaves no orphan behind (Linux; elsewhere the pools' own
  shutdown is all there is).
* :func:`quiet_shutdown` ignores further signals while the CLI cleans up after the first.
* :func:`deferred` holds Ctrl-C/SIGTERM back while a package is written (a fraction of a
  second), so an interrupted run leaves the old package or the new one with its manifest,
  not a mix; the signal is delivered, and the run stops, right after.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
from collections.abc import Iterator

_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived (handled like Ctrl-C).

    Attributes:
        signum: The signal number.
    """

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _raise_terminated(signum: int, frame) -> None:  # noqa: ARG001 - signal handler signature
    raise Terminated(signum)


def install_handlers() -> dict[int, object]:
    """In the CLI process: SIGTERM and SIGHUP raise :class:`Terminated` (SIGINT: KeyboardInterrupt).

    Returns:
        The previous handlers, for :func:`restore_handlers` (empty when not on the main thread).
    """
    previous: dict[int, object] = {}
    for s, h in (
        (signal.SIGINT, signal.default_int_handler),
        (signal.SIGTERM, _raise_terminated),
        (signal.SIGHUP, _raise_terminated),
    ):
        try:
            previous[s] = signal.signal(s, h)
        except (OSError, ValueError):  # not the main thread (an in-process caller): leave them alone
            pass
    return previous


def restore_handlers(previous: dict[int, object]) -> None:
    """Put back the handlers :func:`install_handlers` replaced."""
    for s, h in previous.items():
        try:
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        except (OSError, ValueError, TypeError):  # pragma: no cover
            pass


def quiet_shutdown() -> None:
    """Ignore SIGINT/SIGTERM/SIGHUP from now on (a second Ctrl-C must not interrupt the cleanup)."""
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        try:
            signal.signal(s, signal.SIG_IGN)
        except (OSError, ValueError):  # pragma: no cover
            pass


def die_with_parent(parent_pid: int | None = None) -> None:
    """Ask the kernel to SIGKILL this process when its parent exits (Linux ``PR_SET_PDEATHSIG``).

    ``parent_pid``: the parent's pid as the caller knew it; if the parent is already gone
    (we were re-parented before the call), exit now.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl
        return
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)


def worker_init(parent_pid: int | None = None) -> None:
    """First thing in every worker process: see the module docstring.

    ``parent_pid`` defaults to ``$SETUP_ASSIST_PARENT_PID`` (set by the pools that start
    worker programs); the signals :func:`forking` blocked are unblocked here.
    """
    if parent_pid is None and os.environ.get(PARENT_ENV, "").isdigit():
        parent_pid = int(os.environ[PARENT_ENV])
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        signal.signal(signal.SIGHUP, signal.SIG_DFL)
    except (OSError, ValueError):  # pragma: no cover
        pass
    die_with_parent(parent_pid)
    try:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _DEFERRED)
    except (OSError, ValueError, AttributeError):  # pragma: no cover
        pass


#: Environment variable through which a pool tells a worker program its parent's pid.
PARENT_ENV = "SETUP_ASSIST_PARENT_PID"


@contextlib.contextmanager
def forking() -> Iterator[None]:
    """Around creating a fork-based pool: SIGINT/SIGTERM/SIGHUP are blocked, so a child forked
    now cannot die of the parent's Python handler (a traceback) before :func:`worker_init`
    runs; the parent gets any such signal right after the ``with`` body."""
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - no pthread_sigmask
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def pool_initializer(parent_pid: int, then=None, *args) -> None:
    """A ``multiprocessing.Pool`` ``initializer``: :func:`worker_init`, then ``then(*args)``.

    Use as ``Pool(n, initializer=pool_initializer, initargs=(os.getpid(), other_init))``.
    """
    worker_init(parent_pid)
    if then is not None:
        then(*args)


_DEFERRED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back for the ``with`` body: they are recorded, and the
    first one is handled as usual when the body ends (SIGKILL cannot be held: temp files
    cover that case). Outside the main thread, where handlers cannot be set, nothing is held."""
    pending: list[int] = []
    old: dict[int, object] = {}
    try:
        for s in _DEFERRED:
            old[s] = signal.signal(s, lambda signum, frame: pending.append(signum))
    except ValueError:  # not the main thread
        for s, h in old.items():
            signal.signal(s, h)
        yield
        return
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if pending:
            _deliver(pending[0], old.get(pending[0]))


def _deliver(signum: int, handler: object) -> None:
    """Handle ``signum`` now as ``handler`` would have."""
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        os.kill(os.getpid(), signum)
