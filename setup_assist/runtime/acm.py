"""MoveIt's allowed collision matrix as the SRDF defines it."""

from __future__ import annotations

from setup_assist.errors import Diagnostic


def compute_acm(model, srdf) -> tuple[frozenset[tuple[str, str]], tuple[tuple[str, str], ...], list[Diagnostic]]:
    """MoveIt's ACM from the SRDF: allowed pairs, pairs to check, and findings.

    Order as in ``AllowedCollisionMatrix(const srdf::Model&)``: ``disable_default_collisions``
    sets a link's default entry, ``enable_collisions`` re-enables pairs, and
    ``disable_collisions`` wins last.
    """
    path = srdf.path
    diags: list[Diagnostic] = []
    specific: dict[tuple[str, str], bool] = {}
    seen: dict[tuple[str, str], int | None] = {}
    for e in srdf.enabled:
        specific[e.key] = False
    for d in srdf.disabled:
        if d.key in seen:
            diags.append(
                Diagnostic(
                    "warning",
                    "acm-duplicate",
                    f"disable_collisions {d.key[0]} / {d.key[1]} appears twice (first at line {seen[d.key]})",
                    path,
                    d.line,
                )
            )
        seen.setdefault(d.key, d.line)
        if d.link1 == d.link2:
            diags.append(
                Diagnostic(
                    "warning", "acm-self-pair", f"disable_collisions pairs link '{d.link1}' with itself", path, d.line
                )
            )
        specific[d.key] = True
    for e in srdf.enabled:
        if e.key in seen:
            diags.append(
                Diagnostic(
                    "warning",
                    "acm-contradiction",
                    f"{e.key[0]} / {e.key[1]} is both in enable_collisions (line {e.line}) and disable_collisions "
                    f"(line {seen[e.key]}); MoveIt applies disable_collisions last, so the pair is NOT checked",
                    path,
                    e.line,
                )
            )
    default_allowed = set(srdf.disable_default_links)
    links = model.collision_links
    allowed: set[tuple[str, str]] = set()
    enabled: list[tuple[str, str]] = []
    for i, a in enumerate(links):
        for b in links[i + 1 :]:
            key = (a, b) if a <= b else (b, a)
            allow = specific.get(key)
            if allow is None:
                allow = a in default_allowed or b in default_allowed
            if allow:
                allowed.add(key)
            else:
                enabled.append(key)
    for key, allow in specific.items():
        if allow:
            allowed.add(key)
    return frozenset(allowed), tuple(sorted(enabled)), diags
