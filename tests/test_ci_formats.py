"""setup_assist.ci_formats: workflow-command escaping, the step summary, SARIF shape (schema-checked)."""

from __future__ import annotations

import re

from setup_assist.ci_formats import (
    AUDIT_DOC,
    VALIDATE_DOC,
    CiFinding,
    CiRule,
    escape_data,
    escape_property,
    github_annotations,
    markdown_summary,
    sarif_log,
    write_step_summary,
)

REPO_DOCS = __import__("pathlib").Path(__file__).resolve().parents[1] / "docs"


def test_workflow_command_escaping():
    assert escape_data("50% done\r\nnext") == "50%25 done%0D%0Anext"
    assert escape_property("a:b,c%\n") == "a%3Ab%2Cc%25%0A"
    # a message may keep ':' and ',' (only properties escape them)
    assert escape_data("x: y, z") == "x: y, z"


def test_annotation_names_file_line_and_escapes(tmp_path, monkeypatch):
    monkeypatch.setenv("GITHUB_WORKSPACE", str(tmp_path))
    f = tmp_path / "pkg" / "config" / "a,b:c.srdf"
    out = github_annotations(
        [
            CiFinding("error", "srdf-x", "line one\nline two 100%", str(f), 7, "T"),
            CiFinding("note", "info-y", "fyi", None, None),
        ],
        tool="validate",
    )
    lines = out.splitlines()
    assert lines[0] == (
        "::error file=pkg/config/a%2Cb%3Ac.srdf,line=7,title=setup-assist validate%3A [srdf-x] T"
        "::[srdf-x] line one%0Aline two 100%25"
    )
    assert lines[1] == "::notice title=setup-assist validate%3A [info-y]::[info-y] fyi"


def test_step_summary_is_appended_only_when_set(tmp_path, monkeypatch):
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    assert write_step_summary("x") is False
    target = tmp_path / "summary.md"
    target.write_text("before\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(target))
    text = markdown_summary([CiFinding("warning", "w-1", "a | b", "f.yaml", 3)], title="t")
    assert write_step_summary(text) is True
    body = target.read_text()
    assert body.startswith("before\n### t: OK") and "| warning | `w-1` | f.yaml:3 | a \\| b |" in body


def test_sarif_log_is_valid_and_locates_results(tmp_path, monkeypatch, check_sarif):
    monkeypatch.setenv("GITHUB_WORKSPACE", str(tmp_path))
    inside = tmp_path / "my pkg" / "x.srdf"
    outside = "/elsewhere/y.yaml"
    rules = [CiRule("r-a", "rule a", "error", VALIDATE_DOC), CiRule("audit-unsafe", "u", "error", AUDIT_DOC)]
    log = sarif_log(
        [CiFinding("error", "r-a", "m1", str(inside), 4), CiFinding("warning", "r-b", "m2", outside, None)], rules
    )
    check_sarif(log)
    run = log["runs"][0]
    assert [r["id"] for r in run["tool"]["driver"]["rules"]] == ["r-a", "audit-unsafe", "r-b"]
    a, b = run["results"]
    assert a["ruleIndex"] == 0 and b["ruleIndex"] == 2
    assert a["locations"][0]["physicalLocation"] == {
        "artifactLocation": {"uri": "my%20pkg/x.srdf", "uriBaseId": "%SRCROOT%"},
        "region": {"startLine": 4},
    }
    assert b["locations"][0]["physicalLocation"] == {"artifactLocation": {"uri": "file:///elsewhere/y.yaml"}}
    assert run["originalUriBaseIds"]["%SRCROOT%"]["uri"] == tmp_path.resolve().as_uri() + "/"


def test_rule_doc_anchors_exist():
    """helpUri points at headings that exist (GitHub's anchor of a heading: lower case, spaces to '-')."""
    for doc in (VALIDATE_DOC, AUDIT_DOC):
        page, anchor = doc.split("#")
        headings = re.findall(r"^#+ (.+)$", (REPO_DOCS / page).read_text(encoding="utf-8"), re.M)
        anchors = {re.sub(r"[^a-z0-9 _-]", "", h.strip().lower()).replace(" ", "-") for h in headings}
        assert anchor in anchors, (page, anchor, sorted(anchors))
