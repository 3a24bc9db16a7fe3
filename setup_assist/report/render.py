"""Render the self-contained HTML report: :func:`render_report` (pure) and :func:`write_report`.

Everything is inlined (CSS, a small script, the SVG matrix, PNG pictures as data URIs): the file
opens offline and shows every figure without JavaScript; the script only adds sorting,
filtering and hover highlights. The same inputs and options give the same bytes; the only
time-dependent text is the optional timestamp in the "generated" line.
"""

from __future__ import annotations

import base64
import logging
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from setup_assist import __version__
from setup_assist.errors import Diagnostic, format_location
from setup_assist.fileio import write_output
from setup_assist.report.data import CATEGORIES, SEVERITY_ORDER, PairRow, ReportData, build_report_data
from setup_assist.report.inputs import (
    AcmRun,
    AuditRun,
    DecompositionRun,
    format_float,
    parse_acm,
    parse_audit,
    parse_decomposition,
)
from setup_assist.report.matrix_svg import COLORS, MARKS, reason_key, render_matrix_svg
from setup_assist.report.select import PictureSpec, ReportOptions, select_pictures

log = logging.getLogger(__name__)

__all__ = ["PictureSpec", "ReportOptions", "generated_timestamp", "render_report", "select_pictures", "write_report"]

_ASSETS = Path(__file__).resolve().parent / "assets"

REASON_TEXT = {
    "Adjacent": "joined by a joint (after contracting links without geometry)",
    "Default": "in collision at MoveIt's default state",
    "Always": "in collision in (nearly) every sample",
    "Never": "never seen in collision in the samples",
    "User": "disabled by hand (or with an unknown / missing reason)",
    "enabled": "checked by MoveIt",
}


def _pic_anchor(r: PairRow) -> str:
    return f"pic-{r.i}-{r.j}"


def _fmt_int(v: int | None) -> str:
    return "\u2014" if v is None else str(v)


def _v(v: float | int | None) -> str:
    return "" if v is None else repr(float(v)) if isinstance(v, float) else str(v)


def _e(v: float | None) -> str:
    return "\u2014" if v is None else f"{v:.2e}"


def _verdict_text(v: str | None) -> str:
    return "" if v is None else v.replace("_", " ")


def _card(id_: str, value: str, key: str, cls: str = "") -> dict[str, str]:
    return {"id": id_, "value": value, "key": key, "cls": cls}


def _attention_text(r: PairRow) -> str:
    a = r.audit
    msg = f": {a.message}" if a is not None and a.message else ""
    if r.severity == "unsafe":
        return f"audit: unsafe; the SRDF disables it as {r.reason or '?'}{msg}"
    if r.severity == "near_miss":
        d = f" (closest {format_float(a.min_distance)} m)" if a and a.min_distance is not None else ""
        return f"audit: near miss{d}; disabled as {r.reason or '?'}{msg}"
    if r.severity == "collided":
        return f"disabled as Never, but collided in {r.collisions} of {r.samples} samples"
    if r.severity == "stale":
        return f"audit: {_verdict_text(a.verdict if a else None)}{msg}"
    if r.severity == "hides":
        sev = f" ({a.severity})" if a is not None and getattr(a, "severity", None) else ""
        return f"audit: hides collisions{sev}{msg}"
    return ""


