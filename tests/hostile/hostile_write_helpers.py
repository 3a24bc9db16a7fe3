"""Helpers of the tests/hostile write, name and signal tests: small robots and CLI runs."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path
from xml.sax.saxutils import quoteattr

REPO = Path(__file__).resolve().parents[2]


def robot_urdf(robot: str = "r", joints: tuple[str, ...] = ("j1", "j2"), *, raw_names: bool = False) -> str:
    """A revolute chain of boxes; names are XML-quoted (``raw_names``: written as given, e.g. ``&#10;``)."""

    def q(s: str) -> str:
        return f'"{s}"' if raw_names else quoteattr(s)

    links = ["base"] + [f"l{i}" for i in range(len(joints))]
    out = [f"<robot name={q(robot)}>"]
    for ln in links:
        out.append(f'<link name="{ln}"><collision><geometry><box size="0.1 0.1 0.3"/></geometry></collision></link>')
    for i, j in enumerate(joints):
        out.append(
            f'<joint name={q(j)} type="revolute"><parent link="{links[i]}"/><child link="{links[i + 1]}"/>'
            '<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        )
    out.append("</robot>")
    return "\n".join(out) + "\n"


def description_package(root: Path, robot: str = "r", joints=("j1", "j2"), *, raw_names: bool = False) -> Path:
    """``root/rdesc`` (a ROS package holding ``urdf/r.urdf``); returns the URDF's path."""
    pkg = root / "rdesc"
    (pkg / "urdf").mkdir(parents=True, exist_ok=True)
    (pkg / "package.xml").write_text('<package format="3"><name>rdesc</name></package>\n')
    urdf = pkg / "urdf" / "r.urdf"
    urdf.write_text(robot_urdf(robot, tuple(joints), raw_names=raw_names), encoding="utf-8")
    return urdf


def env(**extra: str) -> dict[str, str]:
    """The environment of a CLI subprocess: this checkout first on the path."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    e.update(extra)
    return e


def run_cli(*args: str | Path, timeout: float = 300, cwd: Path | None = None, **extra_env: str):
    """``python -m setup_assist ARGS`` in a subprocess (text output captured)."""
    return subprocess.run(
        [sys.executable, "-m", "setup_assist", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=env(**extra_env),
    )


def snapshot(root: Path) -> dict[str, tuple]:
    """``{relative path: (kind, content hash or link target)}`` of everything under ``root``."""
    out: dict[str, tuple] = {}
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = ("link", os.readlink(p))
            elif p.is_dir():
                out[rel] = ("dir",)
            elif p.is_file():
                out[rel] = ("file", hashlib.sha256(p.read_bytes()).hexdigest())
            else:
                out[rel] = ("special", p.stat().st_mode)
    return out


def assert_no_traceback(stderr: str) -> None:
    """No Python traceback and no 'internal error' (exit 3) text in the output."""
    assert "Traceback" not in stderr, stderr
    assert "internal error" not in stderr, stderr
