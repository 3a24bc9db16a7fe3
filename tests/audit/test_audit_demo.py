"""The bundled demo arm: concave meshes (hull-only collisions), near misses, geometry-less links."""

from __future__ import annotations

import pytest

from setup_assist.audit import AuditOptions, audit_srdf
from setup_assist.srdf import parse_srdf


@pytest.fixture(scope="module")
def demo_report(demo_model, audit_data):
    srdf = parse_srdf(audit_data / "demo_arm_audit.srdf")
    return audit_srdf(demo_model, srdf, AuditOptions(samples=0, seed=1, jobs=1, margin=0.0045))


def _v(rep):
    return {(e.link1, e.link2): e for e in rep.entries}


def test_demo_arm_verdicts(demo_report):
    got = {k: e.verdict for k, e in _v(demo_report).items()}
    assert got == {
        ("base_link", "shoulder_link"): "confirmed",
        ("base_link", "upper_arm_link"): "confirmed",
        ("wrist_1_link", "wrist_3_link"): "hull_only",
        ("finger_left_link", "finger_right_link"): "near_miss",
        ("upper_arm_link", "wrist_1_link"): "unsafe",
        ("gripper_base", "wrist_3_link"): "confirmed",  # adjacent through the geometry-less tool0
        ("camera_link", "forearm_link"): "no_geometry",  # camera_link is visual-only
    }


def test_hull_only_collides_on_hulls_not_meshes(demo_report, demo_independent):
    """wrist_1's fork is concave: its hull swallows the flange, the mesh never touches it."""
    e = _v(demo_report)[("wrist_1_link", "wrist_3_link")]
    assert e.witness is not None and e.contact.geometry == "hull"
    assert not demo_independent.collides(e.witness, e.link1, e.link2)
    assert e.min_distance is not None and 0.0045 <= e.min_distance <= 0.0055  # 5 mm by design


def test_near_miss_reports_distance_and_configuration(demo_report, demo_independent):
    e = _v(demo_report)[("finger_left_link", "finger_right_link")]
    assert e.min_distance == pytest.approx(0.004, abs=1e-4)  # fingers closed: 4 mm apart
    assert e.closest is not None and e.closest["finger_left_joint"] == pytest.approx(0.0, abs=1e-6)
    assert not demo_independent.collides(e.closest, e.link1, e.link2)


def test_unsafe_demo_witness_collides_independently(demo_report, demo_independent):
    e = _v(demo_report)[("upper_arm_link", "wrist_1_link")]
    assert demo_independent.collides(e.witness, e.link1, e.link2)


def test_margin_decides_near_miss(demo_model, audit_data):
    srdf = parse_srdf(audit_data / "demo_arm_audit.srdf")
    rep = audit_srdf(demo_model, srdf, AuditOptions(samples=0, seed=1, jobs=1, margin=0.003))
    assert _v(rep)[("finger_left_link", "finger_right_link")].verdict == "confirmed"


@pytest.mark.slow
def test_decomposed_geometry_removes_the_hull_only_collision(demo_model, audit_data):
    """With convex pieces (CoACD) the concave fork no longer swallows the flange."""
    from setup_assist.geometry import decompose_robot
    from setup_assist.geometry.decompose import DecomposeOptions

    dec = decompose_robot(demo_model, DecomposeOptions(threshold=0.1))
    srdf = parse_srdf(audit_data / "demo_arm_audit.srdf")
    rep = audit_srdf(
        demo_model,
        srdf,
        AuditOptions(samples=0, seed=1, jobs=1, margin=0.0045, geometry="decomposed", decomposition=dec),
    )
    v = _v(rep)
    assert v[("wrist_1_link", "wrist_3_link")].verdict == "confirmed"
    assert v[("upper_arm_link", "wrist_1_link")].verdict == "unsafe"


def test_srdf_for_another_robot_is_a_diagnostic(demo_model, tmp_path):
    p = tmp_path / "other.srdf"
    p.write_text(
        '<robot name="other"><disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/></robot>'
    )
    rep = audit_srdf(demo_model, parse_srdf(p), AuditOptions(samples=0, jobs=1))
    assert "srdf-robot-name" in [d.code for d in rep.diagnostics]
    assert rep.entries[0].verdict == "confirmed"
