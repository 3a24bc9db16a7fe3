"""The templates ship inside the wheel, and ``generate`` renders from an installed copy."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from emit_helpers import REPO


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(REPO)]
    if importlib.util.find_spec("hatchling") is not None:
        cmd.insert(4, "--no-build-isolation")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        pytest.skip(f"cannot build the wheel here (needs hatchling): {r.stderr.strip()[-300:]}")
    (whl,) = out.glob("setup_assist-*.whl")
    return whl


def test_wheel_contains_every_template(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    templates = sorted(
        p.relative_to(REPO / "templates").as_posix() for p in (REPO / "templates").rglob("*") if p.is_file()
    )
    assert templates, "no templates in the source tree"
    missing = [t for t in templates if f"setup_assist/templates/{t}" not in names]
    assert not missing, f"templates missing from the wheel: {missing}"


def test_generate_from_the_installed_wheel(wheel, tmp_path, demo_xacro):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    out = tmp_path / "pkg"
    code = (
        "import sys, setup_assist, setup_assist.resources as r\n"
        f"assert setup_assist.__file__.startswith({str(site)!r}), setup_assist.__file__\n"
        f"assert str(r.templates_dir()) == {str(site / 'setup_assist' / 'templates')!r}, r.templates_dir()\n"
        "from setup_assist.cli import main\n"
        f"sys.exit(main(['generate', {str(demo_xacro)!r}, '-o', {str(out)!r}, '--samples', '200', '-q', '--jobs', '1']))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (out / "config/demo_arm.srdf").is_file() and (out / ".setup_assistant").is_file()
    assert len(list((out / "launch").glob("*.launch.py"))) == 8
