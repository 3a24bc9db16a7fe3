"""Which pairs of the report get a picture, and in which configuration (:func:`select_pictures`).

Unsafe entries first (at their mesh-verified witness), then near misses and pairs that collided
in sampling, then a few evenly spread examples of sampled Default and Always pairs; every
choice is deterministic. :class:`ReportOptions` says how many; :mod:`.render` draws them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.report.data import SEVERITY_ORDER, PairRow, ReportData
from setup_assist.report.inputs import Witness, format_float

#: Audit entry details shown in picture captions, with their labels (others are left out).
_DETAIL_LABELS = (
    ("contact", "contact"),
    ("current_reason", "computed now"),
    ("found_by", "found by"),
    ("budget_exhausted", "time budget exhausted"),
)


@dataclass(frozen=True)
class ReportOptions:
    """How to render the report.

    Attributes:
        title: Page title (default ``Collision report: <robot>``).
        timestamp: Text put in the "generated" line (e.g. an ISO date); None leaves it out, which
            makes the output depend on the inputs only.
        pictures: Draw PNG pictures (False: faster, smaller page, no pictures section).
        examples_per_reason: Pictures of sampled Default and of sampled Always pairs (each).
        max_problem_pictures: At most this many pictures of unsafe / near-miss / collided pairs.
        inputs: ``(role, file name, sha256)`` of the input files, listed on the page.
        picture_size: ``(width, height)`` of each picture [px].
    """

    title: str | None = None
    timestamp: str | None = None
    pictures: bool = True
    examples_per_reason: int = 2
    max_problem_pictures: int = 24
    inputs: tuple[tuple[str, str, str], ...] = ()
    picture_size: tuple[int, int] = (760, 380)

    def __post_init__(self) -> None:
        if self.examples_per_reason < 0 or self.max_problem_pictures < 0:
            raise ValueError("picture counts must be >= 0")
        object.__setattr__(self, "inputs", tuple(tuple(i) for i in self.inputs))


@dataclass(frozen=True)
class PictureSpec:
    """One picture to draw.

    Attributes:
        row: The pair.
        kind: ``unsafe``, ``near_miss``, ``collided``, ``Default`` or ``Always``.
        why: Caption text: why this pair and this configuration.
        q: ``(n_dof,) float`` the configuration, in ``active_joint_names`` order [rad] / [m].
        given: Names of the joints whose values came from the witness (others: default state).
        details: Extra caption text (audit details), may be empty.
    """

    row: PairRow
    kind: str
    why: str
    q: np.ndarray
    given: frozenset[str] = field(default_factory=frozenset)
    details: str = ""


def _config(model, witness: Witness | None, diags: list[Diagnostic], what: str) -> tuple[np.ndarray, frozenset[str]]:
    q = model.default_configuration()
    if not witness:
        return q, frozenset()
    active = {n: k for k, n in enumerate(model.active_joint_names)}
    given, unknown = set(), []
    for name, v in witness:
        if name in active and v is not None:
            q[active[name]] = v
            given.add(name)
        elif not (model.has_joint(name) and model.joint(name).mimic is not None):
            unknown.append(name)
    if unknown:
        diags.append(
            Diagnostic(
                "warning",
                "witness-unknown-joint",
                f"{what}: witness names joints the robot does not move: {', '.join(unknown)}",
            )
        )
    return q, frozenset(given)


def _spread(rows: list[PairRow], k: int) -> list[PairRow]:
    """Up to ``k`` rows evenly spread over ``rows`` (deterministic)."""
    if k <= 0 or not rows:
        return []
    if len(rows) <= k:
        return rows
    if k == 1:
        return [rows[len(rows) // 2]]
    idx = sorted({round(t * (len(rows) - 1) / (k - 1)) for t in range(k)})
    return [rows[i] for i in idx]


def select_pictures(model, data: ReportData, options: ReportOptions) -> tuple[list[PictureSpec], list[Diagnostic], str]:
    """Which pairs get a picture, in which configuration (unsafe first, then examples).

    Returns:
        The pictures, diagnostics about witnesses, and a note for the page ("" if none).
    """
    diags: list[Diagnostic] = []
    specs: list[PictureSpec] = []
    problems = sorted(
        (r for r in data.pairs if r.severity in ("unsafe", "near_miss", "collided")),
        key=lambda r: (SEVERITY_ORDER.index(r.severity), r.i, r.j),
    )
    no_witness = []
    for r in problems:
        label = f"{r.link1}/{r.link2}"
        if r.severity in ("unsafe", "near_miss"):
            a = r.audit
            assert a is not None
            w = a.witness if r.severity == "unsafe" else (a.closest or a.witness)
            if w is None:
                no_witness.append(label)
                continue
            q, given = _config(model, w, diags, label)
            if r.severity == "unsafe":
                why = f"audit verdict <b>unsafe</b>: the SRDF disables it ({r.reason or 'not disabled'}) but the pair collides here"
            else:
                dist = f" (closest distance {format_float(a.min_distance)} m)" if a.min_distance is not None else ""
                why = f"audit verdict <b>near miss</b>: closest configuration found{dist}"
            shown = dict(a.details)
            details = "; ".join(
                ([a.message] if a.message else []) + [f"{name}: {shown[k]}" for k, name in _DETAIL_LABELS if k in shown]
            )
            specs.append(PictureSpec(r, r.severity, why, q, given, details))
        else:
            if r.witness is None:
                no_witness.append(label)
                continue
            q, given = _config(model, r.witness, diags, label)
            why = f"the SRDF says <b>Never</b>, but it collided in {r.collisions} of {r.samples} samples; one of them"
            specs.append(PictureSpec(r, "collided", why, q, given))
    note = ""
    if len(specs) > options.max_problem_pictures:
        note = f"{len(specs) - options.max_problem_pictures} more pairs that need attention are not drawn."
        specs = specs[: options.max_problem_pictures]
    if no_witness:
        diags.append(
            Diagnostic(
                "info", "no-witness", f"no witness configuration in the inputs for {', '.join(no_witness)}: not drawn"
            )
        )
    for reason in ("Default", "Always"):
        rows = [r for r in data.pairs if r.reason == reason and r.severity not in ("unsafe", "near_miss", "collided")]
        for r in _spread(rows, options.examples_per_reason):
            n = f"; collided in {r.collisions} of {r.samples} samples" if r.samples else ""
            if r.witness is not None:
                q, given = _config(model, r.witness, diags, f"{r.link1}/{r.link2}")
                at_default = bool(np.array_equal(q, model.default_configuration()))
                where = "its witness, MoveIt's default state" if at_default else "its witness configuration"
                why = f"a sampled <b>{reason}</b> pair{n}, in {where}"
            elif reason == "Default":
                q, given = model.default_configuration(), frozenset()
                why = "a sampled <b>Default</b> pair, at MoveIt's default state (where Default pairs collide)"
            else:
                q, given = model.default_configuration(), frozenset()
                why = "a sampled <b>Always</b> pair; no witness in the inputs, shown at MoveIt's default state"
            specs.append(PictureSpec(r, reason, why, q, given))
    return specs, diags, note