def build_context(
    model, data: ReportData, pictures: Sequence[tuple[PictureSpec, bytes]], options: ReportOptions, extra_diags, note
) -> dict[str, Any]:
    """The template context (pure function of its arguments)."""
    from markupsafe import Markup

    counts = data.reason_counts()
    sev = data.severity_counts()
    n_pairs = len(data.pairs)
    disabled = n_pairs - counts["enabled"]
    pic_of = {(s.row.i, s.row.j): _pic_anchor(s.row) for s, _ in pictures}
    by_reason = " \u00b7 ".join(f"{counts[k]} {k}" for k in CATEGORIES)
    cards = [
        _card("links", f"{len(data.links)} / {data.n_links_total}", "links with collision geometry / all"),
        _card("pairs", str(n_pairs), "link pairs"),
        _card("disabled", str(disabled), f"disabled: {by_reason}"),
        _card("enabled", str(counts["enabled"]), "enabled (checked by MoveIt)"),
    ]
    acm, audit = data.acm, data.audit
    if acm is not None:
        cards.append(_card("samples", _fmt_int(acm.samples), "samples (collision matrix)"))
        if acm.elapsed_s is not None:
            cards.append(_card("elapsed", f"{acm.elapsed_s:.2f} s", "time taken (collision matrix)"))
    if audit is not None:
        vc = data.verdict_counts()
        cards.append(_card("unsafe", str(vc.get("unsafe", 0)), "audit: unsafe", "bad" if vc.get("unsafe") else ""))
        cards.append(
            _card("near-miss", str(vc.get("near_miss", 0)), "audit: near miss", "warn" if vc.get("near_miss") else "")
        )
        cards.append(_card("confirmed", str(vc.get("confirmed", 0)), "audit: confirmed"))
    if sev["collided"]:
        cards.append(_card("collided", str(sev["collided"]), "Never pairs seen colliding", "bad"))

    runs = []
    if acm is not None:
        runs.append(
            {
                "stage": "collision matrix",
                "samples": _fmt_int(acm.samples),
                "seed": _fmt_int(acm.seed),
                "geometry": acm.geometry or "\u2014",
                "backend": acm.backend or "\u2014",
                "elapsed": "\u2014" if acm.elapsed_s is None else f"{acm.elapsed_s:.3f}",
                "extra": ", ".join(f"{k}={v}" for k, v in acm.extra),
            }
        )
    if audit is not None:
        runs.append(
            {
                "stage": "audit",
                "samples": _fmt_int(audit.samples),
                "seed": _fmt_int(audit.seed),
                "geometry": audit.geometry or "\u2014",
                "backend": "\u2014",
                "elapsed": "\u2014" if audit.elapsed_s is None else f"{audit.elapsed_s:.3f}",
                "extra": ", ".join(f"{k}={v}" for k, v in audit.extra),
            }
        )
    if not runs:
        runs.append(
            {
                "stage": "(no collision matrix or audit JSON given)",
                "samples": "\u2014",
                "seed": "\u2014",
                "geometry": "\u2014",
                "backend": "\u2014",
                "elapsed": "\u2014",
                "extra": "",
            }
        )

    rows = []
    for n, r in enumerate(data.pairs, start=1):
        key = reason_key(r)
        reason = r.reason or "enabled"
        if r.reason and r.reason_text not in (None, r.reason):
            reason = f"{r.reason} ('{r.reason_text}')"
        elif r.reason and r.reason_text is None and r.source == "srdf":
            reason = "User (no reason)"
        a = r.audit
        rows.append(
            {
                "n": n,
                "anchor": r.anchor,
                "severity": r.severity,
                "link1": r.link1,
                "link2": r.link2,
                "reason": reason,
                "color": COLORS[key],
                "computed": ((r.computed or "enabled") + (" \u2260" if r.differs else "")) if r.in_acm else "\u2014",
                "collisions": _fmt_int(r.collisions),
                "collisions_v": _v(r.collisions),
                "samples": _fmt_int(r.samples),
                "samples_v": _v(r.samples),
                "p_upper": _e(r.p_upper_95),
                "p_upper_v": _v(r.p_upper_95),
                "min_dist": format_float(r.min_distance),
                "min_dist_v": _v(r.min_distance),
                "verdict": a.verdict if a else "",
                "verdict_text": _verdict_text(a.verdict) if a else "",
                "audit_min": format_float(a.min_distance) if a else "",
                "audit_min_v": _v(a.min_distance) if a else "",
                "audit_p": _e(a.p_upper_95) if a else "",
                "audit_p_v": _v(a.p_upper_95) if a else "",
                "picture": pic_of.get((r.i, r.j)),
            }
        )
    attention = [
        {
            "severity": r.severity,
            "anchor": r.anchor,
            "link1": r.link1,
            "link2": r.link2,
            "text": _attention_text(r),
            "picture": pic_of.get((r.i, r.j)),
        }
        for r in sorted(data.pairs, key=lambda r: (SEVERITY_ORDER.index(r.severity), r.i, r.j))
        if r.severity in ("unsafe", "near_miss", "collided", "hides", "stale")
    ]
    figs = []
    w, h = options.picture_size
    for s, png in pictures:
        q = s.q
        joints = [
            {"name": name, "value": repr(float(q[k])), "origin": "witness" if name in s.given else "default state"}
            for k, name in enumerate(model.active_joint_names)
        ]
        figs.append(
            {
                "anchor": _pic_anchor(s.row),
                "cls": "bad" if s.kind in ("unsafe", "collided") else "warn" if s.kind == "near_miss" else "",
                "open": s.kind in ("unsafe", "collided", "near_miss"),
                "link1": s.row.link1,
                "link2": s.row.link2,
                "why": Markup(s.why),  # built from fixed text and escaped names only
                "details": s.details,
                "src": "data:image/png;base64," + base64.b64encode(png).decode("ascii"),
                "width": w,
                "height": h,
                "joints": joints,
                "cli": ",".join(f"{j['name']}={j['value']}" for j in joints),
            }
        )
    diagnostics = [
        {"severity": d.severity, "code": d.code, "message": d.message, "location": format_location(d.path, d.line)}
        for d in (*data.diagnostics, *extra_diags)
    ]
    inputs = [{"role": r, "name": nm, "sha256": sh} for r, nm, sh in options.inputs]
    reasons = [
        {"name": k, "color": COLORS[k], "count": counts[k], "text": REASON_TEXT[k]} for k in (*CATEGORIES, "enabled")
    ]
    marks = [
        {"color": MARKS[k][0], "glyph": MARKS[k][1], "text": MARKS[k][2], "count": sev[k]} for k in MARKS if sev[k]
    ]
    generated = f"Generated by setup-assist {__version__}"
    generated += f" on {options.timestamp}." if options.timestamp else "."
    return {
        "title": options.title or f"Collision report: {data.robot_name}",
        "robot_name": data.robot_name,
        "version": __version__,
        "generated": generated,
        "css": Markup((_ASSETS / "report.css").read_text(encoding="utf-8")),
        "js": Markup((_ASSETS / "report.js").read_text(encoding="utf-8")),
        "cards": cards,
        "runs": runs,
        "links": data.links,
        "n_pairs": n_pairs,
        "reason_source": "the SRDF"
        if data.srdf is not None
        else "the collision matrix JSON"
        if data.acm is not None
        else "no input (all enabled)",
        "svg": Markup(render_matrix_svg(data)),
        "reasons": reasons,
        "marks": marks,
        "attention": attention,
        "pairs": rows,
        "has_acm": acm is not None,
        "has_min_distance": any(r.min_distance is not None for r in data.pairs),
        "has_audit": audit is not None,
        "off_matrix": [
            {
                "source": e.source,
                "link1": e.link1,
                "link2": e.link2,
                "reason": e.reason or "",
                "verdict": _verdict_text(e.verdict),
                "line": e.line or "",
                "problem": e.problem,
            }
            for e in data.off_matrix
        ],
        "pictures": figs,
        "pictures_note": note,
        "decomposition": _decomposition_rows(data.decomposition),
        "diagnostics": diagnostics,
        "inputs": inputs,
    }


