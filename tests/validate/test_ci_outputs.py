"""``validate --format github --sarif``: a known error on line N of the SRDF is annotated on that
file and line, and the SARIF result has that region (schema-checked)."""

from __future__ import annotations

import json

import pytest

from setup_assist.cli import main

pytestmark = pytest.mark.erd


def _break_srdf(pkg):
    """Point the arm's chain at a link the URDF lacks; return (srdf, line of ``<group name="arm">``,
    the element srdfdom drops, where validate reports it)."""
    (srdf,) = (pkg / "config").glob("*.srdf")
    lines = srdf.read_text(encoding="utf-8").splitlines(keepends=True)
    n = next(i for i, s in enumerate(lines) if 'tip_link="panda_link8"' in s)
    lines[n] = lines[n].replace('"panda_link8"', '"panda_link88"')
    srdf.write_text("".join(lines), encoding="utf-8")
    return srdf, next(i for i, s in enumerate(lines) if '<group name="arm">' in s) + 1


def test_finding_on_srdf_line_n_is_annotated_there_and_in_sarif(
    gen_panda, copy_pkg, tmp_path, monkeypatch, capsys, check_sarif
):
    src, paths = gen_panda
    pkg = copy_pkg(src)
    srdf, line = _break_srdf(pkg)
    summary = tmp_path / "step_summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.delenv("GITHUB_WORKSPACE", raising=False)
    monkeypatch.chdir(tmp_path)
    sarif = tmp_path / "v.sarif"
    args = [
        "validate",
        str(pkg),
        "--no-dynamic",
        "--format",
        "github",
        "--sarif",
        str(sarif),
        "--json",
        str(tmp_path / "v.json"),
    ]
    for p in paths:
        args += ["--package-path", str(p)]
    rc = main(args)
    doc = json.loads((tmp_path / "v.json").read_text())
    (finding,) = [f for f in doc["findings"] if f["line"] == line and "panda_link88" in f["message"]]
    assert finding["severity"] == "error" and rc == 1
    code, level = finding["code"], "error"

    rel = srdf.relative_to(tmp_path).as_posix()
    out = capsys.readouterr().out
    ann = [s for s in out.splitlines() if s.startswith(f"::{level} file={rel},line={line},")]
    assert len(ann) == 1, out
    assert f"title=setup-assist validate%3A [{code}]" in ann[0] and "panda_link88" in ann[0]
    # every finding is annotated (info as ::notice), and the text report still follows
    assert sum(s.startswith("::") for s in out.splitlines()) == len(doc["findings"])
    assert "error(s)" in out.splitlines()[-1]

    log = json.loads(sarif.read_text())
    check_sarif(log)
    run = log["runs"][0]
    rules = run["tool"]["driver"]["rules"]
    assert len(rules) == len({r["id"] for r in rules}) >= 100  # one rule per check id
    (res,) = [r for r in run["results"] if r["ruleId"] == code]
    assert res["level"] == level and rules[res["ruleIndex"]]["id"] == code
    assert rules[res["ruleIndex"]]["helpUri"].endswith("docs/validate-ci.md#checks")
    assert res["locations"][0]["physicalLocation"] == {
        "artifactLocation": {"uri": rel, "uriBaseId": "%SRCROOT%"},
        "region": {"startLine": line},
    }
    assert len(run["results"]) == len(doc["findings"])

    text = summary.read_text()
    assert text.startswith("### setup-assist validate") and f"{rel}:{line}" in text


def test_text_format_writes_no_annotations(gen_panda, tmp_path, monkeypatch, capsys):
    src, paths = gen_panda
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path / "s.md"))
    args = ["validate", str(src), "--no-dynamic"]
    for p in paths:
        args += ["--package-path", str(p)]
    assert main(args) == 0
    assert not any(s.startswith("::") for s in capsys.readouterr().out.splitlines())
    assert not (tmp_path / "s.md").exists()
