"""Helpers of the hostile-input tests: small arms built in the test, packages, limited CLI runs."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

from setup_assist.cli import main

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
MEMORY_LIMIT = 3 << 30  # bytes of address space per child process


def chain_urdf(n: int, limit: float, name: str = "arm") -> str:
    """A chain of ``n`` revolute joints (alternating z/y axes) of range ``±limit``, cylinder links."""
    links = ['<link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>']
    joints = []
    for i in range(n):
        links.append(
            f'<link name="l{i}"><collision><origin xyz="0 0 0.05"/>'
            '<geometry><cylinder radius="0.02" length="0.1"/></geometry></collision></link>'
        )
        parent = "base" if i == 0 else f"l{i - 1}"
        axis = "0 1 0" if i % 2 else "0 0 1"
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 {0.1 if i else 0.05}"/><axis xyz="{axis}"/>'
            f'<limit lower="{-limit}" upper="{limit}" effort="1" velocity="1"/></joint>'
        )
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(links + joints) + "\n</robot>\n"


def generate_pkg(root: Path, urdf_text: str) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    urdf = root / "arm.urdf"
    urdf.write_text(urdf_text)
    out = root / "arm_moveit_config"
    assert main(["generate", str(urdf), "-o", str(out), "--samples", "300", "-q"]) == 0
    return out


def run_limited(argv: list[str], *, memory: int = 2 << 30, timeout: float = 120.0) -> tuple[int, str]:
    """Run the CLI in a child process with an address-space limit and a timeout: ``(rc, stdout + stderr)``.

    For inputs that, were a guard missing, would eat the machine (alias bombs, absurd ranges):
    the child dies instead, and the test fails on its return code.
    """
    import os
    import resource
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[2]

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    env = {**os.environ, "PYTHONPATH": str(repo), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    p = subprocess.run(
        [sys.executable, "-m", "setup_assist", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        preexec_fn=limit,
    )
    return p.returncode, p.stdout + p.stderr


def _limit_memory() -> None:  # runs in the child before exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_in_children(cases: list[dict], tmp: Path, workers: int = 2) -> list[dict]:
    """Run ``cases`` (see ``fuzz_child.py``) in ``workers`` child processes, each limited to
    :data:`MEMORY_LIMIT` of address space; a child killed by a signal is reported for the case it
    was in, and a new one takes its place. Returns the results in the order of ``cases``.

    One thread per child hands it the next case as soon as it answers the last one, so the children
    share the work whatever each case costs (a fixed split left one child with every ``collisions``
    case) and no child blocks on a full pipe. ``tmp`` is unused (kept for the callers)."""
    import contextlib
    import queue
    import threading

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}  # fmt: skip
    todo: queue.SimpleQueue = queue.SimpleQueue()
    for c in cases:
        todo.put(c)
    results: dict[str, dict] = {}

    def died(case: dict, rc: int) -> dict:
        return {"id": case["id"], "rc": f"process died (returncode {rc})", "traceback": False,
                "changed": [], "seconds": None, "stderr": ""}  # fmt: skip

    def feed() -> None:
        p = None
        try:
            while True:
                try:
                    case = todo.get_nowait()
                except queue.Empty:
                    return
                if p is None:
                    p = subprocess.Popen(
                        [sys.executable, str(HERE / "fuzz_child.py")],
                        stdin=subprocess.PIPE,
                        stdout=subprocess.PIPE,
                        stderr=subprocess.DEVNULL,
                        env=env,
                        preexec_fn=_limit_memory,
                        text=True,
                    )
                answer = None
                try:
                    p.stdin.write(json.dumps(case) + "\n")
                    p.stdin.flush()
                    for line in p.stdout:
                        msg = json.loads(line)
                        if "start" not in msg:
                            answer = msg
                            break
                except BrokenPipeError:
                    pass
                if answer is None:  # the process died inside the case: a new one runs the rest
                    results[case["id"]] = died(case, p.wait())
                    p = None
                else:
                    results[answer["id"]] = answer
        finally:
            if p is not None:
                with contextlib.suppress(BrokenPipeError):
                    p.stdin.close()
                p.wait()

    threads = [threading.Thread(target=feed) for _ in range(workers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return [results[c["id"]] for c in cases]