def _cm3(v: float | None) -> str:
    return "\u2014" if v is None else f"{v * 1e6:.1f}"


def _decomposition_rows(run: DecompositionRun | None) -> list[dict[str, Any]]:
    if run is None:
        return []
    by_link: dict[str, list] = {}
    for e in run.elements:
        by_link.setdefault(e.link, []).append(e)
    out = []
    for link, els in by_link.items():

        def total(attr: str, els=els) -> float | None:
            vals = [getattr(e, attr) for e in els]
            return None if any(v is None for v in vals) else float(sum(vals))

        hull, union, orig = total("hull_volume"), total("union_volume"), total("original_volume")
        ratio = union / hull if (hull and union is not None) else None
        notes = sorted({e.method for e in els if e.method}) + [
            f"{e.label}: fell back ({e.fallback})" for e in els if e.fallback
        ]
        out.append(
            {
                "link": link,
                "elements": len(els),
                "pieces": sum(e.pieces for e in els),
                "hull": _cm3(hull),
                "hull_v": _v(hull),
                "union": _cm3(union),
                "union_v": _v(union),
                "ratio": "\u2014" if ratio is None else f"{ratio:.3f}",
                "ratio_v": _v(ratio),
                "original": _cm3(orig),
                "original_v": _v(orig),
                "notes": "; ".join(notes),
            }
        )
    return out


