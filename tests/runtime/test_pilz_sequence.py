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


# ---------------------------------------------------------------------------------------------
# MoveIt's own item form: {req: moveit_msgs/MotionPlanRequest, blend_radius}


def _req_text(pm, radii, corners=CORNERS, scaling=0.1, pipeline="pilz_industrial_motion_planner", wrap=False):
    """The sequence of :func:`_text` as MotionSequenceRequest items (pose goals as position and
    orientation constraints on the group's tip, start state as joint values)."""
    from scipy.spatial.transform import Rotation

    from setup_assist.runtime.ik import TipJacobian

    tj = TipJacobian(pm, "arm")
    T0 = tj.pose_and_jacobian(pm.named_state("arm", "ready")[None])[0][0]
    qx, qy, qz, qw = Rotation.from_matrix(T0[:3, :3]).as_quat().tolist()
    q0 = pm.named_state("arm", "ready")
    g = pm.group("arm")
    names, pos = list(g.variables), [float(q0[i]) for i in g.indices]
    frame = pm.model.root_link
    lines = ["items:"]
    for k, (d, r) in enumerate(zip(corners, radii)):
        x, y, z = (T0[:3, 3] + np.array(d)).tolist()
        start = f"\n      start_state: {{joint_state: {{name: {names}, position: {pos}}}}}" if k == 0 else ""
        lines.append(
            f"""  - blend_radius: {r}
    req:
      group_name: arm
      pipeline_id: {pipeline}
      planner_id: LIN
      max_velocity_scaling_factor: {scaling}
      max_acceleration_scaling_factor: {scaling}{start}
      goal_constraints:
        - position_constraints:
            - link_name: {tj.tip}
              header: {{frame_id: {frame}}}
              constraint_region:
                primitives: [{{type: 2, dimensions: [0.001]}}]
                primitive_poses:
                  - position: {{x: {x}, y: {y}, z: {z}}}
                    orientation: {{w: 1.0}}
          orientation_constraints:
            - link_name: {tj.tip}
              header: {{frame_id: {frame}}}
              orientation: {{x: {qx}, y: {qy}, z: {qz}, w: {qw}}}"""
        )
    text = "\n".join(lines) + "\n"
    if wrap:  # a MoveGroupSequence action goal
        text = "request:\n" + "".join(f"  {ln}\n" for ln in text.splitlines()) + "planning_options: {plan_only: true}\n"
    return text


def _json(res):
    d = res.to_dict()
    d.pop("planning_time_s")
    return json.dumps(d, sort_keys=True)


@pytest.mark.parametrize("wrap", [False, True])
def test_req_form_same_trajectory_as_short_form(panda_pm, panda_validity, wrap):
    pm = panda_pm
    radii = (0.05, 0.05, 0.0)
    short = plan_sequence(pm, _seq(_text(pm, radii)), panda_validity)
    full = plan_sequence(pm, _seq(_req_text(pm, radii, wrap=wrap)), panda_validity)
    assert short.success and full.success, (short.message, full.message)
    assert _json(full) == _json(short)


def test_req_form_start_state_only_on_the_first_item(panda_pm):
    text = _req_text(panda_pm, (0, 0, 0))
    first = text.index("      start_state:")
    start_line = text[first : text.index("\n", first) + 1]
    i2 = text.index("  - blend_radius", text.index("  - blend_radius", first) + 1)  # the third item
    text = text[:i2] + text[i2:].replace("      planner_id: LIN\n", "      planner_id: LIN\n" + start_line, 1)
    res = plan_sequence(panda_pm, _seq(text))
    assert res.status == "sequence-start-state-set" and res.item == 2 and res.error_code == "INVALID_ROBOT_STATE"


def test_req_form_errors(panda_pm):
    from setup_assist.errors import PlanningError, UsageError

    text = _req_text(panda_pm, (0, 0, 0))
    # a wrong type deep in the second item's req: the field's path and line
    lines = text.splitlines()
    ln = [i for i, s in enumerate(lines) if "position: {x:" in s][1]
    lines[ln] = lines[ln].replace("{x: ", "{x: far, q: ", 1).replace("q: ", "", 1)
    with pytest.raises(UsageError) as e:
        _seq("\n".join(lines) + "\n")
    assert e.value.path == "seq.yaml" and e.value.line == ln + 1
    assert e.value.message.startswith(
        "items[1].req.goal_constraints[0].position_constraints[0].constraint_region.primitive_poses[0].position.x: "
        "expected a number"
    ), e.value.message
    # an unknown field, with the message's own name
    bad = text.replace("      planner_id: LIN\n", "      planer_id: LIN\n", 1)
    with pytest.raises(UsageError, match=r"items\[0\]\.req\.planer_id: unknown field \(did you mean 'planner_id'\?\)"):
        _seq(bad)
    # another pipeline
    with pytest.raises(UsageError, match=r"items\[0\]\.req\.pipeline_id: 'ompl': a sequence is planned by Pilz only") as e:
        _seq(_req_text(panda_pm, (0, 0, 0), pipeline="ompl"))
    assert e.value.line == 5
    # a scaling factor left out (0, the message default): Pilz refuses it
    with pytest.raises(UsageError, match=r"max_velocity_scaling_factor: 0 \(the message default.*\[0.0001, 1\]"):
        _seq(text.replace("      max_velocity_scaling_factor: 0.1\n", "", 1))
    # a joint of another group in a joint goal: found once the model is known, with its line
    jt = "items:\n  - req:\n      group_name: arm\n      planner_id: PTP\n      max_velocity_scaling_factor: 0.1\n" \
        "      max_acceleration_scaling_factor: 0.1\n      goal_constraints:\n" \
        "        - joint_constraints: [{joint_name: panda_finger_joint1, position: 0.01}]\n"  # fmt: skip
    with pytest.raises(PlanningError, match=r"items\[0\]\.req\.goal_constraints\[0\]\.joint_constraints\[0\]\.joint_name") as e:
        plan_sequence(panda_pm, _seq(jt))
    assert e.value.path == "seq.yaml" and e.value.line == 8
    # a goal wrapper whose items are in the short form
    with pytest.raises(UsageError, match=r"request\.items\[0\]: an item of a MoveGroupSequence goal is \{req"):
        _seq("request:\n  items:\n    - {planner_id: PTP, group: arm, goal: ready}\n")


