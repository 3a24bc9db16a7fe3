"""Pilz motion sequences (MoveGroupSequenceAction) on panda: blending and the radius rules.

The blended trajectory is checked from its sampled points alone: the tip by forward kinematics
(inside each blend sphere or on the straight segments), joint velocity and acceleration by finite
differences against joint_limits.yaml, tip speed and acceleration against pilz_cartesian_limits.yaml.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from motion_checks import assert_joint_limits, fd_acceleration, fd_velocity, tcp_positions

from setup_assist.runtime.pilz import read_cartesian_limits
from setup_assist.runtime.pilz.limits import group_joint_limits
from setup_assist.runtime.pilz.sequence import plan_sequence
from setup_assist.runtime.pilz.sequence_file import parse_sequence
from setup_assist.runtime.yamlsrc import parse_yaml_text

#: Tip offsets of the three goals from the start (a square corner path: +y, then -z, then -y).
CORNERS = ((0.0, 0.2, 0.0), (0.0, 0.2, -0.2), (0.0, 0.0, -0.2))


def _start_tip(pm):
    from setup_assist.runtime.ik import TipJacobian

    q0 = pm.named_state("arm", "ready")
    return TipJacobian(pm, "arm").pose_and_jacobian(q0[None])[0][0]


def _text(pm, radii, corners=CORNERS, scaling=0.1):
    from scipy.spatial.transform import Rotation

    T0 = _start_tip(pm)
    quat = Rotation.from_matrix(T0[:3, :3]).as_quat().tolist()
    lines = ["group: arm", "start: ready", f"velocity_scaling: {scaling}", f"acceleration_scaling: {scaling}", "items:"]
    for d, r in zip(corners, radii):
        pose = [*(T0[:3, 3] + np.array(d)).tolist(), *quat]
        lines.append(f"  - planner_id: LIN\n    pose: {pose}\n    blend_radius: {r}")
    return "\n".join(lines) + "\n"


def _seq(text):
    return parse_sequence(parse_yaml_text(text, "seq.yaml"))


def _dist_to_segment(P, a, b):
    d = b - a
    u = np.clip((P - a) @ d / (d @ d), 0.0, 1.0)
    return np.linalg.norm(P - (a + np.outer(u, d)), axis=1)


def test_three_lin_blended(panda_pm, panda_validity):
    pm = panda_pm
    radii = (0.05, 0.05, 0.0)
    res = plan_sequence(pm, _seq(_text(pm, radii)), panda_validity)
    assert res.success, res.message
    assert len(res.trajectories) == 1
    group, tr = res.trajectories[0]
    assert group == "arm"
    P = tcp_positions(pm, "arm", tr)
    p0 = _start_tip(pm)[:3, 3]
    goals = [p0 + np.array(c) for c in CORNERS]
    assert np.linalg.norm(P[0] - p0) < 1e-6 and np.linalg.norm(P[-1] - goals[-1]) < 1e-4
    # every point: inside a blend sphere, or on one of the straight segments (1 mm)
    segs = list(zip([p0, *goals[:-1]], goals))
    on_line = np.min([_dist_to_segment(P, a, b) for a, b in segs], axis=0)
    in_sphere = np.zeros(len(P), bool)
    for c, r in zip(goals[:2], radii[:2]):
        in_sphere |= np.linalg.norm(P - c, axis=1) <= r + 1e-3
    assert np.all((on_line <= 1e-3) | in_sphere), on_line[~in_sphere].max()
    # the corners are really blended: the path never reaches them, and leaves the lines inside the spheres
    for c in goals[:2]:
        assert np.linalg.norm(P - c, axis=1).min() > 0.005
    assert on_line.max() > 0.005
    # limits, from the sampled points alone
    jl = group_joint_limits(pm, "arm")
    assert_joint_limits(tr, jl.velocity, np.maximum(jl.acceleration, jl.deceleration))
    cl = read_cartesian_limits(pm.layout)
    t = tr.time_from_start
    assert np.linalg.norm(fd_velocity(t, P), axis=1).max() <= cl.max_trans_vel
    assert np.linalg.norm(fd_acceleration(t, P), axis=1).max() <= cl.max_trans_acc
    # one trajectory: no stop at the blended corners (the tip keeps moving there)
    speed = np.linalg.norm(fd_velocity(t, P), axis=1)
    assert speed[2:-2].min() > 0.01
    # deterministic
    again = plan_sequence(pm, _seq(_text(pm, radii)), panda_validity).trajectories[0][1]
    assert np.array_equal(again.positions, tr.positions) and np.array_equal(again.time_from_start, tr.time_from_start)
    # without blending the sequence stops at each corner and passes through it
    stop = plan_sequence(pm, _seq(_text(pm, (0, 0, 0))), panda_validity)
    Ps = tcp_positions(pm, "arm", stop.trajectories[0][1])
    assert np.linalg.norm(Ps - goals[0], axis=1).min() < 1e-4
    assert stop.trajectories[0][1].duration > tr.duration


@pytest.mark.parametrize(
    "radii, corners, status, item",
    [
        ((0.05, -0.05, 0.0), CORNERS, "sequence-negative-blend-radius", 1),
        ((0.05, 0.05, 0.05), CORNERS, "sequence-last-blend-radius-not-zero", 2),
        ((0.05, 0.16, 0.0), CORNERS, "sequence-overlapping-blend-radii", 0),
        # the first segment (3 cm) is shorter than its blend radius
        ((0.05, 0.0, 0.0), ((0.0, 0.03, 0.0), (0.0, 0.03, -0.2), (0.0, 0.0, -0.2)), "sequence-blend-radius-too-large", 0),
        # the last segment (3 cm) is shorter than the radius before it
        ((0.0, 0.05, 0.0), ((0.0, 0.2, 0.0), (0.0, 0.2, -0.2), (0.0, 0.2, -0.17)), "sequence-blend-radius-too-large", 1),
    ],
)
def test_radius_rules(panda_pm, panda_validity, radii, corners, status, item):
    res = plan_sequence(panda_pm, _seq(_text(panda_pm, radii, corners)), panda_validity)
    assert not res.success and res.status == status and res.item == item, (res.status, res.item, res.message)
    assert f"item {item}" in res.message or f"[{item}]" in res.message
    d = res.to_dict()
    assert d["error_code"]["name"] in ("INVALID_MOTION_PLAN", "FAILURE") and d["planned_trajectories"] == []


def test_start_state_only_on_the_first_item(panda_pm):
    text = _text(panda_pm, (0, 0, 0)).replace("    blend_radius: 0\n  - planner_id: LIN", "    blend_radius: 0\n  - start: ready\n    planner_id: LIN", 1)
    res = plan_sequence(panda_pm, _seq(text))
    assert res.status == "sequence-start-state-set" and res.item == 1 and res.error_code == "INVALID_ROBOT_STATE"


@pytest.mark.parametrize(
    "text, match, line",
    [
        ("items:\n  - planner_id: LIN\n    group: arm\n    goal: ready\n    speed: 3\n", "unknown key 'speed'", 5),
        ("items:\n  - planner_id: SPLINE\n    group: arm\n    goal: ready\n", "planner_id must be one of PTP, LIN, CIRC", 2),
        ("items:\n  - planner_id: LIN\n    group: arm\n    pose: [1, 2]\n", r"items\[0\].pose must be a list of 7", 4),
        ("items:\n  - planner_id: LIN\n    group: arm\n    goal: ready\n    blend_radius: big\n", "blend_radius must be a number", 5),
        ("items:\n  - planner_id: CIRC\n    group: arm\n    goal: ready\n", "CIRC needs 'interim' or 'center'", 2),
        ("items:\n  - planner_id: LIN\n    goal: ready\n", "no group", 2),
        ("items: []\n", "no items", 1),
    ],
)
def test_sequence_file_errors(text, match, line):
    from setup_assist.errors import UsageError

    with pytest.raises(UsageError, match=match) as e:
        _seq(text)
    assert e.value.path == "seq.yaml" and e.value.line == line


def test_cli_sequence(panda_pkg, panda_erd, panda_pm, tmp_path, capsys):
    from setup_assist.cli import main

    f = tmp_path / "seq.yaml"
    f.write_text(_text(panda_pm, (0.05, 0.05, 0.0)))
    out = tmp_path / "out.json"
    pp = [a for p in panda_erd.package_paths for a in ("--package-path", p)]
    assert main(["plan", str(panda_pkg), *pp, "--sequence", str(f), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["success"] and d["error_code"] == {"val": 1, "name": "SUCCESS"}
    (traj,) = d["planned_trajectories"]
    assert traj["group"] == "arm" and len(traj["points"]) > 20
    assert "planned a sequence of 3 items" in capsys.readouterr().out
    f.write_text(_text(panda_pm, (0.05, 0.05, 0.05)))
    assert main(["plan", str(panda_pkg), *pp, "--sequence", str(f)]) == 1
    assert "sequence-last-blend-radius-not-zero" in capsys.readouterr().out
    assert main(["plan", str(panda_pkg), *pp, "--sequence", str(f), "--goal", "ready"]) == 2
    assert main(["plan", str(panda_pkg), *pp]) == 2  # no --group, no goal, no --sequence


def test_mixed_planners_and_groups(panda_pm, panda_validity):
    """PTP, LIN and CIRC blended in one group; a hand item after them starts a second trajectory
    (a radius between groups is set to zero, as Pilz does)."""
    from scipy.spatial.transform import Rotation

    pm = panda_pm
    T0 = _start_tip(pm)
    p0 = T0[:3, 3]
    quat = Rotation.from_matrix(T0[:3, :3]).as_quat().tolist()
    # PTP to a joint goal (its tip: p1), LIN from p1, then CIRC from p2 through an interim point
    qa = pm.named_state("arm", "ready")
    g = pm.group("arm")
    qa[g.indices[0]] += 0.3
    from setup_assist.runtime.ik import TipJacobian

    p1 = TipJacobian(pm, "arm").pose_and_jacobian(qa[None])[0][0][:3, 3]
    R1 = TipJacobian(pm, "arm").pose_and_jacobian(qa[None])[0][0][:3, :3]
    q1 = Rotation.from_matrix(R1).as_quat().tolist()
    p2 = p1 + np.array([0.0, 0.0, -0.15])
    p3 = p2 + np.array([0.0, -0.15, 0.0])
    via = p2 + np.array([0.0, -0.075, -0.04])
    joints = ", ".join(f"{n}: {qa[i]}" for n, i in zip(g.variables, g.indices))
    text = f"""group: arm
