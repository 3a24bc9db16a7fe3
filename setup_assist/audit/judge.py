"""From what is known about a pair to a verdict on an SRDF entry (pure logic, no geometry).

The rule behind every verdict: a ``<disable_collisions>`` entry is justified when the pair is
Adjacent, in collision in the default state (Default), almost always in collision (Always), or
never in collision. An entry whose own reason no longer holds is *stale*; a stale entry whose
pair can actually collide (a witness, re-verified on the URDF's collision meshes) is *unsafe*,
as is a ``Never`` (or reason-less) entry with a witness.

Which entries are searched for a witness (:func:`needs_search`):

* ``Never`` and reason-less entries (old SRDFs such as ur5's), unless the pair is Adjacent (or,
  for reason-less entries, Default / Always now: the disable is justified either way);
* stale ``Adjacent`` / ``Default`` / ``Always`` entries whose pair has no other justification;
* ``User`` entries (and reasons MoveIt does not know, which it reads as User) only with
  ``check_user``: they are deliberate human choices, typically for pairs that do collide.
"""

from __future__ import annotations

from dataclasses import dataclass

from setup_assist.audit.types import OVERLAP_FRACTION, Contact, EntryAudit, hide_severity
from setup_assist.srdf import REASONS


@dataclass(frozen=True, slots=True)
class PairFacts:
    """What stages 1-2 found about one link pair.

    Attributes:
        adjacent: MoveIt calls the pair Adjacent (topology).
        default_collides: In collision in the default state on the mesh geometry.
        acm_reason: The ACM stage's class now: ``Adjacent``, ``Default``, ``Always``, ``Never``
            or None (collides in some samples).
        collisions: Uniform samples in collision (stage 1).
        samples: Uniform samples checked (stage 1).
        witness: ``{joint: value}`` colliding on the mesh geometry, or None.
        contact: Where the witness collides.
        found_by: ``sampling``, ``targeted`` or ``default_state``.
        hull_witness: ``{joint: value}`` colliding on the search geometry but not on the mesh.
        min_distance: [m] closest approach found without collision (None: not searched).
        closest: ``{joint: value}`` where ``min_distance`` was found.
        searched: A witness search ran.
        search_evaluations: Distance evaluations of stage 2.
        budget_exhausted: The time cap cut the search short.
        hidden: ``(collisions, samples)`` of uniform samples on the meshes (Default / Always /
            User entries: the collisions disabling the pair hides), or None.
    """

    adjacent: bool = False
    default_collides: bool = False
    acm_reason: str | None = "Never"
    collisions: int = 0
    samples: int = 0
    witness: dict[str, float] | None = None
    contact: Contact | None = None
    found_by: str | None = None
    hull_witness: dict[str, float] | None = None
    hull_contact: Contact | None = None
    min_distance: float | None = None
    closest: dict[str, float] | None = None
    searched: bool = False
    search_evaluations: int = 0
    budget_exhausted: bool = False
    hidden: tuple[int, int] | None = None


def effective_reason(reason: str | None) -> str | None:
    """MoveIt's reading of a reason attribute: unknown strings are ``User``; None stays None."""
    if reason is None or reason == "":
        return None
    return reason if reason in REASONS else "User"


def justification(reason: str | None, facts: PairFacts) -> str | None:
    """The rule that justifies disabling the pair now (``Adjacent``/``Default``/``Always``), or None."""
    if facts.adjacent:
        return "Adjacent"
    if facts.default_collides:
        return "Default"
    if facts.acm_reason == "Always":
        return "Always"
    return None


def needs_search(reason: str | None, facts: PairFacts, *, check_user: bool = False) -> bool:
    """Whether the entry's pair gets a witness search (see the module docstring).

    Only ``adjacent``, ``default_collides`` and ``acm_reason`` of ``facts`` are used.
    """
    r = effective_reason(reason)
    if r == "User":
        return check_user
    if r == "Never":
        return not facts.adjacent
    if r is None:
        return justification(r, facts) is None
    if r == "Adjacent":
        return not facts.adjacent and justification(r, facts) is None
    if r == "Default":
        return not facts.default_collides and justification(r, facts) is None
    if r == "Always":
        return facts.acm_reason != "Always" and justification(r, facts) is None
    return False


def _stale_verdict(r: str | None, facts: PairFacts) -> tuple[str, str] | None:
    """``(verdict, message)`` when the entry's own reason no longer holds."""
    if r == "Adjacent" and not facts.adjacent:
        return (
            "not_adjacent",
            "reason Adjacent, but no joint (or chain of links without geometry) connects the links any more",
        )
    if r == "Default" and not facts.default_collides:
        return "not_default", "reason Default, but the pair is not in collision in the default state any more"
    if r == "Always" and facts.acm_reason != "Always":
        frac = facts.collisions / facts.samples if facts.samples else 0.0
        return "not_always", f"reason Always, but the pair collided in only {frac:.1%} of {facts.samples} samples"
    return None


