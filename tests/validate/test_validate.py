"""``validate``: reports (text, JSON, JUnit), exit codes, the check registry, generated packages."""

from __future__ import annotations

import json
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from pkgtools import generate

from setup_assist.cli import main
from setup_assist.runtime import PackageOptions
from setup_assist.validate import CHECKS, DynamicOptions, ValidateOptions, format_text, to_junit, validate_config

REPO = Path(__file__).resolve().parents[2]


def _pp(paths):
    return [a for p in paths for a in ("--package-path", p)]


def test_handmade_package_clean_with_named_pose_plans(handmade_panda):
    root, paths = handmade_panda
    r = validate_config(root, ValidateOptions(package=PackageOptions(package_paths=paths), dynamic_options=DynamicOptions(queries=2, time=1.0)))
    assert r.errors == 0 and r.warnings == 0, [str(f) for f in r.findings]
    arm = r.dynamic["arm"]
    named = [q for q in arm.queries if q.kind == "named"]
    assert len(named) == 3 and all(q.success for q in named)  # ready/extended/left, every pair
    assert arm.percentile_ms(50) is not None and arm.percentile_ms(90) >= arm.percentile_ms(50)
    text = format_text(r)
    assert "dynamic arm (RRTConnect): 5/5 plans succeeded" in text and text.rstrip().endswith("0 info")


