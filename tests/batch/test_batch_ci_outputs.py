"""``batch --format github --sarif``: every robot's validate/audit findings as annotations and SARIF."""

from __future__ import annotations

import json

import pytest

from setup_assist.cli import main

pytestmark = pytest.mark.erd


def test_batch_sarif_and_annotations_cover_every_robot(
    write_manifest, erd_robot_path, tmp_path, monkeypatch, capsys, check_sarif
):
    pend = erd_robot_path("double_pendulum_description/urdf/double_pendulum.urdf")
    manifest = write_manifest([pend], stages="generate, validate")
    monkeypatch.setenv("GITHUB_WORKSPACE", str(tmp_path))
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path / "summary.md"))
    out, sarif = tmp_path / "out", tmp_path / "fleet.sarif"
    rc = main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q", "--format", "github", "--sarif", str(sarif)])
    assert rc == 0
    validate = json.loads((out / "double_pendulum" / "validate.json").read_text())
    assert validate["findings"], "the test needs a robot with some finding"
    lines = [s for s in capsys.readouterr().out.splitlines() if s.startswith("::")]
    assert len(lines) == len(validate["findings"])
    assert all("double_pendulum: " in s for s in lines)
    log = json.loads(sarif.read_text())
    check_sarif(log)
    results = log["runs"][0]["results"]
    assert sorted(
        (r["ruleId"], r["locations"][0]["physicalLocation"].get("region", {}).get("startLine")) for r in results
    ) == sorted((f["code"], f["line"]) for f in validate["findings"])
    assert (tmp_path / "summary.md").read_text().startswith("### setup-assist batch")
