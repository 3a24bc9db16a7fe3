"""Planted wrong entries in real SRDFs: audit flags each, witnesses confirmed independently."""

from __future__ import annotations

import pytest

from setup_assist.audit import AuditOptions, audit_srdf, report_to_dict
from setup_assist.audit.stats import p_upper_95
from setup_assist.srdf import parse_srdf

pytestmark = pytest.mark.erd


@pytest.fixture(scope="module")
def planted(erd_model, audit_data):
    """The audit of panda_planted.srdf (seed 0, stage 1 = the 200 Always samples only)."""
    model = erd_model("panda")
    srdf = parse_srdf(audit_data / "panda_planted.srdf")
    return model, audit_srdf(model, srdf, AuditOptions(samples=0, seed=0, jobs=1))


def _by_pair(report):
    return {(e.link1, e.link2, e.reason): e for e in report.entries}


def test_every_planted_entry_gets_its_verdict(planted):
    _, rep = planted
    got = {k: e.verdict for k, e in _by_pair(rep).items()}
    assert got == {
        ("panda_link0", "panda_link1", "Adjacent"): "confirmed",
        ("panda_link5", "panda_link7", "Default"): "hides_collisions",  # collides elsewhere on the meshes
        ("panda_link0", "panda_link2", "Never"): "confirmed",
        ("panda_link1", "panda_link2", None): "confirmed",
        ("panda_link0", "panda_link6", "Never"): "unsafe",
        ("panda_link2", "panda_link6", "Never"): "unsafe",
        ("panda_link0", "panda_link3", "Adjacent"): "not_adjacent",
        ("panda_link1", "panda_link3", "Default"): "not_default",
        ("panda_link0", "panda_link9", "Never"): "missing_link",
        ("panda_link0", "panda_link8", "Never"): "no_geometry",
        ("panda_link2", "panda_link0", "Never"): "duplicate",
        ("panda_hand", "panda_link1", "User"): "hides_collisions",  # a deliberate choice, but it does collide
    }
    assert [e.line for e in rep.entries] == sorted(e.line for e in rep.entries)  # file order kept
    assert rep.has_unsafe and len(rep.unsafe) == 2


def test_unsafe_witnesses_collide_in_an_independent_check(planted, panda_independent):
    model, rep = planted
    for e in rep.unsafe:
        assert set(e.witness) == set(model.active_joint_names)
        b = model.bounds
        for i, j in enumerate(model.active_joint_names):
            assert b[i, 0] <= e.witness[j] <= b[i, 1]
        assert panda_independent.collides(e.witness, e.link1, e.link2), (e.link1, e.link2, e.witness)
        assert e.contact is not None and e.contact.geometry == "mesh"
        assert e.contact.element1.startswith(e.link1) and e.contact.element2.startswith(e.link2)
        assert e.min_distance is not None and e.min_distance <= 0.0


def test_rare_collision_is_found_by_the_targeted_search(planted, panda_independent):
    """panda_link2/panda_link6 collide in ~0.08 % of uniform samples: the 200 samples miss it."""
    _, rep = planted
    e = _by_pair(rep)[("panda_link2", "panda_link6", "Never")]
    assert e.collisions == 0 and e.samples == 200
    assert e.found_by == "targeted"
    assert 0 < e.search_evaluations < 500
    assert e.contact.depth is not None and e.contact.depth >= 1e-3  # pushed to at least min_depth on hulls
    # only the joints on the path between the links differ from the default state
    assert {j for j, v in e.witness.items() if v != 0.0} <= {
        "panda_joint3",
        "panda_joint4",
        "panda_joint5",
        "panda_joint6",
    }


def test_confirmed_entries_carry_statistics(planted):
    _, rep = planted
    e = _by_pair(rep)[("panda_link0", "panda_link2", "Never")]
    assert e.searched and e.witness is None
    assert e.samples == 200 and e.p_upper_95 == pytest.approx(p_upper_95(200)) == pytest.approx(1 - 0.05 ** (1 / 200))
    assert e.min_distance > 0.005 and e.closest is not None
    adj = _by_pair(rep)[("panda_link0", "panda_link1", "Adjacent")]
    assert not adj.searched and adj.current_reason == "Adjacent"