def test_cli_reports_and_exit_codes(gen_panda, copy_pkg, tmp_path, capsys):
    root, paths = gen_panda
    js, xml = tmp_path / "v.json", tmp_path / "v.xml"
    rc = main(["validate", str(root), *_pp(paths), "--queries", "2", "--json", str(js), "--junit", str(xml)])
    out = capsys.readouterr().out
    assert rc == 0 and "OK: 0 error(s), 0 warning(s)" in out
    d = json.loads(js.read_text())
    assert d["ok"] is True and d["robot_name"] == "panda" and d["counts"]["error"] == 0
    assert {c["id"] for c in d["checks"]} == set(CHECKS)
    assert d["dynamic"]["arm"]["success_rate"] == 1.0 and d["dynamic"]["arm"]["planning_time_ms_p50"] > 0
    suite = ET.parse(xml).getroot()
    assert suite.tag == "testsuites" and suite.get("failures") == "0"
    cases = suite.findall("./testsuite/testcase")
    names = {c.get("name") for c in cases}
    assert {c for c in CHECKS if CHECKS[c].stage != "dynamic"} <= names and "plan.arm" in names

    bad = copy_pkg(root)
    (bad / "config" / "kinematics.yaml").unlink()
    rc = main(["validate", str(bad), *_pp(paths), "--no-dynamic", "--junit", str(xml), "--json", str(js)])
    out = capsys.readouterr().out
    assert rc == 1 and "error: [kinematics-missing]" in out
    suite = ET.parse(xml).getroot()
    failed = [c for c in suite.iter("testcase") if c.find("failure") is not None]
    assert [c.get("name") for c in failed] == ["kinematics-missing"]
    assert "kinematics.yaml" in failed[0].find("failure").text
    assert json.loads(js.read_text())["ok"] is False
    skipped = [c.get("name") for c in suite.iter("testcase") if c.find("skipped") is not None]
    assert skipped == []  # --no-dynamic: no plan.* cases at all, every static stage ran

    # a warning: exit 0, but 1 with --strict (and a JUnit failure)
    warn = tmp_path / "warn" / root.name
    shutil.copytree(root, warn)
    (warn / ".setup_assistant").unlink()
    rc = main(["validate", str(warn), *_pp(paths), "--no-dynamic", "-q"])
    assert rc == 0
    rc = main(["validate", str(warn), *_pp(paths), "--no-dynamic", "--strict", "--junit", str(xml), "-q"])
    assert rc == 1
    assert any(c.get("name") == "setup-assistant-missing" and c.find("failure") is not None for c in ET.parse(xml).getroot().iter("testcase"))

    assert main(["validate", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main(["validate", str(root), "--queries", "-1"]) == 2


def test_unloadable_robot_skips_dependent_stages(gen_panda, tmp_path):
    root, _ = gen_panda
    r = validate_config(root, ValidateOptions(package=PackageOptions(environ={})))  # no --package-path
    assert "urdf-load" in r.codes()
    assert "--package-path" in next(f.message for f in r.findings if f.code == "urdf-load")
    assert "urdf" not in r.stages and "dynamic" not in r.stages and "srdf" in r.stages
    xml = ET.fromstring(to_junit(r))
    skipped = {c.get("name") for c in xml.iter("testcase") if c.find("skipped") is not None}
    assert "pose-in-collision" in skipped and "srdf-robot-name" in skipped and "srdf-parse" not in skipped


def test_every_check_documented():
    doc = (REPO / "docs" / "validate-ci.md").read_text()
    documented = set(re.findall(r"^\| `([a-z0-9-]+)` \|", doc, flags=re.M))
    assert documented == set(CHECKS), sorted(documented ^ set(CHECKS))


def test_findings_use_registered_ids(handmade_panda, copy_pkg):
    from setup_assist.errors import Diagnostic
    from setup_assist.runtime.package import discover_package
    from setup_assist.validate.static import Context

    root, paths = handmade_panda
    ctx = Context(discover_package(root, PackageOptions(package_paths=paths)))
    with pytest.raises(KeyError, match="unregistered"):
        ctx.extend([Diagnostic("error", "no-such-check", "x")])
    assert all(c.severity in ("error", "warning", "info") for c in CHECKS.values())
    assert all(c.stage in ("files", "urdf", "srdf", "model", "collision", "dynamic") for c in CHECKS.values())


def _demo_copy(tmp_path: Path, *, relative_mesh: bool = False) -> Path:
    """A copy of the bundled robot's description package under ``tmp_path/src``."""
    dst = tmp_path / "src" / "demo_arm"
    shutil.copytree(REPO / "robots" / "demo_arm", dst, ignore=shutil.ignore_patterns("__pycache__"))
    if relative_mesh:  # the mistake the bundled robot once had: a mesh path relative to the xacro file
        macro = dst / "urdf" / "demo_arm_macro.xacro"
        text = macro.read_text()
        assert "package://demo_arm_description/meshes/collision/wrist_1.stl" in text
        macro.write_text(text.replace("package://demo_arm_description/meshes/collision/wrist_1.stl", "../meshes/collision/wrist_1.stl"))
    return dst


def test_generated_demo_arm_validates(tmp_path):
    desc = _demo_copy(tmp_path)
    pkg = generate(desc / "urdf" / "demo_arm.urdf.xacro", tmp_path / "src" / "demo_arm_moveit_config")
    # the description package is a sibling of the config package: found without --package-path
    r = validate_config(pkg, ValidateOptions(package=PackageOptions(environ={}), dynamic_options=DynamicOptions(queries=3, time=1.0)))
    assert r.errors == 0 and r.warnings == 0, [str(f) for f in r.findings]
    assert r.dynamic["arm"].success_rate == 1.0


def test_generated_bundled_robot_validates_in_place(tmp_path):
    """The package generated for robots/demo_arm, with the description found via --package-path."""
    pkg = generate(REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro", tmp_path / "demo_arm_moveit_config")
    opts = ValidateOptions(package=PackageOptions(package_paths=(str(REPO / "robots"),), environ={}), dynamic_options=DynamicOptions(queries=2, time=1.0))
    r = validate_config(pkg, opts)
    assert r.errors == 0 and r.warnings == 0 and r.exit_code(strict=True) == 0, [str(f) for f in r.findings]


def test_relative_mesh_path_is_reported(tmp_path):
    desc = _demo_copy(tmp_path, relative_mesh=True)
    # generate's own self-check refuses this package (exit 1): switched off to validate it
    pkg = generate(desc / "urdf" / "demo_arm.urdf.xacro", tmp_path / "src" / "demo_arm_moveit_config", "--no-self-check")
    r = validate_config(pkg, ValidateOptions(package=PackageOptions(environ={}), dynamic=False))
    found = [f for f in r.findings if f.code in ("mesh-uri-relative", "urdf-load")]
    assert found, [str(f) for f in r.findings]
    assert "../meshes/collision/wrist_1.stl" in found[0].message and "package://" in found[0].message
    assert r.exit_code(strict=True) == 1
