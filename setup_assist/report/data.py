"""Merge the SRDF, the collision-matrix JSON and the audit JSON into one row per link pair.

The matrix covers every unordered pair of links with collision geometry, in the model's link
order (so adjacent links sit next to the diagonal). Which pairs are disabled comes from the SRDF
when one is given (that is what MoveIt will use), else from the collision-matrix JSON; the JSON
adds counts, bounds and witnesses, the audit adds verdicts. Entries naming links outside the
matrix (missing links, links without geometry) are kept aside with a diagnostic.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Literal

from setup_assist.audit.types import VERDICTS
from setup_assist.errors import Diagnostic
from setup_assist.report.inputs import AcmRun, AuditEntry, AuditRun, DecompositionRun, Witness
from setup_assist.srdf import REASONS, Srdf

#: Reason categories of the matrix, in legend order; None means the pair stays enabled.
CATEGORIES = ("Adjacent", "Default", "Always", "Never", "User")

Severity = Literal["unsafe", "near_miss", "collided", "hides", "stale", "differs", "ok"]

#: Severity order for "what needs attention first".
SEVERITY_ORDER: tuple[Severity, ...] = ("unsafe", "near_miss", "collided", "hides", "stale", "differs", "ok")

#: Audit verdicts (``setup-assist audit``), most severe first; unknown verdicts rank after them.
AUDIT_VERDICTS = VERDICTS

#: Audit verdicts that need no action: justified, a deliberate User choice, or a collision on
#: conservative geometry only (MoveIt checks the meshes). Every other non-unsafe, non-near-miss
#: verdict says the entry is stale.
_OK_VERDICTS = frozenset({"confirmed", "user", "hull_only"})


def verdict_rank(verdict: str) -> float:
    """Position of ``verdict`` in :data:`AUDIT_VERDICTS` (unknown verdicts: just before ``hull_only``)."""
    if verdict in AUDIT_VERDICTS:
        return float(AUDIT_VERDICTS.index(verdict))
    return AUDIT_VERDICTS.index("hull_only") - 0.5


def category(reason: str | None) -> str:
    """MoveIt's reading of a ``reason`` attribute: a known reason, else ``User``."""
    return reason if reason in REASONS else "User"


@dataclass(frozen=True, slots=True)
class PairRow:
    """Everything known about one pair of links with collision geometry.

    Attributes:
        i: Matrix index of ``link1`` (``i < j``).
        j: Matrix index of ``link2``.
        link1: ``links[i]``.
        link2: ``links[j]``.
        reason: Category (one of :data:`CATEGORIES`) when disabled, None when enabled.
        reason_text: The ``reason`` as written (SRDF attribute or JSON), None if absent.
        source: Where ``reason`` comes from: ``srdf``, ``acm`` or None (no input said anything).
        srdf_line: Line of the ``disable_collisions`` entry.
        computed: Reason the collision-matrix JSON computed (None: enabled); meaningful only when
            ``in_acm`` is true.
        in_acm: Whether the collision-matrix JSON lists the pair.
        collisions: Samples in which the pair collided.
        samples: Samples checked for the pair.
        p_upper_95: 95% upper bound on the collision probability (Never pairs).
        min_distance: Closest distance seen in sampling [m], when given.
        witness: A configuration in which the pair collided (collision-matrix JSON).
        audit: The audit's entry for the pair, if any.
    """

    i: int
    j: int
    link1: str
    link2: str
    reason: str | None
    reason_text: str | None
    source: str | None
    srdf_line: int | None
    computed: str | None
    in_acm: bool
    collisions: int | None
    samples: int | None
    p_upper_95: float | None
    min_distance: float | None
    witness: Witness | None
    audit: AuditEntry | None

    @property
    def anchor(self) -> str:
        """HTML id of the pair's table row."""
        return f"pair-{self.i}-{self.j}"

    @property
    def differs(self) -> bool:
        """The SRDF's reason is not what the collision matrix computed."""
        return self.source == "srdf" and self.in_acm and self.reason != self.computed

    @property
    def severity(self) -> Severity:
        """How much attention the pair needs (see :data:`SEVERITY_ORDER`)."""
        if self.audit is not None:
            v = self.audit.verdict
            if v == "unsafe":
                return "unsafe"
            if v == "near_miss":
                return "near_miss"
            if v == "hides_collisions":  # justified, but disabling it hides collisions elsewhere
                return "hides"
        if self.reason == "Never" and (self.collisions or 0) > 0:
            return "collided"
        if self.audit is not None and self.audit.verdict not in _OK_VERDICTS:
            return "stale"
        if self.differs:
            return "differs"
        return "ok"


