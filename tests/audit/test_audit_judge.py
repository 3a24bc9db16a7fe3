"""Verdict logic: which entries are searched, and what each combination of facts yields."""

from __future__ import annotations

import pytest

from setup_assist.audit.judge import PairFacts, effective_reason, judge, needs_search
from setup_assist.audit.types import VERDICTS, Contact, severity_rank

NEVER = PairFacts(acm_reason="Never", samples=1000)
ADJ = PairFacts(adjacent=True, acm_reason="Adjacent")
DEF = PairFacts(default_collides=True, acm_reason="Default")
ALW = PairFacts(acm_reason="Always", collisions=199, samples=200)
SOMETIMES = PairFacts(acm_reason=None, collisions=3, samples=1000)


def test_effective_reason_reads_unknown_as_user():
    assert effective_reason("Never") == "Never"
    assert effective_reason("Bogus") == "User"
    assert effective_reason(None) is None and effective_reason("") is None


@pytest.mark.parametrize(
    "reason,facts,searched",
    [
        ("Never", NEVER, True),
        ("Never", SOMETIMES, True),
        ("Never", ADJ, False),  # adjacent: disabled by MoveIt whatever the geometry
        ("Never", DEF, True),  # a Never entry in collision at the default state is wrong
        (None, NEVER, True),
        (None, ADJ, False),
        (None, DEF, False),
        (None, ALW, False),
        ("Adjacent", ADJ, False),
        ("Adjacent", NEVER, True),  # stale and unjustified: search
        ("Adjacent", DEF, False),  # stale but justified (Default now)
        ("Default", DEF, False),
        ("Default", NEVER, True),
        ("Default", ALW, False),
        ("Always", ALW, False),
        ("Always", SOMETIMES, True),
        ("User", SOMETIMES, False),
        ("Bogus", SOMETIMES, False),
    ],
)
def test_needs_search(reason, facts, searched):
    assert needs_search(reason, facts) is searched


def test_check_user_searches_user_entries():
    assert needs_search("User", SOMETIMES, check_user=True)


def _j(reason, facts, margin=0.005, **kw):
    return judge("a", "b", reason, 7, facts, margin=margin, **kw)


def _searched(facts, **kw):
    return PairFacts(**{**{f: getattr(facts, f) for f in facts.__slots__}, "searched": True, **kw})


def test_unsafe_with_witness():
    c = Contact(0.002, "a[0]:mesh", "b[0]:mesh", "mesh", "hull")
    e = _j("Never", _searched(NEVER, witness={"j": 1.0}, contact=c, found_by="targeted"))
    assert e.verdict == "unsafe" and e.witness == {"j": 1.0} and e.min_distance == -0.002
    assert "targeted search" in e.message and "2.00 mm" in e.message
    assert e.p_upper_95 == pytest.approx(1 - 0.05 ** (1 / 1000))  # never hit by uniform sampling


def test_stale_and_colliding_is_unsafe():
    e = _j("Adjacent", _searched(SOMETIMES, witness={"j": 0.0}, found_by="sampling"))
    assert e.verdict == "unsafe" and "reason Adjacent" in e.message and e.p_upper_95 is None


def test_near_miss_below_margin_only():
    assert _j("Never", _searched(NEVER, min_distance=0.004)).verdict == "near_miss"
    assert _j("Never", _searched(NEVER, min_distance=0.006)).verdict == "confirmed"
    assert _j("Never", _searched(NEVER, min_distance=0.004), margin=0.003).verdict == "confirmed"


def test_hull_only_after_near_miss():
    c = Contact(0.01, "a[0]:hull", "b[0]:hull", "hull", "hull")
    f = _searched(NEVER, hull_witness={"j": 0.0}, hull_contact=c, min_distance=0.02)
    assert _j("Never", f).verdict == "hull_only"
    f = _searched(NEVER, hull_witness={"j": 0.0}, hull_contact=c, min_distance=0.001)
    assert _j("Never", f).verdict == "near_miss"  # on the meshes it comes within the margin


@pytest.mark.parametrize(
    "reason,facts,verdict,current",
    [
        ("Adjacent", ADJ, "confirmed", "Adjacent"),
        ("Adjacent", DEF, "not_adjacent", "Default"),
        ("Default", ALW, "not_default", "Always"),
        ("Always", ALW, "confirmed", "Always"),
        ("Always", DEF, "not_always", "Default"),
        (None, DEF, "confirmed", "Default"),
        ("User", SOMETIMES, "user", None),
    ],
)
def test_unsearched_verdicts(reason, facts, verdict, current):
    e = _j(reason, facts)
    assert e.verdict == verdict and e.current_reason == current and not e.searched


def test_stale_searched_without_collision_stays_stale():
    e = _j("Default", _searched(NEVER, min_distance=0.05))
    assert e.verdict == "not_default" and e.current_reason == "Never"


def test_severity_order_is_total():
    assert severity_rank("unsafe") == 0 and severity_rank("confirmed") == len(VERDICTS) - 1
    assert severity_rank("near_miss") < severity_rank("hull_only")
