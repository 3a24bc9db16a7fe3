"""Checks of the SRDF on its own: unknown elements, duplicates, group references, virtual joint types."""

from __future__ import annotations

import logging

from setup_assist.srdf import KNOWN_ELEMENTS
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)

_SRDF_TAGS = (*sorted(KNOWN_ELEMENTS), "chain", "joint", "link")


def check_srdf_alone(ctx: Context) -> None:
    """Unknown elements, duplicates, references between groups, virtual joint types."""
    s = ctx.srdf
    p = s.path
    for tag, line in s.unknown_elements:
        base = tag.split("/")[-1]
        close = _closest(base, _SRDF_TAGS)
        if close:
            ctx.add(
                "srdf-unknown-element",
                f"<{tag}> is not an SRDF element; did you mean <{close}>? srdfdom ignores it, so its content is lost",
                p,
                line,
            )
        else:
            ctx.add("srdf-unknown-element", f"<{tag}> is not an SRDF element MoveIt reads; it is ignored", p, line)
    for what, line, why in s.skipped:
        ctx.add(
            "srdf-element-skipped",
            f"{what} is skipped: {why}; srdfdom logs an error and loads the rest (every other check still runs)",
            p,
            line,
        )
    seen: dict[str, int | None] = {}
    for g in s.groups:
        if g.name in seen:
            ctx.add(
                "srdf-duplicate-group", f"group '{g.name}' is defined twice (first at line {seen[g.name]})", p, g.line
            )
        seen.setdefault(g.name, g.line)
    names = set(seen)
    for g in s.groups:
        for sub in g.subgroups:
            if sub not in names:
                ctx.add(
                    "srdf-unknown-group",
                    f"group '{g.name}' includes subgroup '{sub}', which is not defined; srdfdom drops group '{g.name}'",
                    p,
                    g.line,
                )
    st: dict[tuple[str, str], int | None] = {}
    for gs in s.group_states:
        if gs.group not in names:
            ctx.add(
                "srdf-unknown-group",
                f"group_state '{gs.name}' is for group '{gs.group}', which is not defined; srdfdom skips the state",
                p,
                gs.line,
                severity="warning",
            )
        key = (gs.group, gs.name)
        if key in st:
            ctx.add(
                "srdf-duplicate-state",
                f"group_state '{gs.name}' of group '{gs.group}' is defined twice (first at line {st[key]})",
                p,
                gs.line,
            )
        st.setdefault(key, gs.line)
    for e in s.end_effectors:
        for gname in (e.group, e.parent_group):
            if gname and gname not in names:
                ctx.add(
                    "srdf-unknown-group",
                    f"end_effector '{e.name}' names group '{gname}', which is not defined; srdfdom skips the end effector",
                    p,
                    e.line,
                    severity="warning",
                )
    for v in s.virtual_joints:
        if v.type.strip().lower() not in ("fixed", "floating", "planar"):
            ctx.add(
                "virtual-joint-type",
                f"virtual_joint '{v.name}' has type '{v.type}'; MoveIt knows fixed, floating, planar (srdfdom assumes fixed)",
                p,
                v.line,
            )


def _closest(word: str, vocab) -> str | None:
    best, bd = None, 3
    for v in vocab:
        d = _edit_distance(word, v)
        if d < bd and d > 0:
            best, bd = v, d
    return best if bd <= 2 else None


def _edit_distance(a: str, b: str) -> int:
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1]