start: ready
velocity_scaling: 0.1
acceleration_scaling: 0.1
items:
  - {{planner_id: PTP, goal: {{{joints}}}, blend_radius: 0.03}}
  - {{planner_id: LIN, pose: {[*p2.tolist(), *q1]}, blend_radius: 0.03}}
  - {{planner_id: CIRC, pose: {[*p3.tolist(), *q1]}, interim: {via.tolist()}, blend_radius: 0.02}}
  - {{planner_id: PTP, group: hand, goal: open}}
"""
    del p0, quat
    res = plan_sequence(pm, _seq(text), panda_validity)
    assert res.success, res.message
    assert [grp for grp, _ in res.trajectories] == ["arm", "hand"]
    assert res.facts["blend_radii"] == [0.03, 0.03, 0.0, 0.0]
    assert any("different groups" in n for n in res.notes)
    arm = res.trajectories[0][1]
    P = tcp_positions(pm, "arm", arm)
    # blended corners: the tip passes near, not through, p1 and p2 and ends at p3
    for c in (p1, p2):
        d = np.linalg.norm(P - c, axis=1).min()
        assert 1e-3 < d < 0.03
    assert np.linalg.norm(P[-1] - p3) < 1e-4
    jl = group_joint_limits(pm, "arm")
    assert_joint_limits(arm, jl.velocity, np.maximum(jl.acceleration, jl.deceleration))
