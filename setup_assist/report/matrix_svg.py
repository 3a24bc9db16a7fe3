"""The link × link matrix as inline SVG.

An ``n × n`` grid over the links with collision geometry: the lower triangle holds one cell per
unordered pair (``class="cell"``, ``n·(n−1)/2`` of them), coloured by reason; the diagonal is
dark. Each cell links to its table row
(``#pair-i-j``, works without JavaScript) and carries a ``<title>`` tooltip. Unsafe and near-miss
cells get a thick outline and a mark.
"""

from __future__ import annotations

from html import escape

from setup_assist.report.data import PairRow, ReportData
from setup_assist.report.inputs import format_float

#: Fill colour per reason category (``enabled`` for pairs left enabled).
COLORS = {
    "Adjacent": "#9aa0a6",
    "Default": "#f2b134",
    "Always": "#9c6fc9",
    "Never": "#8cc98a",
    "User": "#6aa6dc",
    "enabled": "#ffffff",
}

#: Outline and mark per severity that stands out.
MARKS = {
    "unsafe": ("#d00000", "!", "unsafe (audit found a collision)"),
    "near_miss": ("#e07000", "~", "near miss (closer than the margin)"),
    "collided": ("#d00000", "\u00d7", "Never, but collided in sampling"),
    "hides": ("#b05000", "%", "disabling it hides collisions elsewhere (see audit)"),
    "stale": ("#7a4b00", "?", "stale entry (see audit verdict)"),
    "differs": ("#333333", "\u2022", "SRDF reason differs from computed"),
}

_FONT = 11
_CHAR_W = 6.4  # average glyph width at 11 px, for layout only


def reason_key(row: PairRow) -> str:
    """Colour key of a row: its reason category or ``enabled``."""
    return row.reason or "enabled"


def tooltip(row: PairRow) -> str:
    """Plain-text tooltip of a cell (lines joined by newlines)."""
    lines = [f"{row.link1} \u00d7 {row.link2}"]
    if row.reason:
        src = ""
        if row.source == "srdf":
            src = f" (SRDF line {row.srdf_line})" if row.srdf_line else " (SRDF)"
        text = row.reason if row.reason_text in (None, row.reason) else f"{row.reason}, written '{row.reason_text}'"
        if row.reason_text is None and row.source == "srdf":
            text = "User (no reason attribute)"
        lines.append(f"reason: {text}{src}")
    else:
        lines.append("enabled (checked by MoveIt)")
    if row.in_acm and row.source == "srdf":
        lines.append(f"computed: {row.computed or 'enabled'}")
    if row.collisions is not None:
        lines.append(f"collisions: {row.collisions} / {row.samples if row.samples is not None else '?'}")
    if row.p_upper_95 is not None:
        lines.append(f"p_upper_95: {row.p_upper_95:.2e}")
    if row.min_distance is not None:
        lines.append(f"min distance: {format_float(row.min_distance)} m")
    if row.audit is not None:
        a = row.audit
        s = f"audit: {a.verdict}"
        if a.min_distance is not None:
            s += f", min distance {format_float(a.min_distance)} m"
        if a.p_upper_95 is not None:
            s += f", p_upper_95 {a.p_upper_95:.2e}"
        lines.append(s)
    if row.severity in MARKS:
        lines.append("\u26a0 " + MARKS[row.severity][2] if row.severity != "differs" else MARKS["differs"][2])
    return "\n".join(lines)


def render_matrix_svg(data: ReportData) -> str:
    """The matrix as an ``<svg>`` element (text)."""
    links = data.links
    n = len(links)
    cell = max(12, min(32, int(440 / max(n, 1))))
    font = min(_FONT, cell - 2)  # big robots: smaller labels so that rows do not overlap
    label_w = int(max((len(s) for s in links), default=4) * _CHAR_W * font / _FONT) + 10
    left, top = label_w, 8
    grid = n * cell
    bottom = label_w  # rotated column labels
    width, height = left + grid + 10, top + grid + bottom
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" class="matrix" id="matrix-svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img" aria-label="collision matrix of {escape(data.robot_name)}: '
        f'{n} links, {len(data.pairs)} pairs" font-family="sans-serif" font-size="{font}">'
    ]
    for k, name in enumerate(links):
        y = top + k * cell + cell / 2 + font * 0.35
        out.append(f'<text class="row-label" x="{left - 4}" y="{y:.1f}" text-anchor="end">{escape(name)}</text>')
        x = left + k * cell + cell / 2 + font * 0.35
        yb = top + grid + 4
        out.append(
            f'<text class="col-label" x="{x:.1f}" y="{yb}" text-anchor="end" '
            f'transform="rotate(-90 {x:.1f} {yb})">{escape(name)}</text>'
        )
        out.append(
            f'<rect class="diag" x="{left + k * cell + 1}" y="{top + k * cell + 1}" width="{cell - 2}" '
            f'height="{cell - 2}" fill="#3c4043"/>'
        )
    for r in data.pairs:
        # lower triangle: row = the later link, column = the earlier one
        x, y = left + r.i * cell, top + r.j * cell
        key = reason_key(r)
        sev = r.severity
        cls = f"cell r-{key.lower()} s-{sev}"
        stroke, sw = ("#c4c7c5", 1) if key == "enabled" else ("#ffffff", 1)
        extra = ""
        if sev in MARKS and sev != "differs":
            stroke, sw = MARKS[sev][0], 3 if sev in ("unsafe", "collided") else 2.5
        out.append(f'<a href="#{r.anchor}" class="cell-link">')
        out.append(
            f'<rect class="{cls}" id="cell-{r.i}-{r.j}" data-link1="{escape(r.link1)}" data-link2="{escape(r.link2)}" '
            f'x="{x + 1}" y="{y + 1}" width="{cell - 2}" height="{cell - 2}" fill="{COLORS[key]}" '
            f'stroke="{stroke}" stroke-width="{sw}"><title>{escape(tooltip(r))}</title></rect>'
        )
        if sev in MARKS:
            color, glyph, _ = MARKS[sev]
            fs = max(8, int(cell * 0.62))
            extra = (
                f'<text class="mark" x="{x + cell / 2:.1f}" y="{y + cell / 2 + fs * 0.36:.1f}" text-anchor="middle" '
                f'font-size="{fs}" font-weight="bold" fill="{color}" pointer-events="none">{escape(glyph)}</text>'
            )
        out.append(extra + "</a>")
    out.append("</svg>")
    return "".join(out)
