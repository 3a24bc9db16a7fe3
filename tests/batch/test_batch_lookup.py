"""A fleet manifest without ``package_paths``: each stage reads what the stage before it wrote
with the same package lookup (the description's own package, found beside the description)."""

from __future__ import annotations

import json

from batch_helpers import DEMO

from setup_assist.cli import main

MANIFEST = """\
stages: [{stages}]
defaults:
  options: {{samples: 300, seed: 1, timestamp: 0}}
  validate: {{dynamic: false}}
robots:
  - {{name: demo, path: {path}, xacro_args: {{with_gripper: 'false'}}}}
"""


def _run(tmp_path, stages: str) -> dict:
    manifest = tmp_path / f"fleet_{stages.replace(', ', '_')}.yaml"
    manifest.write_text(MANIFEST.format(stages=stages, path=DEMO), encoding="utf-8")
    main(["batch", str(manifest), "-o", str(tmp_path / "out"), "-j", "1", "-q"])
    (robot,) = json.loads((tmp_path / "out" / "summary.json").read_text())["robots"]
    return {s["stage"]: s for s in robot["stages"]}


def test_validate_reads_what_generate_wrote_without_package_paths(tmp_path):
    stages = _run(tmp_path, "generate, validate")
    urdf_xacro = (tmp_path / "out" / "demo" / "demo_moveit_config" / "config").glob("*.urdf.xacro")
    assert any("$(find demo_arm_description)" in f.read_text() for f in urdf_xacro)
    assert stages["generate"]["status"] == "ok", stages["generate"]
    assert stages["validate"]["status"] == "ok", stages["validate"]["message"]
    report = json.loads((tmp_path / "out" / "demo" / "validate.json").read_text())
    assert not [f for f in report["findings"] if f["code"] == "urdf-load"], report["findings"]
    # a later run of validate alone on the package finds the description the same way
    again = _run(tmp_path, "validate")
    assert again["validate"]["status"] == "ok", again["validate"]["message"]
