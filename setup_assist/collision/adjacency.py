"""MoveIt's "Adjacent" relation: links joined by a joint once geometry-less links are contracted.

``computeConnectionGraph`` in MoveIt's Setup Assistant: every joint (any type) is an edge
between its parent and child link; then, repeatedly until nothing changes, every link without
collision geometry connects all its neighbours to each other. A pair is Adjacent when it is an
edge of that graph and both links have collision geometry.
"""

from __future__ import annotations

from setup_assist.model.types import RobotModel


def connection_graph(model: RobotModel) -> dict[str, set[str]]:
    """The contracted link graph: ``{link: neighbours}`` over all links."""
    g: dict[str, set[str]] = {ln.name: set() for ln in model.links}
    for j in model.joints:
        if j.parent in g and j.child in g and j.parent != j.child:
            g[j.parent].add(j.child)
            g[j.child].add(j.parent)
    geomless = [ln.name for ln in model.links if not ln.has_collision]
    changed = True
    while changed:
        changed = False
        for name in geomless:
            nb = sorted(g[name])
            for i, a in enumerate(nb):
                for b in nb[i + 1 :]:
                    if b not in g[a]:
                        g[a].add(b)
                        g[b].add(a)
                        changed = True
    return g


def adjacent_pairs(model: RobotModel) -> frozenset[tuple[str, str]]:
    """Adjacent pairs ``(link1, link2)`` with ``link1 < link2``, both links with geometry."""
    geo = set(model.collision_links)
    g = connection_graph(model)
    out = set()
    for a in geo:
        for b in g[a]:
            if b in geo and a != b:
                out.add((a, b) if a < b else (b, a))
    return frozenset(out)
