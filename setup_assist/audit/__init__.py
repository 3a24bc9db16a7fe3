"""Audit an existing SRDF: find the ``disable_collisions`` entries that let the robot hit itself.

``audit_srdf(model, srdf, AuditOptions(...)) -> AuditReport``; every entry gets a verdict
(:data:`VERDICTS`), unsafe ones a witness configuration re-verified on the URDF's collision
meshes. Reuses the collision stage's sampler, checker and geometry modes, and its targeted
search (:mod:`setup_assist.collision.search`).
"""

from setup_assist.audit.core import audit_srdf
from setup_assist.audit.fix import fixed_srdf_text
from setup_assist.audit.locate import AuditInputError, find_srdf
from setup_assist.audit.output import format_junit, format_table, report_to_dict
from setup_assist.audit.stats import p_upper_95
from setup_assist.audit.types import STALE_VERDICTS, VERDICTS, AuditOptions, AuditReport, Contact, EntryAudit
from setup_assist.collision.search import SearchResult, minimize_signed_distance, pair_rng

__all__ = [
    "STALE_VERDICTS",
    "VERDICTS",
    "AuditInputError",
    "AuditOptions",
    "AuditReport",
    "Contact",
    "EntryAudit",
    "SearchResult",
    "audit_srdf",
    "find_srdf",
    "fixed_srdf_text",
    "format_junit",
    "format_table",
    "minimize_signed_distance",
    "p_upper_95",
    "pair_rng",
    "report_to_dict",
]