def _env():
    import jinja2

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(_ASSETS)),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
    )


def _as_run(obj: Any, parser: Callable[[Any], Any], cls: type) -> Any:
    if obj is None or isinstance(obj, cls):
        return obj
    return parser(obj)


def render_report(
    model,
    *,
    srdf=None,
    acm: AcmRun | Mapping | Any | None = None,
    audit: AuditRun | Mapping | Sequence | Any | None = None,
    decomposition: DecompositionRun | Mapping | Sequence | Any | None = None,
    options: ReportOptions | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> str:
    """Render the HTML report of a robot's collision matrix, audit and decomposition.

    Pure: computes no collisions, reads no files except its own CSS/JS/template; the same
    arguments give the same text. Other commands call it for their ``--report FILE`` option
    with what they would write as ``--json``.

    Args:
        model: The loaded :class:`~setup_assist.model.RobotModel` (its collision geometry is
            drawn; its collision links are the matrix axes).
        srdf: :class:`~setup_assist.srdf.Srdf` whose ``disable_collisions`` the matrix shows
            (MoveIt's view). Without it the reasons come from ``acm``.
        acm: The collision-matrix result: the dict ``setup-assist collisions --json`` writes,
            an object with ``to_dict()`` returning it, or a parsed :class:`AcmRun`.
        audit: The audit result: the list/dict ``setup-assist audit --json`` writes, an object
            with ``to_dict()``, or an :class:`AuditRun`.
        decomposition: The decomposition report (``setup-assist decompose --json``), same forms.
        options: :class:`ReportOptions` (title, timestamp, pictures, input list).
        on_progress: ``callback(done, total)`` called as pictures are drawn.

    Returns:
        The HTML page (UTF-8 text, ``\\n`` line ends).

    Raises:
        ReportInputError: ``acm``/``audit``/``decomposition`` do not have the expected shape.
    """
    options = options or ReportOptions()
    acm = _as_run(acm, parse_acm, AcmRun)
    audit = _as_run(audit, parse_audit, AuditRun)
    decomposition = _as_run(decomposition, parse_decomposition, DecompositionRun)
    data = build_report_data(model, srdf=srdf, acm=acm, audit=audit, decomposition=decomposition)
    rendered: list[tuple[PictureSpec, bytes]] = []
    extra: list[Diagnostic] = []
    note = ""
    if options.pictures:
        specs, extra, note = select_pictures(model, data, options)
        if specs:
            from setup_assist.model import Kinematics
            from setup_assist.report.pictures import link_geometry, render_pair_png

            kin = Kinematics.from_model(model)
            geom = link_geometry(model)
            if geom.skipped:
                extra.append(
                    Diagnostic(
                        "info", "picture-skipped-element", f"not drawn (mesh not loaded): {', '.join(geom.skipped)}"
                    )
                )
            poses = kin.forward(np.stack([s.q for s in specs]))
            w, h = options.picture_size
            for k, s in enumerate(specs):
                png = render_pair_png(geom, kin.link_names, poses[k], s.row.link1, s.row.link2, width_px=w, height_px=h)
                rendered.append((s, png))
                if on_progress is not None:
                    on_progress(k + 1, len(specs))
    ctx = build_context(model, data, rendered, options, extra, note)
    return _env().get_template("report.html.j2").render(**ctx)


def generated_timestamp(environ: Mapping[str, str] | None = None) -> str:
    """The time for :attr:`ReportOptions.timestamp`: ``SOURCE_DATE_EPOCH`` if set, else now (UTC, minutes).

    For commands; pass ``environ`` (default ``os.environ``) to make it explicit.
    """
    import datetime as dt
    import os

    env = os.environ if environ is None else environ
    epoch = env.get("SOURCE_DATE_EPOCH", "")
    if epoch.isdigit():
        t = dt.datetime.fromtimestamp(int(epoch), dt.timezone.utc)
    else:
        t = dt.datetime.now(dt.timezone.utc)
    return t.strftime("%Y-%m-%d %H:%M UTC")


def write_report(path: str | Path, model, **kwargs: Any) -> int:
    """Render with :func:`render_report` (same keyword arguments) and write atomically.

    Returns:
        The size of the written file [bytes].
    """
    text = render_report(model, **kwargs)
    write_output(path, text)
    return len(text.encode("utf-8"))
