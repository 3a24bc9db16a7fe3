"""``--fix``: the SRDF with the unsafe entries removed, every other byte unchanged."""

from __future__ import annotations

from setup_assist.audit.types import AuditReport
from setup_assist.srdf import remove_disabled_pairs


def fixed_srdf_text(text: str, report: AuditReport) -> tuple[str, list[tuple[str, str]]]:
    """Remove every entry of an unsafe pair from the SRDF ``text``.

    Duplicated entries of an unsafe pair go too (any of them would disable the pair).
    Everything else (other entries, groups, comments, whitespace, line endings) is kept
    byte for byte.

    Returns:
        ``(new_text, removed_pairs)`` with the pairs sorted.
    """
    drop = sorted({e.key for e in report.entries if e.verdict == "unsafe"})
    return remove_disabled_pairs(text, drop), drop
