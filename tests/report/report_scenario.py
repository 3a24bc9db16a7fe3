"""Build report inputs for tests: a real collision matrix, an SRDF with planted wrong entries, an audit.

The collision matrix and the audit come from the real stages (few samples, one process).
"""

from __future__ import annotations

import re

from setup_assist.collision import CollisionOptions, compute_collision_matrix
from setup_assist.srdf import parse_srdf


def acm_json(model, samples: int = 2000, seed: int = 3) -> dict:
    """The collisions JSON of ``model`` (real computation, one process)."""
    return compute_collision_matrix(model, CollisionOptions(samples=samples, seed=seed, jobs=1)).to_json()


def colliding_enabled_pairs(acm: dict) -> list[dict]:
    """Pairs the matrix leaves enabled (seen colliding), sorted by collision count, rarest first."""
    return sorted(
        (p for p in acm["pairs"] if p["reason"] is None and p.get("witness")),
        key=lambda p: (p["collisions"], p["link1"], p["link2"]),
    )


def planted_srdf_text(srdf_text: str, pairs: list[tuple[str, str]]) -> str:
    """``srdf_text`` with ``Never`` entries for ``pairs`` added before ``</robot>``."""
    extra = "".join(f'  <disable_collisions link1="{a}" link2="{b}" reason="Never"/>\n' for a, b in pairs)
    return re.sub(r"</robot>\s*$", extra + "</robot>\n", srdf_text)


def audit_doc(model, srdf_path, samples: int = 1000, seed: int = 3) -> dict:
    """The audit JSON of ``srdf_path`` (real audit stage, small effort, one process)."""
    from setup_assist.audit import AuditOptions, audit_srdf, report_to_dict

    opts = AuditOptions(samples=samples, seed=seed, jobs=1, restarts=1, max_iter=10, budget_s=20.0)
    return report_to_dict(audit_srdf(model, parse_srdf(srdf_path), opts))


def with_near_miss(doc: dict, link1: str, link2: str, closest: dict[str, float], distance: float) -> dict:
    """A copy of an audit document in which the entry ``link1``/``link2`` is a near miss.

    The audit finds no near miss on panda's SRDF at test effort; this lets the report's
    near-miss rendering be tested on an otherwise real document.
    """
    entries = []
    for e in doc["entries"]:
        if {e["link1"], e["link2"]} == {link1, link2}:
            e = dict(e, verdict="near_miss", closest=closest, min_distance=distance, message="closer than the margin")
        entries.append(e)
    return dict(doc, entries=entries)
