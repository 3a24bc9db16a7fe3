"""Helpers of the hostile-input tests: small arms built in the test, packages, limited CLI runs."""

from __future__ import annotations

from pathlib import Path

from setup_assist.cli import main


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