def test_req_form_circ_and_joint_goal(panda_pm, panda_validity):
    """A PTP joint goal and a CIRC through an 'interim' path constraint, as in the short form."""
    from scipy.spatial.transform import Rotation

    from setup_assist.runtime.ik import TipJacobian

    pm = panda_pm
    tj = TipJacobian(pm, "arm")
    qa = pm.named_state("arm", "ready")
    g = pm.group("arm")
    qa[g.indices[0]] += 0.3
    T1 = tj.pose_and_jacobian(qa[None])[0][0]
    q1 = Rotation.from_matrix(T1[:3, :3]).as_quat().tolist()
    p1 = T1[:3, 3]
    p2 = p1 + np.array([0.0, -0.15, 0.0])
    via = p1 + np.array([0.0, -0.075, -0.04])
    joints = ", ".join(f"{n}: {qa[i]}" for n, i in zip(g.variables, g.indices))
    short = f"""group: arm
start: ready
velocity_scaling: 0.1
acceleration_scaling: 0.1
items:
  - {{planner_id: PTP, goal: {{{joints}}}, blend_radius: 0.0}}
  - {{planner_id: CIRC, pose: {[*p2.tolist(), *q1]}, interim: {via.tolist()}}}
"""
    jc = ", ".join(f"{{joint_name: {n}, position: {qa[i]}}}" for n, i in zip(g.variables, g.indices))
    pt = lambda p: f"{{x: {p[0]}, y: {p[1]}, z: {p[2]}}}"  # noqa: E731
    scal = "max_velocity_scaling_factor: 0.1, max_acceleration_scaling_factor: 0.1"
    r0 = pm.named_state("arm", "ready")
    start = f"{{joint_state: {{name: {list(g.variables)}, position: {[float(r0[i]) for i in g.indices]}}}}}"
    full = f"""items:
  - req: {{group_name: arm, planner_id: PTP, {scal}, start_state: {start}, goal_constraints: [{{joint_constraints: [{jc}]}}]}}
  - req:
      group_name: arm
      planner_id: CIRC
      {scal.replace(", ", chr(10) + "      ")}
      goal_constraints:
        - position_constraints: [{{link_name: {tj.tip}, header: {{frame_id: {pm.model.root_link}}}, constraint_region: {{primitives: [{{type: 2, dimensions: [0.001]}}], primitive_poses: [{{position: {pt(p2)}, orientation: {{w: 1.0}}}}]}}}}]
          orientation_constraints: [{{link_name: {tj.tip}, header: {{frame_id: {pm.model.root_link}}}, orientation: {{x: {q1[0]}, y: {q1[1]}, z: {q1[2]}, w: {q1[3]}}}}}]
      path_constraints:
        name: interim
        position_constraints: [{{constraint_region: {{primitive_poses: [{{position: {pt(via)}}}]}}}}]
"""
    a = plan_sequence(pm, _seq(short), panda_validity)
    b = plan_sequence(pm, _seq(full), panda_validity)
    assert a.success and b.success, (a.message, b.message)
    assert [f["planner"] for f in b.items] == ["PTP", "CIRC"]
    ta, tb = a.trajectories[0][1], b.trajectories[0][1]
    assert np.allclose(ta.positions, tb.positions, atol=1e-9) and np.allclose(ta.time_from_start, tb.time_from_start)
    # CIRC without its interim/center constraint: Pilz's message, with the line
    with pytest.raises(Exception, match=r"items\[1\]\.req\.path_constraints\.name.*interim.*center"):
        plan_sequence(pm, _seq(full.replace("name: interim", "name: via")), panda_validity)


def test_cli_req_form(panda_pkg, panda_erd, panda_pm, tmp_path, capsys):
    from setup_assist.cli import main

    f = tmp_path / "seq.yaml"
    f.write_text(_req_text(panda_pm, (0.05, 0.05, 0.0), wrap=True))
    out = tmp_path / "out.json"
    pp = [a for p in panda_erd.package_paths for a in ("--package-path", p)]
    assert main(["plan", str(panda_pkg), *pp, "--sequence", str(f), "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["success"] and [it["planner"] for it in d["items"]] == ["LIN"] * 3
    assert "planned a sequence of 3 items" in capsys.readouterr().out
    f.write_text(_req_text(panda_pm, (0, 0, 0), pipeline="ompl"))
    assert main(["plan", str(panda_pkg), *pp, "--sequence", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:5: items[0].req.pipeline_id: 'ompl'" in err and "Traceback" not in err