@dataclass(frozen=True, slots=True)
class OffMatrixEntry:
    """An input entry naming a link outside the matrix (missing, or without collision geometry)."""

    source: str
    link1: str
    link2: str
    reason: str | None
    verdict: str | None
    line: int | None
    problem: str


@dataclass(frozen=True)
class ReportData:
    """The merged contents of a report (pure data; rendering is separate).

    Attributes:
        links: Links with collision geometry, in model order (the matrix axes).
        pairs: One row per unordered pair ``(i, j)``, ``i < j``, in row-major order.
        off_matrix: Entries the matrix cannot show.
        diagnostics: The model's diagnostics, then the inputs', then those found while merging.
    """

    robot_name: str
    n_links_total: int
    links: tuple[str, ...]
    pairs: tuple[PairRow, ...]
    off_matrix: tuple[OffMatrixEntry, ...]
    srdf: Srdf | None
    acm: AcmRun | None
    audit: AuditRun | None
    decomposition: DecompositionRun | None
    diagnostics: tuple[Diagnostic, ...]

    def reason_counts(self) -> dict[str, int]:
        """Pairs per category (and ``enabled``), every key present."""
        c = Counter(p.reason or "enabled" for p in self.pairs)
        return {k: c.get(k, 0) for k in (*CATEGORIES, "enabled")}

    def severity_counts(self) -> dict[str, int]:
        """Pairs per severity, every key present."""
        c = Counter(p.severity for p in self.pairs)
        return {k: c.get(k, 0) for k in SEVERITY_ORDER}

    def verdict_counts(self) -> dict[str, int]:
        """Audit entries per verdict, including off-matrix ones, sorted by verdict."""
        c = Counter(p.audit.verdict for p in self.pairs if p.audit is not None)
        c.update(e.verdict for e in self.off_matrix if e.verdict is not None)
        return dict(sorted(c.items()))

    def pair(self, a: str, b: str) -> PairRow:
        """The row of links ``a`` and ``b`` (either order); KeyError if not in the matrix."""
        idx = {n: k for k, n in enumerate(self.links)}
        i, j = sorted((idx[a], idx[b]))
        n = len(self.links)
        return self.pairs[i * n - i * (i + 1) // 2 + (j - i - 1)]


def _diag(code: str, message: str, severity: str = "warning", path=None, line=None) -> Diagnostic:
    return Diagnostic(severity=severity, code=code, message=message, path=path, line=line)  # type: ignore[arg-type]


def _off_problem(model, a: str, b: str) -> str:
    bad = []
    for n in (a, b):
        if not model.has_link(n):
            bad.append(f"'{n}' is not a link of the robot")
        elif not model.link(n).has_collision:
            bad.append(f"'{n}' has no collision geometry")
    return "; ".join(bad) if bad else f"'{a}' and '{b}' are the same link"


def build_report_data(
    model,
    *,
    srdf: Srdf | None = None,
    acm: AcmRun | None = None,
    audit: AuditRun | None = None,
    decomposition: DecompositionRun | None = None,
) -> ReportData:
    """Merge the inputs into rows (pure; computes no collisions).

    Args:
        model: The :class:`~setup_assist.model.RobotModel` (its collision links are the axes).
        srdf: The SRDF whose ``disable_collisions`` the report shows, if any.
        acm: The collision-matrix JSON, if any.
        audit: The audit JSON, if any.
        decomposition: The decomposition JSON, if any (carried through for the report).
    """
    links = tuple(model.collision_links)
    idx = {n: k for k, n in enumerate(links)}
    diags: list[Diagnostic] = list(model.diagnostics)
    for run in (acm, audit, decomposition):
        if run is not None:
            diags.extend(run.diagnostics)
    for what, run in (("collision matrix JSON", acm), ("audit JSON", audit)):
        robot = getattr(run, "robot", None)
        if robot is not None and robot != model.name:
            diags.append(
                _diag("input-robot-name", f"the {what} is for robot '{robot}', the URDF is '{model.name}'", "error")
            )
    off: list[OffMatrixEntry] = []

    def key(a: str, b: str) -> tuple[int, int] | None:
        if a in idx and b in idx and a != b:
            i, j = idx[a], idx[b]
            return (i, j) if i < j else (j, i)
        return None

    srdf_map: dict[tuple[int, int], tuple[str | None, int | None]] = {}
    if srdf is not None:
        if srdf.robot_name != model.name:
            diags.append(
                _diag(
                    "srdf-robot-name",
                    f"the SRDF is for robot '{srdf.robot_name}', the URDF is '{model.name}'",
                    "error",
                    srdf.path,
                )
            )
        for d in srdf.disabled:
            k = key(d.link1, d.link2)
            if k is None:
                problem = _off_problem(model, d.link1, d.link2)
                off.append(OffMatrixEntry("srdf", d.link1, d.link2, d.reason, None, d.line, problem))
                diags.append(
                    _diag(
                        "srdf-off-matrix",
                        f"disable_collisions {d.link1}/{d.link2}: {problem}",
                        path=srdf.path,
                        line=d.line,
                    )
                )
                continue
            if k in srdf_map:
                diags.append(
                    _diag(
                        "srdf-duplicate",
                        f"disable_collisions {d.link1}/{d.link2} is listed twice (first on line {srdf_map[k][1]})",
                        path=srdf.path,
                        line=d.line,
                    )
                )
                continue
            srdf_map[k] = (d.reason, d.line)
        if any(r is None for r, _ in srdf_map.values()):
            n = sum(r is None for r, _ in srdf_map.values())
            diags.append(
                _diag(
                    "srdf-no-reason",
                    f"{n} disable_collisions entries have no reason attribute (MoveIt reads them as User)",
                    "info",
                    srdf.path,
                )
            )

    acm_map = {}
    if acm is not None:
        for p in acm.pairs:
            k = key(p.link1, p.link2)
            if k is None:
                problem = _off_problem(model, p.link1, p.link2)
                off.append(OffMatrixEntry("collisions", p.link1, p.link2, p.reason, None, None, problem))
                diags.append(_diag("acm-off-matrix", f"collision matrix pair {p.link1}/{p.link2}: {problem}"))
                continue
            acm_map[k] = p
        missing = len(links) * (len(links) - 1) // 2 - len(acm_map)
        if missing > 0:
            diags.append(
                _diag(
                    "acm-incomplete",
                    f"the collision matrix JSON lists {len(acm_map)} of the robot's {len(acm_map) + missing} pairs (made for another version of the robot?)",
                )
            )

    audit_map = {}
    if audit is not None:
        for e in audit.entries:
            k = key(e.link1, e.link2)
            if k is None:
                problem = _off_problem(model, e.link1, e.link2)
                off.append(OffMatrixEntry("audit", e.link1, e.link2, e.reason, e.verdict, e.line, problem))
                continue
            if k not in audit_map or verdict_rank(e.verdict) < verdict_rank(audit_map[k].verdict):
                audit_map[k] = e  # a pair listed twice: keep its most severe verdict

    if srdf is None and acm is None:
        diags.append(
            _diag("no-acm-input", "no SRDF and no collision matrix JSON given: every pair is shown as enabled", "info")
        )

    rows = []
    n = len(links)
    for i in range(n):
        for j in range(i + 1, n):
            k = (i, j)
            ap = acm_map.get(k)
            if srdf is not None:
                s = srdf_map.get(k)
                reason_text = s[0] if s else None
                reason = category(s[0]) if s else None
                source, line = ("srdf", s[1]) if s else ("srdf", None)
            elif ap is not None:
                reason_text, reason, source, line = ap.reason, (category(ap.reason) if ap.reason else None), "acm", None
            else:
                reason_text, reason, source, line = None, None, None, None
            rows.append(
                PairRow(
                    i=i,
                    j=j,
                    link1=links[i],
                    link2=links[j],
                    reason=reason,
                    reason_text=reason_text,
                    source=source,
                    srdf_line=line,
                    computed=(category(ap.reason) if ap.reason else None) if ap is not None else None,
                    in_acm=ap is not None,
                    collisions=ap.collisions if ap else None,
                    samples=ap.samples if ap else None,
                    p_upper_95=ap.p_upper_95 if ap else None,
                    min_distance=ap.min_distance if ap else None,
                    witness=ap.witness if ap else None,
                    audit=audit_map.get(k),
                )
            )
    collided = [r for r in rows if r.severity == "collided"]
    if collided:
        names = ", ".join(f"{r.link1}/{r.link2}" for r in collided[:5]) + (" ..." if len(collided) > 5 else "")
        diags.append(
            _diag(
                "never-collided",
                f"{len(collided)} pairs the SRDF disables as Never collided in the sampling: {names}",
                "error",
                srdf.path if srdf else None,
            )
        )
    differs = [r for r in rows if r.differs]
    if differs:
        diags.append(
            _diag(
                "reason-differs",
                f"{len(differs)} pairs have an SRDF reason different from the computed one (see the 'computed' column)",
                "info",
                srdf.path if srdf else None,
            )
        )
    return ReportData(
        robot_name=model.name,
        n_links_total=len(model.links),
        links=links,
        pairs=tuple(rows),
        off_matrix=tuple(off),
        srdf=srdf,
        acm=acm,
        audit=audit,
        decomposition=decomposition,
        diagnostics=tuple(diags),
    )
