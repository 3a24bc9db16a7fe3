"""CI renderings of findings: GitHub workflow-command annotations, a Markdown step summary, SARIF 2.1.0.

Used by ``validate``, ``audit`` and ``batch`` (``--format github``, ``--sarif OUT``). The input is
the JSON documents those commands write (``validate --json``, ``audit --json``), so the module
depends on no stage: :func:`findings_from_validate` and :func:`findings_from_audit` turn them into
:class:`CiFinding` s, and the three renderers take a list of those.

* :func:`github_annotations`: one ``::error file=F,line=N,title=T::message`` line per finding
  (``::warning``, ``::notice``), escaped as GitHub's workflow commands require (``%``, CR and LF
  in the message; also ``:`` and ``,`` in the properties).
* :func:`markdown_summary`: counts and a findings table, for ``$GITHUB_STEP_SUMMARY``.
* :func:`sarif_log`: one run of the tool ``setup-assist``, one rule per check id with a link to
  its documentation, one result per finding with its file and line (``physicalLocation.region``).

File paths are made relative to ``$GITHUB_WORKSPACE`` (else the current directory) when they are
under it, as annotations and code scanning want them; others stay absolute.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from setup_assist import __version__

#: Where the check documentation lives; ``SETUP_ASSIST_DOCS_URL`` overrides it (a fork, a mirror).
DOCS_URL = "https://github.com/setup-assist/setup-assist/blob/main/docs/"
#: Documentation anchors of the rules: every validate check is in the table under "Checks"
#: of docs/validate-ci.md; every audit verdict is described in docs/audit.md.
VALIDATE_DOC = "validate-ci.md#checks"
AUDIT_DOC = "audit.md#what-is-checked-entry-by-entry"

SARIF_SCHEMA = "https://docs.oasis-open.org/sarif/sarif/v2.1.0/errata01/os/schemas/sarif-schema-2.1.0.json"
_LEVEL = {"error": "error", "warning": "warning", "info": "note", "note": "note"}
_COMMAND = {"error": "error", "warning": "warning", "note": "notice"}

#: Audit verdicts that are findings, with their level (``confirmed`` and ``user`` are not findings).
AUDIT_LEVELS = {
    "unsafe": "error",
    "near_miss": "warning",
    "hides_collisions": "warning",
    "not_adjacent": "warning",
    "not_default": "warning",
    "not_always": "warning",
    "missing_link": "warning",
    "no_geometry": "warning",
    "duplicate": "warning",
    "hull_only": "note",
}
AUDIT_TITLES = {
    "unsafe": "a disabled pair collides: MoveIt never checks it",
    "near_miss": "a disabled pair comes closer than the margin",
    "hides_collisions": "a Default/User entry hides collisions elsewhere in the workspace",
    "not_adjacent": "reason Adjacent, but the links are no longer adjacent",
    "not_default": "reason Default, but the pair no longer collides in the default state",
    "not_always": "reason Always, but the pair is no longer (almost) always in collision",
    "missing_link": "an entry names a link the URDF does not have",
    "no_geometry": "an entry names a link without collision geometry (the entry does nothing)",
    "duplicate": "the pair is listed twice (or a link is paired with itself)",
    "hull_only": "the pair collides only on convex hulls, not on the meshes",
}


@dataclass(frozen=True)
class CiFinding:
    """One finding, as CI shows it.

    Attributes:
        level: ``error``, ``warning`` or ``note``.
        rule: Check id (validate) or ``audit-<verdict>`` (audit).
        message: What is wrong and what to do.
        path: File the finding is in (None: unknown).
        line: 1-based line in ``path`` (None: unknown).
        title: Short title of the rule (the annotation's title).
        doc: Documentation page and anchor, relative to :data:`DOCS_URL`.
    """

    level: str
    rule: str
    message: str
    path: str | None = None
    line: int | None = None
    title: str = ""
    doc: str = VALIDATE_DOC


@dataclass(frozen=True)
class CiRule:
    """One SARIF rule: a check id, its title, its default level and its documentation."""

    id: str
    title: str
    level: str
    doc: str


def validate_rules(doc: dict) -> list[CiRule]:
    """One rule per check of a ``validate --json`` document (``checks``)."""
    return [CiRule(c["id"], c["title"], _LEVEL.get(c["severity"], "note"), VALIDATE_DOC) for c in doc.get("checks", [])]


def audit_rules() -> list[CiRule]:
    """One rule per audit verdict that is a finding."""
    return [CiRule(f"audit-{v}", AUDIT_TITLES[v], lvl, AUDIT_DOC) for v, lvl in AUDIT_LEVELS.items()]


def findings_from_validate(doc: dict, *, show_info: bool = True) -> list[CiFinding]:
    """The findings of a ``validate --json`` document (info as ``note``, left out without ``show_info``)."""
    titles = {c["id"]: c["title"] for c in doc.get("checks", [])}
    out = []
    for f in doc.get("findings", []):
        level = _LEVEL.get(f["severity"], "note")
        if level == "note" and not show_info:
            continue
        out.append(
            CiFinding(
                level,
                f["code"],
                f["message"],
                f.get("path") or doc.get("package"),
                f.get("line"),
                titles.get(f["code"], ""),
            )
        )
    return out


def findings_from_audit(doc: dict) -> list[CiFinding]:
    """The findings of an ``audit --json`` document: entries whose verdict is a finding, then diagnostics."""
    srdf = doc.get("srdf")
    out = []
    for e in doc.get("entries", []):
        level = AUDIT_LEVELS.get(e["verdict"])
        if level is None:
            continue
        where = f'<disable_collisions link1="{e["link1"]}" link2="{e["link2"]}">: '
        out.append(
            CiFinding(
                level,
                f"audit-{e['verdict']}",
                where + e["message"],
                srdf,
                e.get("line"),
                AUDIT_TITLES[e["verdict"]],
                AUDIT_DOC,
            )
        )
    for d in doc.get("diagnostics", []):
        out.append(
            CiFinding(
                _LEVEL.get(d["severity"], "note"),
                f"audit-{d['code']}",
                d["message"],
                d.get("path") or srdf,
                d.get("line"),
                d["code"],
                AUDIT_DOC,
            )
        )
    return out


def _base() -> Path:
    return Path(os.environ.get("GITHUB_WORKSPACE") or os.getcwd()).resolve()


def display_path(path: str | None, base: Path | None = None) -> str | None:
    """``path`` relative to ``base`` (default: ``$GITHUB_WORKSPACE`` or the cwd) when under it, POSIX-style."""
    if not path:
        return None
    p = Path(path)
    base = base or _base()
    try:
        return p.resolve().relative_to(base).as_posix()
    except ValueError:
        return p.as_posix() if p.is_absolute() else p.resolve().as_posix()


def escape_data(text: str) -> str:
    """Escape a workflow command's message (``%``, CR, LF)."""
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(text: str) -> str:
    """Escape a workflow command's property value (as data, plus ``:`` and ``,``)."""
    return escape_data(text).replace(":", "%3A").replace(",", "%2C")


def github_annotations(findings: list[CiFinding], *, tool: str) -> str:
    """Workflow-command lines, one per finding (``tool`` goes into the title)."""
    lines = []
    for f in findings:
        props = []
        path = display_path(f.path)
        if path:
            props.append(f"file={escape_property(path)}")
            if f.line:
                props.append(f"line={int(f.line)}")
        props.append(
            f"title={escape_property(f'setup-assist {tool}: [{f.rule}]' + (f' {f.title}' if f.title else ''))}"
        )
        lines.append(f"::{_COMMAND[f.level]} {','.join(props)}::{escape_data(f'[{f.rule}] {f.message}')}")
    return "".join(line + "\n" for line in lines)


def _cell(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\r", " ").replace("\n", " ")


def markdown_summary(findings: list[CiFinding], *, title: str, max_rows: int = 200) -> str:
    """A Markdown section: counts, then a table of the findings (at most ``max_rows``)."""
    n = {lv: sum(1 for f in findings if f.level == lv) for lv in ("error", "warning", "note")}
    verdict = "FAILED" if n["error"] else "OK"
    out = [f"### {title}: {verdict}", "", f"{n['error']} error(s), {n['warning']} warning(s), {n['note']} note(s)", ""]
    if findings:
        out += ["| level | check | where | message |", "|---|---|---|---|"]
        for f in findings[:max_rows]:
            where = display_path(f.path) or ""
            if where and f.line:
                where += f":{f.line}"
            out.append(f"| {f.level} | `{f.rule}` | {_cell(where)} | {_cell(f.message)} |")
        if len(findings) > max_rows:
            out.append(f"\n... and {len(findings) - max_rows} more (see the SARIF or JSON report)")
        out.append("")
    return "\n".join(out) + "\n"


def write_step_summary(text: str) -> bool:
    """Append ``text`` to ``$GITHUB_STEP_SUMMARY`` when it is set; whether it was."""
    target = os.environ.get("GITHUB_STEP_SUMMARY")
    if not target:
        return False
    with open(target, "a", encoding="utf-8") as fh:
        fh.write(text)
    return True


def _artifact(path: str | None, base: Path) -> dict | None:
    if not path:
        return None
    p = Path(path)
    try:
        rel = p.resolve().relative_to(base)
    except ValueError:
        return {"uri": p.resolve().as_uri()}
    return {"uri": quote(rel.as_posix()), "uriBaseId": "%SRCROOT%"}


def sarif_log(findings: list[CiFinding], rules: list[CiRule]) -> dict:
    """A SARIF 2.1.0 log: one run, one rule per check id, one result per finding."""
    base = _base()
    docs = os.environ.get("SETUP_ASSIST_DOCS_URL") or DOCS_URL
    by_id: dict[str, CiRule] = {}
    for r in rules:
        by_id.setdefault(r.id, r)
    for f in findings:  # a finding of a rule not in the list (a diagnostic) still gets its rule
        by_id.setdefault(f.rule, CiRule(f.rule, f.title or f.rule, f.level, f.doc))
    ids = list(by_id)
    index = {rid: i for i, rid in enumerate(ids)}
    results = []
    for f in findings:
        res: dict = {
            "ruleId": f.rule,
            "ruleIndex": index[f.rule],
            "level": f.level,
            "message": {"text": f.message},
        }
        art = _artifact(f.path, base)
        if art is not None:
            phys: dict = {"artifactLocation": art}
            if f.line:
                phys["region"] = {"startLine": int(f.line)}
            res["locations"] = [{"physicalLocation": phys}]
        results.append(res)
    return {
        "$schema": SARIF_SCHEMA,
        "version": "2.1.0",
        "runs": [
            {
                "tool": {
                    "driver": {
                        "name": "setup-assist",
                        "version": __version__,
                        "informationUri": docs + "validate-ci.md",
                        "rules": [
                            {
                                "id": r.id,
                                "name": r.id,
                                "shortDescription": {"text": r.title or r.id},
                                "helpUri": docs + r.doc,
                                "defaultConfiguration": {"level": r.level},
                            }
                            for r in (by_id[i] for i in ids)
                        ],
                    }
                },
                "originalUriBaseIds": {"%SRCROOT%": {"uri": base.as_uri() + "/"}},
                "results": results,
            }
        ],
    }


def emit_ci_outputs(
    findings: list[CiFinding], rules: list[CiRule], *, tool: str, title: str, fmt: str, sarif: str | None, write
) -> None:
    """What ``--format github`` and ``--sarif OUT`` ask for: annotations on stdout and the step
    summary (``fmt == "github"``), the SARIF log written with ``write(path, text)``."""
    import json
    import sys

    if fmt == "github":
        sys.stdout.write(github_annotations(findings, tool=tool))
        write_step_summary(markdown_summary(findings, title=title))
    if sarif:
        write(sarif, json.dumps(sarif_log(findings, rules), indent=2, sort_keys=False) + "\n")


def batch_findings(out: Path, results: list[dict]) -> tuple[list[CiFinding], list[CiRule]]:
    """Every robot's findings from the ``validate.json`` / ``audit.json`` a batch wrote under ``out``.

    ``results`` are the robots' ``to_dict()`` records; a robot's stage that failed before writing
    its JSON becomes one error finding with the stage's message (rule ``batch-<stage>``).
    """
    import json

    findings: list[CiFinding] = []
    rules: list[CiRule] = audit_rules()
    seen_validate_rules = False
    for r in results:
        for st in r.get("stages", []):
            name = st["stage"]
            rel = st.get("files", {}).get(name)
            doc = None
            if rel and name in ("validate", "audit") and (out / rel).is_file():
                doc = json.loads((out / rel).read_text(encoding="utf-8"))
            if doc is not None and name == "validate":
                findings += [
                    CiFinding(f.level, f.rule, f"{r['name']}: {f.message}", f.path, f.line, f.title, f.doc)
                    for f in findings_from_validate(doc)
                ]
                if not seen_validate_rules:
                    rules = validate_rules(doc) + rules
                    seen_validate_rules = True
            elif doc is not None:
                findings += [
                    CiFinding(f.level, f.rule, f"{r['name']}: {f.message}", f.path, f.line, f.title, f.doc)
                    for f in findings_from_audit(doc)
                ]
            elif st["status"] in ("failed", "error"):
                findings.append(
                    CiFinding(
                        "error",
                        f"batch-{name}",
                        f"{r['name']}: {name} {st['status']}: {st.get('message', '')}",
                        r.get("path"),
                        None,
                        f"{name} did not finish",
                        "scale.md",
                    )
                )
    return findings, rules


def merge_sarif(logs: list[dict]) -> dict:
    """One log with one run from several of :func:`sarif_log`'s (code scanning rejects several runs
    of one tool and category): the union of the rules, every result re-indexed."""
    rules: dict[str, dict] = {}
    results: list[dict] = []
    base_ids: dict = {}
    driver: dict = {}
    for log in logs:
        for run in log.get("runs", []):
            driver = driver or {k: v for k, v in run["tool"]["driver"].items() if k != "rules"}
            base_ids.update(run.get("originalUriBaseIds", {}))
            own = run["tool"]["driver"].get("rules", [])
            for r in own:
                rules.setdefault(r["id"], r)
            for res in run.get("results", []):
                results.append(dict(res))
    ids = list(rules)
    for res in results:
        res["ruleIndex"] = ids.index(res["ruleId"])
    run = {"tool": {"driver": {**driver, "rules": [rules[i] for i in ids]}}, "results": results}
    if not driver:
        run["tool"]["driver"] = {"name": "setup-assist", "version": __version__, "rules": []}
    if base_ids:
        run["originalUriBaseIds"] = base_ids
    return {"$schema": SARIF_SCHEMA, "version": "2.1.0", "runs": [run]}


def merge_sarif_files(out: str, inputs: list[str]) -> int:
    """Write :func:`merge_sarif` of the SARIF files ``inputs`` to ``out``; the number of results."""
    import json

    merged = merge_sarif([json.loads(Path(p).read_text(encoding="utf-8")) for p in inputs])
    Path(out).write_text(json.dumps(merged, indent=2) + "\n", encoding="utf-8")
    return len(merged["runs"][0]["results"])


if __name__ == "__main__":  # python -m setup_assist.ci_formats merge OUT IN... (the composite action)
    import sys

    if len(sys.argv) < 4 or sys.argv[1] != "merge":
        sys.exit("usage: python -m setup_assist.ci_formats merge OUT.sarif IN.sarif...")
    sys.stdout.write(f"{sys.argv[2]}: {merge_sarif_files(sys.argv[2], sys.argv[3:])} result(s)\n")