def judge(
    link1: str,
    link2: str,
    reason: str | None,
    line: int | None,
    facts: PairFacts,
    *,
    margin: float,
    check_user: bool = False,
) -> EntryAudit:
    """The verdict on one entry whose links exist, differ, have geometry and were not listed before."""
    from setup_assist.audit.stats import p_upper_95

    r = effective_reason(reason)
    now = justification(r, facts)
    current = now if now is not None else facts.acm_reason
    p95 = p_upper_95(facts.samples) if facts.collisions == 0 else None
    base = dict(
        link1=link1,
        link2=link2,
        reason=reason,
        line=line,
        current_reason=current,
        samples=facts.samples,
        collisions=facts.collisions,
        p_upper_95=p95,
        searched=facts.searched,
        search_evaluations=facts.search_evaluations,
        budget_exhausted=facts.budget_exhausted,
        min_distance=facts.min_distance,
        closest=facts.closest,
        hidden_collisions=facts.hidden[0] if facts.hidden else None,
        hidden_samples=facts.hidden[1] if facts.hidden else None,
    )
    stale = _stale_verdict(r, facts)
    if r == "User" and not check_user:
        hid = _hides(facts, "reason User (a deliberate choice, not searched: --check-user)", upper=1.01)
        if hid is not None:
            return EntryAudit(verdict="hides_collisions", message=hid[0], severity=hid[1], **base)
        rate = "" if facts.hidden is None else f"; no collision in {facts.hidden[1]} uniform samples on the meshes"
        return EntryAudit(
            verdict="user", message=f"reason User: a deliberate choice, not searched (use --check-user){rate}", **base
        )
    if not facts.searched:
        if stale is not None:
            v, msg = stale
            return EntryAudit(verdict=v, message=f"{msg}; still justified: the pair is {now} now", **base)
        why = {
            "Adjacent": "the links are adjacent",
            "Default": "the pair is in collision in the default state",
            "Always": "the pair is in collision in almost every sample",
        }.get(now or "", "")
        if now in ("Default", "Always") and r in ("Default", "Always", None):
            hid = _hides(facts, why, upper=OVERLAP_FRACTION if now == "Default" else 1.01, always=now == "Always")
            if hid is not None:
                return EntryAudit(verdict="hides_collisions", message=hid[0], severity=hid[1], **base)
            if facts.hidden is not None:
                why += f"; on the meshes it collides in {facts.hidden[0]} of {facts.hidden[1]} random configurations"
        return EntryAudit(verdict="confirmed", message=why or "justified", **base)
    prefix = f"{stale[1]}, and " if stale is not None else ""
    if facts.witness is not None:
        c = facts.contact
        where = f" on the meshes ({c.describe()})" if c else ""
        how = {
            "sampling": "uniform sampling",
            "targeted": "the targeted search",
            "default_state": "the default state",
        }.get(facts.found_by or "", "the search")
        msg = f"{prefix}the pair collides{where}: found by {how}"
        if facts.collisions:
            msg += f", in {facts.collisions} of {facts.samples} uniform samples"
        return EntryAudit(
            verdict="unsafe",
            message=msg,
            witness=facts.witness,
            contact=facts.contact,
            found_by=facts.found_by,
            **{**base, "min_distance": -(c.depth or 0.0) if c else 0.0},
        )
    if facts.min_distance is not None and facts.min_distance < margin:
        return EntryAudit(
            verdict="near_miss",
            message=f"{prefix}no collision found, but the links come within {facts.min_distance * 1000:.2f} mm (margin {margin * 1000:.1f} mm)",
            **base,
        )
    if stale is not None:
        v, msg = stale
        return EntryAudit(verdict=v, message=f"{msg}; no collision found either", **base)
    if facts.hull_witness is not None:
        c = facts.hull_contact
        where = f" ({c.describe()})" if c else ""
        return EntryAudit(
            verdict="hull_only",
            message=f"collides only on conservative geometry{where}; not on the URDF's collision meshes",
            witness=facts.hull_witness,
            contact=facts.hull_contact,
            found_by=facts.found_by,
            **base,
        )
    d = "" if facts.min_distance is None else f", closest approach {facts.min_distance * 1000:.1f} mm"
    return EntryAudit(verdict="confirmed", message=f"no collision found{d}", **base)


def _hides(facts: PairFacts, why: str, *, upper: float, always: bool = False) -> tuple[str, str] | None:
    """``(message, severity)`` when the disabled pair collides on the meshes in ``(0, upper)`` of random samples.

    Always entries are exempt (colliding almost everywhere is what justifies them) unless the
    meshes miss the Always threshold, which the stale verdict ``not_always`` reports instead.
    A Default pair colliding in at least :data:`OVERLAP_FRACTION` overlaps by construction.
    """
    if facts.hidden is None or always:
        return None
    k, n = facts.hidden
    frac = k / n if n else 0.0
    if k == 0 or frac >= upper:
        return None
    return (
        f"{why}, but disabling it hides collisions in {frac:.2%} of configurations "
        f"({k} of {n} uniform samples collide on the meshes)",
        hide_severity(frac),
    )
