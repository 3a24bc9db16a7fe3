"""Report stage: one self-contained HTML page with the collision matrix, the audit and pictures.

Entry points: :func:`render_report` (pure, returns the HTML text) and :func:`write_report`
(renders and writes atomically). Inputs are the SRDF, and the JSON results of ``collisions``,
``audit`` and ``decompose`` (as files read with :mod:`setup_assist.report.inputs`, or the same
dicts in memory).
"""

from setup_assist.report.data import PairRow, ReportData, build_report_data
from setup_assist.report.inputs import (
    AcmRun,
    AuditRun,
    DecompositionRun,
    ReportInputError,
    parse_acm,
    parse_audit,
    parse_decomposition,
)
from setup_assist.report.render import ReportOptions, generated_timestamp, render_report, write_report

__all__ = [
    "AcmRun",
    "AuditRun",
    "DecompositionRun",
    "PairRow",
    "ReportData",
    "ReportInputError",
    "ReportOptions",
    "build_report_data",
    "generated_timestamp",
    "parse_acm",
    "parse_audit",
    "parse_decomposition",
    "render_report",
    "write_report",
]
