"""The fleet's reports: ``summary.json``, ``junit.xml`` (one testsuite per robot, one testcase
per stage) and ``index.html`` (one row per robot, linking its report and files)."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from setup_assist.fileio import dumps_json, write_text_atomic

SUMMARY, JUNIT, INDEX = "summary.json", "junit.xml", "index.html"


def summary(manifest, results: list) -> dict[str, Any]:
    """``summary.json``: counts, then every robot (manifest order)."""
    counts = {"total": len(manifest.robots), "done": len(results), "ok": 0, "failed": 0, "error": 0, "skipped": 0}
    for r in results:
        if r.status != "skipped":  # never run (--only): counted as skipped only
            counts[r.status] = counts.get(r.status, 0) + 1
        if r.skipped:
            counts["skipped"] += 1
    return {
        "manifest": str(manifest.path),
        "stages": list(manifest.stages),
        "counts": counts,
        "robots": [r.to_dict() for r in results],
    }


def junit(results: list) -> str:
    """JUnit XML: a testsuite per robot, a testcase per stage (skipped stages as ``<skipped/>``)."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>']
    n_fail = sum(1 for r in results for s in r.stages if s.status == "failed")
    n_err = sum(1 for r in results for s in r.stages if s.status == "error")
    n_tests = sum(max(1, len(r.stages)) for r in results)
    lines.append(f'<testsuites name="setup-assist batch" tests="{n_tests}" failures="{n_fail}" errors="{n_err}">')
    for r in results:
        f = sum(1 for s in r.stages if s.status == "failed")
        e = sum(1 for s in r.stages if s.status == "error")
        sk = sum(1 for s in r.stages if s.status == "skipped")
        t = sum(s.elapsed_s for s in r.stages)
        lines.append(
            f'  <testsuite name={quoteattr(r.name)} tests="{max(1, len(r.stages))}" failures="{f}" '
            f'errors="{e}" skipped="{sk}" time="{t:.3f}">'
        )
        if not r.stages:  # not even loaded
            lines.append(f'    <testcase classname={quoteattr(r.name)} name="load">')
            lines.append(f"      <failure message={quoteattr(r.message)}/>")
            lines.append("    </testcase>")
        for s in r.stages:
            lines.append(
                f'    <testcase classname={quoteattr(r.name)} name={quoteattr(s.stage)} time="{s.elapsed_s:.3f}">'
            )
            if s.status == "failed":
                lines.append(f"      <failure message={quoteattr(s.message)}/>")
            elif s.status == "error":
                lines.append(f"      <error message={quoteattr(s.message)}/>")
            elif s.status == "skipped":
                lines.append(f"      <skipped message={quoteattr(s.message or r.message)}/>")
            elif r.skipped:
                lines.append("      <system-out>inputs unchanged: result of an earlier run</system-out>")
            lines.append("    </testcase>")
        lines.append("  </testsuite>")
    lines.append("</testsuites>")
    return "\n".join(lines) + "\n"


_CSS = """body{font-family:system-ui,sans-serif;margin:2em}table{border-collapse:collapse}
td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}.ok{background:#e6f4e6}
.failed{background:#fde2e1}.error{background:#f9d0f0}.skipped{background:#eee}"""


def index_html(manifest, results: list, out: Path) -> str:
    """``index.html``: one row per robot, a cell per stage, links relative to OUT."""
    e = html.escape
    c = summary(manifest, results)["counts"]
    rows = []
    for r in results:
        cells = []
        for s in r.stages:
            links = " ".join(f'<a href="{e(p)}">{e(role)}</a>' for role, p in sorted(s.files.items()))
            cells.append(f'<td class="{e(s.status)}" title="{e(s.message)}">{e(s.status)} {links}</td>')
        missing = len(manifest.stages) - len(r.stages)
        cells += ["<td></td>"] * max(0, missing)
        note = " (unchanged, earlier result)" if r.skipped else ""
        rows.append(
            f'<tr><td>{e(r.name)}</td><td class="{e(r.status)}">{e(r.status)}{e(note)}</td>'
            + "".join(cells)
            + f"<td>{e(r.message)}</td></tr>"
        )
    head = "".join(f"<th>{e(s)}</th>" for s in manifest.stages)
    return (
        '<!DOCTYPE html>\n<html><head><meta charset="utf-8"><title>setup-assist batch</title>'
        f"<style>{_CSS}</style></head><body>\n<h1>setup-assist batch: {e(manifest.path.name)}</h1>\n"
        f"<p>{c['done']}/{c['total']} robots: {c['ok']} ok, {c['failed']} failed, {c['error']} internal errors, "
        f'{c["skipped"]} unchanged (skipped). <a href="{SUMMARY}">summary.json</a> '
        f'<a href="{JUNIT}">junit.xml</a></p>\n'
        f"<table><tr><th>robot</th><th>status</th>{head}<th>message</th></tr>\n" + "\n".join(rows) + "\n</table>"
        "</body></html>\n"
    )


def write_outputs(out: Path, manifest, results: list) -> None:
    """Write the three files (atomically) under ``out``."""
    write_text_atomic(out / SUMMARY, dumps_json(summary(manifest, results)))
    write_text_atomic(out / JUNIT, junit(results))
    write_text_atomic(out / INDEX, index_html(manifest, results, out))
