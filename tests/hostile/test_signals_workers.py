"""Ctrl-C, SIGTERM and SIGKILL with worker pools (``--jobs 2``): exit 130 with one line, no
worker traceback, and no worker outlives its parent. Subprocesses, one session each."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from hostile_write_helpers import REPO, assert_no_traceback, env

DEMO = REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"


def _session_pids(sid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-s", str(sid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


def _children(pid: int) -> list[int]:
    return [int(p) for p in subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()]


def _start(*args: str, workers: int = 2, extra_env: dict | None = None) -> subprocess.Popen:
    """Start the CLI in its own session; return once ``workers`` worker processes run."""
    p = subprocess.Popen(
        [sys.executable, "-m", "setup_assist", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=env(**(extra_env or {})),
    )
    deadline = time.monotonic() + 120
    while len(_children(p.pid)) < workers:
        if p.poll() is not None or time.monotonic() > deadline:
            out, err = p.communicate()
            pytest.fail(f"workers never started (rc {p.returncode}): {err[-2000:]}")
        time.sleep(0.05)
    time.sleep(0.3)  # let them pick up work
    p.workers = tuple(_children(p.pid))  # type: ignore[attr-defined]
    return p


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[-1][:1] != "Z"  # a zombie is gone, only not reaped yet
    except FileNotFoundError:
        return False


def _wait_gone(sid: int, timeout: float = 20.0, workers: tuple[int, ...] = ()) -> list[int]:
    """Wait until nothing of session ``sid`` and none of ``workers`` (which may run in sessions
    of their own) is alive; kill and return what is left."""

    def left_now() -> list[int]:
        return sorted(set(_session_pids(sid)) | {w for w in workers if _alive(w)})

    deadline = time.monotonic() + timeout
    left = left_now()
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = left_now()
    for pid in left:  # do not leave anything behind, even when the test fails
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return left


def _signal(p: subprocess.Popen, sig: int, *, group: bool = False, timeout: float = 60) -> tuple[str, list[int]]:
    """Send ``sig`` (to the whole process group: a terminal's Ctrl-C), wait for the end; return
    stderr and whatever of the session or its workers is still alive (killed)."""
    if group:
        os.killpg(p.pid, sig)
    else:
        os.kill(p.pid, sig)  # `kill PID` / a CI runner's cancel: the parent only
    try:
        _, err = p.communicate(timeout=timeout)
    finally:
        left = _wait_gone(p.pid, workers=p.workers)
    return err, left


def _assert_stopped_cleanly(p: subprocess.Popen, err: str, left: list[int]) -> None:
    """Exit 130, no traceback from the parent or a worker, no worker left."""
    assert p.returncode == 130, err[-3000:]
    assert_no_traceback(err)
    assert "KeyboardInterrupt" not in err and "BrokenPipeError" not in err, err[-3000:]
    assert not left, f"workers outlived the parent: {left}"


def _assert_workers_die_with_a_sigkilled_parent(p: subprocess.Popen) -> None:
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=30)
    left = _wait_gone(p.pid, timeout=10, workers=p.workers)
    assert not left, f"workers {p.workers} outlived the SIGKILLed parent: {left}"


COLLISIONS = ("collisions", str(DEMO), "--samples", "50000000", "--jobs", "2")


def _decompose(tmp_path) -> tuple[str, ...]:
    return ("decompose", str(DEMO), "-o", str(tmp_path / "dec"), "--jobs", "2", "--no-cache")


@pytest.mark.parametrize(
    ("sig", "group", "line"), [(signal.SIGINT, True, "interrupted"), (signal.SIGTERM, False, "terminated (SIGTERM)")]
)
def test_collisions_pool_stops_on_ctrl_c_and_sigterm(sig, group, line):
    p = _start(*COLLISIONS)
    err, left = _signal(p, sig, group=group)
    _assert_stopped_cleanly(p, err, left)
    assert err.strip().splitlines()[-1] == line, err[-3000:]


def test_collision_workers_die_with_a_sigkilled_parent():
    _assert_workers_die_with_a_sigkilled_parent(_start(*COLLISIONS))


def test_audit_pool_stops_on_sigterm(tmp_path):
    srdf = tmp_path / "demo.srdf"
    r = subprocess.run(
        [sys.executable, "-m", "setup_assist", "collisions", str(DEMO), "--samples", "2000", "-o", str(srdf), "-q"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=300,
    )
    assert r.returncode in (0, 1), r.stderr
    p = _start("audit", str(DEMO), str(srdf), "--jobs", "2", "--samples", "5000000", "--budget-s", "600")  # long enough to be signalled mid-run (20k finished first under some loads)
    err, left = _signal(p, signal.SIGTERM)
    _assert_stopped_cleanly(p, err, left)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_decompose_workers_stop_on_ctrl_c_and_sigterm(tmp_path, sig):
    p = _start(*_decompose(tmp_path), extra_env={"OMP_NUM_THREADS": "1"})
    err, left = _signal(p, sig, group=sig == signal.SIGINT)
    _assert_stopped_cleanly(p, err, left)


def test_decompose_workers_die_with_a_sigkilled_parent(tmp_path):
    _assert_workers_die_with_a_sigkilled_parent(_start(*_decompose(tmp_path), extra_env={"OMP_NUM_THREADS": "1"}))
