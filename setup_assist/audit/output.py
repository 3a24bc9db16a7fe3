"""Render an :class:`AuditReport`: text table, JSON document, JUnit XML."""

from __future__ import annotations

from setup_assist.audit.types import VERDICTS, AuditReport, EntryAudit

#: Bump when the JSON layout changes incompatibly.
JSON_SCHEMA_VERSION = 1


def _mm(v: float | None) -> str:
    return "-" if v is None else f"{v * 1000.0 + 0.0:.1f}".replace("-0.0", "0.0")


def _p(v: float | None) -> str:
    return "-" if v is None else f"{v:.1e}"


def _detail(e: EntryAudit) -> str:
    if e.contact is not None:
        return f"{e.contact.describe()}, by {e.found_by}"
    if e.severity is not None:
        return f"[{e.severity}] {e.message}"
    return e.message


def format_table(report: AuditReport) -> str:
    """A fixed-width table, most severe first, with a one-line summary under it."""
    head = ("verdict", "link1", "link2", "reason", "min d [mm]", "samples", "p95", "detail")
    rows = [head]
    for e in report.sorted_entries():
        rows.append(
            (
                e.verdict,
                e.link1,
                e.link2,
                e.reason if e.reason is not None else "(none)",
                _mm(e.min_distance),
                str(e.samples),
                _p(e.p_upper_95),
                _detail(e),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(head) - 1)]
    lines = []
    for r in rows:
        cells = [c.ljust(w) if i not in (4, 5, 6) else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))]
        lines.append("  ".join(cells + [r[-1]]).rstrip())
    lines.insert(1, "  ".join("-" * w for w in widths) + "  " + "-" * 6)
    counts = report.counts()
    summary = ", ".join(f"{n} {v}" for v, n in counts.items()) or "no entries"
    lines.append("")
    lines.append(f"{len(report.entries)} entries: {summary}")
    for e in report.sorted_entries():
        if e.witness is not None and e.verdict == "unsafe":
            w = " ".join(f"{k}={v:.4f}" for k, v in e.witness.items())
            lines.append(f"witness {e.link1} / {e.link2}: {w}")
    return "\n".join(lines) + "\n"


def report_to_dict(report: AuditReport, *, timing: bool = True) -> dict:
    """The JSON document. ``timing=False`` drops the only run-dependent field."""
    o = report.options
    doc = {
        "schema_version": JSON_SCHEMA_VERSION,
        "robot": report.robot,
        "srdf": report.srdf_path,
        "srdf_robot": report.srdf_robot,
        "seed": o.seed,
        "samples": report.uniform_samples,
        "geometry": o.geometry,
        "verify_geometry": "mesh",
        "backend": o.backend,
        "margin": o.margin,
        "restarts": o.restarts,
        "max_iter": o.max_iter,
        "budget_s": o.budget_s,
        "check_user": o.check_user,
        "counts": report.counts(),
        "unsafe": len(report.unsafe),
        "entries": [e.to_dict() for e in report.entries],
        "diagnostics": [d.to_dict() for d in report.diagnostics],
    }
    if o.max_evaluations is not None:  # written only when set: reports without the cap keep their bytes
        doc["max_evaluations"] = o.max_evaluations
    if timing:
        doc["timing"] = {k: round(v, 3) for k, v in report.timing.items()}
    return doc


def format_junit(report: AuditReport) -> str:
    """JUnit XML: one testcase per entry; unsafe entries are failures; every other verdict passes.

    Stale entries, near misses and hull-only pairs carry their verdict in ``<system-out>``
    and as a ``verdict`` property, so CI dashboards show them without failing the build.
    """
    from lxml import etree

    n_fail = len(report.unsafe)
    total = report.timing.get("total", 0.0)
    suites = etree.Element(
        "testsuites", name="setup-assist audit", tests=str(len(report.entries)), failures=str(n_fail), errors="0"
    )
    suite = etree.SubElement(
        suites,
        "testsuite",
        name=f"audit {report.robot}",
        tests=str(len(report.entries)),
        failures=str(n_fail),
        errors="0",
        skipped="0",
        time=f"{total:.3f}",
    )
    props = etree.SubElement(suite, "properties")
    for k, v in (
        ("srdf", report.srdf_path or ""),
        ("seed", report.options.seed),
        ("samples", report.uniform_samples),
        ("geometry", report.options.geometry),
        ("margin", report.options.margin),
    ):
        etree.SubElement(props, "property", name=k, value=str(v))
    for e in report.entries:
        tc = etree.SubElement(
            suite,
            "testcase",
            classname=f"audit.{report.robot}",
            name=f"{e.link1} / {e.link2} ({e.reason if e.reason is not None else 'no reason'})",
            time="0",
        )
        if report.srdf_path:
            tc.set("file", report.srdf_path)
        if e.line:
            tc.set("line", str(e.line))
        p = etree.SubElement(tc, "properties")
        etree.SubElement(p, "property", name="verdict", value=e.verdict)
        if e.verdict == "unsafe":
            f = etree.SubElement(tc, "failure", type="unsafe", message=e.message)
            body = [e.message]
            if e.contact:
                body.append(f"contact: {e.contact.describe()}")
            if e.witness:
                body.append("witness: " + ", ".join(f"{k}={v!r}" for k, v in e.witness.items()))
            f.text = "\n".join(body)
        else:
            out = etree.SubElement(tc, "system-out")
            out.text = f"{e.verdict}: {e.message}"
    return etree.tostring(suites, xml_declaration=True, encoding="UTF-8", pretty_print=True).decode("utf-8")


def verdict_legend() -> str:
    """One line per verdict (for ``--help`` and docs)."""
    return ", ".join(VERDICTS)
