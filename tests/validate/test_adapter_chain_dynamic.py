"""validate's dynamic checks go through the package's own adapter chain (ompl_planning.yaml's
request and response adapters, Jazzy's lists and Humble's string), so a chain that fails a
request fails validate."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo_src(tmp_path_factory) -> Path:
    """``src/`` holding the demo arm's description and its generated package (found as siblings)."""
    from setup_assist.cli import main

    src = tmp_path_factory.mktemp("demo") / "src"
    shutil.copytree(REPO / "robots" / "demo_arm", src / "demo_arm", ignore=shutil.ignore_patterns("__pycache__"))
    out = src / "demo_arm_moveit_config"
    urdf = src / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"
    assert main(["generate", str(urdf), "-o", str(out), "--samples", "2000", "--jobs", "1", "-q"]) == 0
    return src


def _pkg_with(demo_src: Path, tmp_path: Path, adapters: str) -> Path:
    src = tmp_path / "src"
    shutil.copytree(demo_src, src)
    pkg = src / "demo_arm_moveit_config"
    ompl = pkg / "config" / "ompl_planning.yaml"
    text = ompl.read_text()
    new, n = re.subn(r"request_adapters:.*?(?=planner_configs:)", adapters, text, count=1, flags=re.S)
    assert n == 1
    ompl.write_text(new)
    return pkg


def _validate(pkg: Path):
    return validate_config(pkg, ValidateOptions(dynamic=True, dynamic_options=DynamicOptions(queries=2, seed=3, time=1.0)))


JAZZY_TYPO = """request_adapters:
  - default_planning_request_adapters/ResolveConstraintFrames
  - default_planning_request_adapters/CheckStartStateBound
response_adapters:
  - default_planning_response_adapters/AddTimeOptimalParameterization
  - default_planning_response_adapters/ValidateSolution
"""

HUMBLE_UNKNOWN = """request_adapters: >-
  default_planner_request_adapters/AddTimeOptimalParameterization
  default_planner_request_adapters/FixStartStateBounds
  default_planner_request_adapters/FixStartStateJiggle
"""


@pytest.mark.parametrize(
    "adapters, bad", [(JAZZY_TYPO, "CheckStartStateBound"), (HUMBLE_UNKNOWN, "FixStartStateJiggle")], ids=["jazzy", "humble"]
)
def test_a_chain_that_does_not_load_fails_every_dynamic_query(demo_src, tmp_path, adapters, bad):
    pkg = _pkg_with(demo_src, tmp_path, adapters)
    r = _validate(pkg)
    (f,) = [f for f in r.findings if f.code == "dynamic-adapter-chain"]
    assert f.severity == "error" and bad in f.message and "refuses every OMPL request" in f.message
    assert f.path.endswith("ompl_planning.yaml") and f.line is not None
    line = (pkg / "config" / "ompl_planning.yaml").read_text().splitlines()[f.line - 1]
    assert bad in line or line.startswith("request_adapters:")  # Humble: one string, the key's line
    assert r.dynamic and all(g.skipped and not g.queries for g in r.dynamic.values())
    assert r.exit_code() == 1


def test_a_failing_response_adapter_fails_validate(demo_src, tmp_path):
    # Ruckig smoothing before the time parameterization: it gets an untimed path and fails
    pkg = _pkg_with(
        demo_src,
        tmp_path,
        """request_adapters:
  - default_planning_request_adapters/CheckStartStateBounds
response_adapters:
  - default_planning_response_adapters/AddRuckigTrajectorySmoothing
  - default_planning_response_adapters/AddTimeOptimalParameterization
  - default_planning_response_adapters/ValidateSolution
""",
    )
    r = _validate(pkg)
    tp = [f for f in r.findings if f.code == "dynamic-time-parameterization"]
    assert tp and all(f.severity == "error" for f in tp), [str(f) for f in r.findings]
    assert "AddRuckigTrajectorySmoothing" in tp[0].message
    arm = r.dynamic["arm"]
    assert arm.queries and all(q.status == "time-parameterization" for q in arm.queries)
    assert r.exit_code() == 1


def test_a_chain_without_time_parameterization_answers_untimed(demo_src, tmp_path):
    # as move_group: no AddTimeOptimalParameterization in the chain, no timing of the plans
    pkg = _pkg_with(
        demo_src,
        tmp_path,
        """request_adapters:
  - default_planning_request_adapters/CheckStartStateBounds
response_adapters:
  - default_planning_response_adapters/ValidateSolution
""",
    )
    r = _validate(pkg)
    arm = r.dynamic["arm"]
    assert arm.queries and all(q.success for q in arm.queries)
    assert all(q.duration_s is None for q in arm.queries)
