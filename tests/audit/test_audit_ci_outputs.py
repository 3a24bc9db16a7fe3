"""``audit --format github --sarif``: each unsafe entry annotated on its SRDF line; SARIF schema-valid."""

from __future__ import annotations

import json
import shutil

import pytest

from setup_assist.cli import main

pytestmark = pytest.mark.erd


def test_unsafe_entries_are_annotated_on_their_lines(erd, audit_data, tmp_path, monkeypatch, capsys, check_sarif):
    r = erd("panda")
    srdf = tmp_path / "desc" / "panda.srdf"
    srdf.parent.mkdir()
    shutil.copy(audit_data / "panda_planted.srdf", srdf)
    lines = {i + 1: s for i, s in enumerate(srdf.read_text().splitlines()) if 'link2="panda_link6" reason="Never"' in s}
    assert len(lines) == 2  # the two planted unsafe entries
    monkeypatch.setenv("GITHUB_WORKSPACE", str(tmp_path))
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path / "summary.md"))
    sarif = tmp_path / "a.sarif"
    rc = main(
        ["audit", str(r.urdf), "--package-path", str(r.share), str(srdf), "--samples", "0", "--jobs", "1", "-q"]
        + ["--format", "github", "--sarif", str(sarif)]
    )
    assert rc == 1
    out = capsys.readouterr().out.splitlines()
    errors = [s for s in out if s.startswith("::error ")]
    assert len(errors) == 2
    for n in lines:
        (a,) = [s for s in errors if s.startswith(f"::error file=desc/panda.srdf,line={n},")]
        assert "title=setup-assist audit%3A [audit-unsafe]" in a
    log = json.loads(sarif.read_text())
    check_sarif(log)
    run = log["runs"][0]
    unsafe = [x for x in run["results"] if x["ruleId"] == "audit-unsafe"]
    assert sorted(x["locations"][0]["physicalLocation"]["region"]["startLine"] for x in unsafe) == sorted(lines)
    assert all(x["level"] == "error" for x in unsafe)
    assert all(x["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == "desc/panda.srdf" for x in unsafe)
    rule = run["tool"]["driver"]["rules"][unsafe[0]["ruleIndex"]]
    assert rule["id"] == "audit-unsafe" and rule["helpUri"].endswith("docs/audit.md#what-is-checked-entry-by-entry")
    assert "FAILED" in (tmp_path / "summary.md").read_text().splitlines()[0]
