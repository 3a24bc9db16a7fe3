"""Merging SRDF, collision-matrix JSON and audit JSON into one row per pair."""

from __future__ import annotations

import pytest

from setup_assist.report import build_report_data, parse_acm, parse_audit
from setup_assist.report.data import category
from setup_assist.srdf import parse_srdf


def _srdf(tmp_path, robot: str, entries: str):
    p = tmp_path / "r.srdf"
    p.write_text(f'<?xml version="1.0"?>\n<robot name="{robot}">\n{entries}</robot>\n')
    return parse_srdf(p)


def test_one_row_per_pair_in_matrix_order(demo_model):
    data = build_report_data(demo_model)
    n = len(demo_model.collision_links)
    assert data.links == tuple(demo_model.collision_links)
    assert len(data.pairs) == n * (n - 1) // 2
    assert [(r.i, r.j) for r in data.pairs] == [(i, j) for i in range(n) for j in range(i + 1, n)]
    assert all(r.reason is None for r in data.pairs)  # no input: everything enabled
    assert "no-acm-input" in {d.code for d in data.diagnostics}
    for r in data.pairs[::7]:
        assert data.pair(r.link2, r.link1) is r


def test_reasons_from_srdf_match_its_entries(erd, erd_model):
    model = erd_model("panda")
    srdf = parse_srdf(erd("panda").srdf)
    data = build_report_data(model, srdf=srdf)
    geo = set(model.collision_links)
    expected = {d.key: d.reason for d in srdf.disabled if d.link1 in geo and d.link2 in geo}
    got = {tuple(sorted((r.link1, r.link2))): r.reason for r in data.pairs if r.reason is not None}
    assert got == expected
    assert data.reason_counts()["enabled"] == len(data.pairs) - len(expected)
    assert all(r.source == "srdf" for r in data.pairs)


def test_reasons_from_acm_json_without_srdf(demo_model, demo_acm):
    data = build_report_data(demo_model, acm=parse_acm(demo_acm))
    by_key = {(p["link1"], p["link2"]): p for p in demo_acm["pairs"]}
    for r in data.pairs:
        p = by_key[tuple(sorted((r.link1, r.link2)))]
        assert r.reason == p["reason"]
        assert r.collisions == p["collisions"] and r.samples == p["samples"]
        assert r.p_upper_95 == p.get("p_upper_95")
        assert (r.witness is None) == (p.get("witness") is None)
        assert r.source == "acm" and not r.differs
    counts = data.reason_counts()
    for k, v in demo_acm["counts"].items():
        assert counts.get(k, 0) == v


def test_planted_never_entries_are_unsafe_and_collided(panda_case):
    c = panda_case
    data = build_report_data(
        c["model"], srdf=parse_srdf(c["srdf_path"]), acm=parse_acm(c["acm"]), audit=parse_audit(c["audit"])
    )
    sev = {tuple(sorted((r.link1, r.link2))): r.severity for r in data.pairs}
    for pair in c["planted"]:
        assert sev[pair] == "unsafe"
        row = data.pair(*pair)
        assert row.reason == "Never" and row.computed is None and row.differs
        assert row.audit.witness is not None and row.collisions > 0
    assert data.severity_counts()["unsafe"] == 2
    # without the audit, the ACM JSON alone flags them: Never, yet seen colliding
    data2 = build_report_data(c["model"], srdf=parse_srdf(c["srdf_path"]), acm=parse_acm(c["acm"]))
    assert sorted(tuple(sorted((r.link1, r.link2))) for r in data2.pairs if r.severity == "collided") == sorted(
        c["planted"]
    )
    assert "never-collided" in {d.code for d in data2.diagnostics}


def test_entries_outside_the_matrix_and_duplicates(tmp_path, demo_model):
    srdf = _srdf(
        tmp_path,
        "demo_arm",
        '<disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/>\n'
        '<disable_collisions link1="shoulder_link" link2="base_link" reason="Never"/>\n'
        '<disable_collisions link1="base_link" link2="no_such_link" reason="Never"/>\n'
        '<disable_collisions link1="base_link" link2="tool0" reason="Never"/>\n'
        '<disable_collisions link1="base_link" link2="wrist_1_link"/>\n'
        '<disable_collisions link1="base_link" link2="wrist_2_link" reason="Sometimes"/>\n',
    )
    data = build_report_data(demo_model, srdf=srdf)
    assert [(e.link2, e.line) for e in data.off_matrix] == [("no_such_link", 5), ("tool0", 6)]
    assert "is not a link" in data.off_matrix[0].problem and "no collision geometry" in data.off_matrix[1].problem
    codes = [d.code for d in data.diagnostics]
    assert codes.count("srdf-off-matrix") == 2 and "srdf-duplicate" in codes and "srdf-no-reason" in codes
    assert data.pair("base_link", "shoulder_link").reason == "Adjacent"  # the first entry wins, as in MoveIt
    no_reason = data.pair("base_link", "wrist_1_link")
    assert no_reason.reason == "User" and no_reason.reason_text is None
    odd = data.pair("base_link", "wrist_2_link")
    assert odd.reason == category("Sometimes") == "User" and odd.reason_text == "Sometimes"


def test_robot_name_mismatch_is_an_error_diagnostic(tmp_path, demo_model):
    data = build_report_data(demo_model, srdf=_srdf(tmp_path, "other_robot", ""))
    (d,) = [d for d in data.diagnostics if d.code == "srdf-robot-name"]
    assert d.severity == "error" and "other_robot" in d.message


def test_audit_pair_listed_twice_keeps_most_severe_verdict(demo_model):
    entry = {"link1": "base_link", "link2": "forearm_link", "reason": "Never", "witness": None, "min_distance": None}
    doc = {
        "entries": [dict(entry, verdict="duplicate"), dict(entry, verdict="unsafe"), dict(entry, verdict="confirmed")]
    }
    data = build_report_data(demo_model, audit=parse_audit(doc))
    row = data.pair("base_link", "forearm_link")
    assert row.audit.verdict == "unsafe" and row.severity == "unsafe"


@pytest.mark.parametrize(
    ("verdict", "severity"),
    [
        ("unsafe", "unsafe"),
        ("near_miss", "near_miss"),
        ("Near-Miss", "near_miss"),
        ("not_default", "stale"),
        ("hull_only", "ok"),
        ("user", "ok"),
        ("confirmed", "ok"),
    ],
)
def test_severity_of_verdicts(demo_model, verdict, severity):
    doc = [{"link1": "base_link", "link2": "forearm_link", "reason": "Never", "verdict": verdict}]
    assert build_report_data(demo_model, audit=parse_audit(doc)).pair("base_link", "forearm_link").severity == severity
