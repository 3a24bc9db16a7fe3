"""Runs fuzz cases in-process, one after the other, and reports each as a JSON line.

Usage: ``python fuzz_child.py`` reading cases from stdin, one JSON line each,
``{"id": str, "dir": case directory, "out": output directory, "argv": [...], "timeout": s}``, until
end of input (the parent hands the next case to whichever child is free).

For each case it snapshots the case directory (every entry outside ``out``: kind, size, mtime,
content hash of regular files), runs ``setup_assist.cli.main(argv)`` with stdout/stderr captured
and an alarm, and prints ``{"id", "rc", "seconds", "traceback", "changed", "stderr"}`` to the real
stdout as soon as the case ends, so the parent knows which case a crash (a signal) happened in.
The parent sets the memory limit (``RLIMIT_AS``) before this process starts.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import signal
import stat
import sys
import time
from pathlib import Path


class CaseTimeout(BaseException):  # noqa: N818 - not an Exception: main() must not catch it
    """The case ran past its time limit."""


def _alarm(signum, frame):  # noqa: ANN001, ARG001
    raise CaseTimeout


def snapshot(root: Path, skip: Path) -> dict[str, tuple]:
    """Everything under ``root`` except ``skip``: ``{relative path: (kind, size, mtime_ns, sha256)}``."""
    out: dict[str, tuple] = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        d = Path(dirpath)
        if d == skip or skip in d.parents:
            dirnames[:] = []
            continue
        for name in dirnames + filenames:
            p = d / name
            if p == skip:
                continue
            st = os.lstat(p)
            digest = None
            if stat.S_ISREG(st.st_mode):
                digest = hashlib.sha256(p.read_bytes()).hexdigest()
            out[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), st.st_size, st.st_mtime_ns, digest)
    return out


def run_case(case: dict) -> dict:
    from setup_assist.cli import main

    case_dir, out_dir = Path(case["dir"]), Path(case["out"])
    before = snapshot(case_dir, out_dir)
    err, std = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    signal.setitimer(signal.ITIMER_REAL, float(case["timeout"]))
    rc: int | str
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
            try:
                rc = main(case["argv"])
            except SystemExit as e:  # argparse usage errors
                rc = e.code if isinstance(e.code, int) else 2
    except CaseTimeout:
        rc = "timeout"
    except MemoryError:
        rc = "MemoryError"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
    seconds = time.perf_counter() - t0
    after = snapshot(case_dir, out_dir)
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    text = err.getvalue() + std.getvalue()
    return {
        "id": case["id"],
        "rc": rc,
        "seconds": round(seconds, 3),
        "traceback": "Traceback (most recent call last)" in text,
        "changed": changed,
        "stderr": err.getvalue()[-600:],
    }


def main_child() -> None:
    cases = sys.stdin
    real = os.fdopen(os.dup(1), "w", buffering=1)
    signal.signal(signal.SIGALRM, _alarm)
    for line in cases:
        case = json.loads(line)
        real.write(json.dumps({"start": case["id"]}) + "\n")
        real.write(json.dumps(run_case(case)) + "\n")
    real.close()


if __name__ == "__main__":
    main_child()
