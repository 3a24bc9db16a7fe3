"""The wheel works on its own: built as a user builds it (``python -m build``), installed with
``--no-deps`` into a fresh venv outside the checkout, it runs generate -> validate -> plan -> report
on an example-robot-data robot from a directory outside the checkout.

The fresh venv gets the lock's packages without a download: one ``.pth`` file puts the project
venv's site-packages on its path (after its own, so the installed wheel wins) and replays that
site's other ``.pth`` files (cmeel's, for coal and pinocchio) except the editable install's, so
the checkout itself is never importable (fixtures ``wheel`` and ``fresh_venv`` in tests/conftest.py).
A template or asset left outside ``setup_assist/`` fails here.
"""

from __future__ import annotations

import os
import subprocess
import zipfile

import pytest
from emit_helpers import REPO

pytestmark = pytest.mark.erd


def test_wheel_contains_every_template(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    templates = sorted(
        p.relative_to(REPO / "templates").as_posix() for p in (REPO / "templates").rglob("*") if p.is_file()
    )
    assert templates, "no templates in the source tree"
    missing = [t for t in templates if f"setup_assist/templates/{t}" not in names]
    assert not missing, f"templates missing from the wheel: {missing}"
    assert not [n for n in names if n.startswith(("tests/", "robots/", "benchmarks/"))]


def test_installed_wheel_runs_the_pipeline_outside_the_checkout(fresh_venv, erd, tmp_path):
    r = erd("panda")
    cli = fresh_venv / "bin" / "setup-assist"
    assert cli.is_file(), "the wheel installs no setup-assist console script"
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def run(*args: str) -> subprocess.CompletedProcess:
        p = subprocess.run([str(cli), *args], capture_output=True, text=True, timeout=300, cwd=work, env=env)
        assert p.returncode == 0, f"setup-assist {' '.join(args)}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
        return p

    # the installed copy runs, not the checkout, and its templates are the wheel's
    code = (
        "import setup_assist, setup_assist.resources as r, sys; "
        "print(setup_assist.__file__); print(r.templates_dir()); print('\\n'.join(sys.path))"
    )
    p = subprocess.run(
        [str(fresh_venv / "bin" / "python"), "-c", code], capture_output=True, text=True, cwd=work, env=env, check=True
    )
    mod, templates, *path = p.stdout.splitlines()
    assert mod.startswith(str(fresh_venv)) and templates.startswith(str(fresh_venv)), p.stdout
    assert str(REPO) not in path, "the checkout is importable from the fresh venv"
    assert run("--version").stdout.startswith("setup-assist ")

    share = ["--package-path", str(r.share)]
    pkg = work / "panda_moveit_config"
    run("generate", str(r.urdf), "-o", str(pkg), *share, "--samples", "2000", "--jobs", "1", "-q")
    assert (pkg / "config" / "panda.srdf").is_file() and len(list((pkg / "launch").glob("*.launch.py"))) == 8
    v = run("validate", str(pkg), *share, "--queries", "2", "--junit", "validate.xml")
    assert "OK: 0 error(s)" in v.stdout and (work / "validate.xml").is_file()
    run(
        "plan",
        str(pkg),
        *share,
        "--group",
        "arm",
        "--goal-joints",
        "panda_joint1=0.5,panda_joint4=-1.5",
        "--json",
        "plan.json",
    )
    assert '"success": true' in (work / "plan.json").read_text()
    run("report", str(r.urdf), *share, "--package", str(pkg), "-o", "report.html")
    html = (work / "report.html").read_text()
    assert html.lower().startswith("<!doctype html>") and "panda_link0" in html and "data:image/png;base64," in html