def test_stale_entries_say_what_the_pair_is_now(planted):
    _, rep = planted
    by = _by_pair(rep)
    na = by[("panda_link0", "panda_link3", "Adjacent")]
    assert na.current_reason == "Never" and na.searched and na.min_distance > 0.005
    nd = by[("panda_link1", "panda_link3", "Default")]
    assert nd.current_reason == "Never" and nd.searched
    assert "line 9" in by[("panda_link2", "panda_link0", "Never")].message


def test_check_user_searches_user_entries(erd_model, audit_data):
    model = erd_model("panda")
    srdf = parse_srdf(audit_data / "panda_planted.srdf")
    rep = audit_srdf(model, srdf, AuditOptions(samples=0, seed=0, jobs=1, check_user=True))
    e = next(x for x in rep.entries if x.reason == "User")
    assert e.verdict == "unsafe"  # panda_hand / panda_link1 collide in ~0.9 % of samples


def test_same_seed_same_report_any_jobs(erd, erd_model):
    """The reference panda SRDF (22 Never pairs, enough for the worker pool)."""
    model = erd_model("panda")
    srdf = parse_srdf(erd("panda").srdf)
    a = report_to_dict(audit_srdf(model, srdf, AuditOptions(samples=1000, seed=3, jobs=1, budget_s=None)), timing=False)
    b = report_to_dict(audit_srdf(model, srdf, AuditOptions(samples=1000, seed=3, jobs=2, budget_s=None)), timing=False)
    assert a == b
    assert a["counts"] == {"hides_collisions": 3, "confirmed": 32}


def test_the_independent_check_can_say_no(planted, panda_independent):
    """Guard against a check that always says "collides": the closest free configuration is free."""
    _, rep = planted
    e = _by_pair(rep)[("panda_link0", "panda_link2", "Never")]
    assert not panda_independent.collides(e.closest, e.link1, e.link2)


def test_mesh_geometry_search_finds_and_pushes_in_the_rare_witness(erd_model, audit_data, panda_independent):
    """--geometry mesh: the targeted search runs on triangle BVHs (no depth); the witness is pushed into the overlap."""
    model = erd_model("panda")
    srdf = parse_srdf(audit_data / "panda_planted.srdf")
    rep = audit_srdf(model, srdf, AuditOptions(samples=0, seed=0, jobs=1, geometry="mesh"))
    e = _by_pair(rep)[("panda_link2", "panda_link6", "Never")]
    assert e.verdict == "unsafe" and e.found_by == "targeted"
    assert panda_independent.collides(e.witness, e.link1, e.link2)


def test_progress_callback_sees_sampling_then_search(erd_model, audit_data):
    calls = []
    srdf = parse_srdf(audit_data / "panda_planted.srdf")
    audit_srdf(
        erd_model("panda"), srdf, AuditOptions(samples=2000, jobs=1), on_progress=lambda d, t: calls.append((d, t))
    )
    assert calls[0][1] >= 2000 and all(0 <= d <= t for d, t in calls)
    assert calls[-1] == (5, 5)  # the 5 searched entries' pairs


def test_hiding_entries_get_their_rate_and_severity(planted):
    _, rep = planted
    by = _by_pair(rep)
    d = by[("panda_link5", "panda_link7", "Default")]
    assert d.verdict == "hides_collisions" and d.severity == "high"
    assert 0.02 < d.hidden_fraction < 0.12  # measured 5.5 % (issue: 5.8 %)
    u = by[("panda_hand", "panda_link1", "User")]
    assert u.verdict == "hides_collisions" and u.hidden_collisions > 0 and u.severity is not None
    assert not any(e.verdict == "hides_collisions" for e in rep.unsafe)  # exit code 1 stays for unsafe only
    adj = by[("panda_link0", "panda_link1", "Adjacent")]
    assert adj.verdict == "confirmed" and adj.hidden_samples is None  # Adjacent: judged by topology


def test_witness_depths_are_measured_on_the_meshes_they_were_verified_on(planted):
    _, rep = planted
    for e in rep.unsafe:
        c = e.contact.to_dict()
        assert c["geometry"] == "mesh" and c["depth_geometry"] == "mesh"  # not the hull's depth
        assert c["depth"] is not None and c["depth"] > 0  # python-fcl's triangle contacts
