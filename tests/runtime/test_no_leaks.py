"""Planning leaves no OMPL objects alive: no nanobind leak report at interpreter exit."""

from __future__ import annotations

import subprocess
import sys


def test_plan_and_validate_leak_nothing(tmp_path, demo_xacro):
    pkg = tmp_path / "pkg"
    robots = demo_xacro.parents[2]
    code = f"""
from setup_assist.cli import main
assert main(["generate", {str(demo_xacro)!r}, "-o", {str(pkg)!r}, "--samples", "500", "-q"]) == 0
from setup_assist.runtime import PackageOptions, PlanRequest, load_planning_model, run_request
from setup_assist.runtime.validity import StateValidity, ValidityOptions
from setup_assist.validate import ValidateOptions, validate_config
pm = load_planning_model({str(pkg)!r}, PackageOptions(package_paths=({str(robots)!r},)))
r = run_request(pm, PlanRequest(group="arm", start="home", goal={{"joint_1": 1.0}}), StateValidity(pm, (), ValidityOptions()))
assert r.success
rep = validate_config({str(pkg)!r}, ValidateOptions(package=PackageOptions(package_paths=({str(robots)!r},))))
assert rep.errors == 0
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "leaked" not in out.stderr, out.stderr[-2000:]
