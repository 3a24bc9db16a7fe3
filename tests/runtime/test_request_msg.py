"""Request files: moveit_msgs/MotionPlanRequest YAML, checked field by field with paths and lines."""

from __future__ import annotations

import pytest

from setup_assist.errors import PlanningError
from setup_assist.runtime.request_msg import parse_request_text, to_plan_spec

GOOD = """\
group_name: arm
allowed_planning_time: 5.0
start_state:
  joint_state:
    name: [panda_joint1]
    position: [0.1]
goal_constraints:
  - joint_constraints:
      - {joint_name: panda_joint1, position: 0.5, tolerance_above: 0.01, tolerance_below: 0.01, weight: 1.0}
      - joint_name: panda_joint2
        position: 0.2
        tolerance_above: 0.01
        tolerance_below: 0.01
"""


def _err(text: str, pm=None) -> PlanningError:
    with pytest.raises(PlanningError) as e:
        rf = parse_request_text(text, "request.yaml")
        if pm is not None:
            to_plan_spec(pm, rf)
    return e.value


def test_wrong_type_names_the_field_and_line():
    e = _err(GOOD.replace("position: 0.2", "position: high"))
    assert str(e) == "request.yaml:11: goal_constraints[0].joint_constraints[1].position: expected a number, got a string ('high')"


def test_unknown_field_with_suggestion():
    e = _err(GOOD.replace("        tolerance_below: 0.01\n", "        tolerance_bellow: 0.01\n"))
    assert e.line == 13 and "goal_constraints[0].joint_constraints[1].tolerance_bellow: unknown field (did you mean 'tolerance_below'?)" in e.message
    e = _err(GOOD + "planner: RRT\n")
    assert e.line == 14 and e.message.startswith("planner: unknown field")


@pytest.mark.parametrize(
    ("old", "new", "field", "what"),
    [
        ("group_name: arm", "group_name: [arm]", "group_name", "expected a string"),
        ("position: [0.1]", "position: 0.1", "start_state.joint_state.position", "expected a list"),
        ("allowed_planning_time: 5.0", "allowed_planning_time: true", "allowed_planning_time", "expected a number, got a boolean"),
        ("allowed_planning_time: 5.0", "num_planning_attempts: 1.5", "num_planning_attempts", "expected an integer"),
    ],
)
def test_types(old, new, field, what):
    e = _err(GOOD.replace(old, new))
    assert e.message.startswith(f"{field}: {what}"), e.message


def test_a_move_group_goal_is_read_too_with_request_prefix():
    text = "request:\n" + "".join(f"  {ln}\n" for ln in GOOD.replace("position: 0.2", "position: x").splitlines())
    text += "planning_options: {plan_only: true}\n"
    e = _err(text)
    assert e.message.startswith("request.goal_constraints[0].joint_constraints[1].position: expected a number")
    assert e.line == 12


def test_spec_from_a_request(panda_pm):
    spec = to_plan_spec(panda_pm, parse_request_text(GOOD, "request.yaml"))
    r = spec.request
    assert r.group == "arm" and r.start == {"panda_joint1": 0.1} and r.goal == {"panda_joint1": 0.5, "panda_joint2": 0.2}
    assert spec.pipeline == "ompl" and spec.planner is None and spec.time == 5.0 and spec.attempts == 1
    # scaling factors left at 0 are 1.0 in MoveIt's time parameterization
    assert spec.velocity_scaling == 1.0 and any("max_velocity_scaling_factor 0" in n for n in spec.notes)
    assert not r.path_constraints


@pytest.mark.parametrize(
    ("old", "new", "line", "what"),
    [
        ("group_name: arm", "group_name: arms", 1, "group_name: unknown planning group 'arms'"),
        ("allowed_planning_time: 5.0", "allowed_planning_time: 0.0", 2, "allowed_planning_time: 0 (the message default"),
        ("name: [panda_joint1]", "name: [joint_x]", 5, "start_state.joint_state.name[0]: the robot has no joint 'joint_x'"),
        ("joint_name: panda_joint2", "joint_name: panda_finger_joint1", 10, 'goal_constraints[0].joint_constraints[1].joint_name: Joint "panda_finger_joint1" does not belong to group "arm"'),
        ("tolerance_above: 0.01, tolerance_below: 0.01", "tolerance_above: -0.01, tolerance_below: 0.01", 9, "goal_constraints[0].joint_constraints[0]: JointConstraint tolerance values must be positive"),
    ],
)
def test_what_move_group_refuses(panda_pm, old, new, line, what):
    e = _err(GOOD.replace(old, new), panda_pm)
    assert e.path == "request.yaml" and e.line == line and e.message.startswith(what), (e.line, e.message)


def test_pose_goal_from_position_and_orientation(panda_pm):
    import numpy as np

    text = GOOD.split("goal_constraints:")[0] + """goal_constraints:
  - position_constraints:
      - header: {frame_id: world}
        link_name: panda_hand
        target_point_offset: {x: 0.0, y: 0.0, z: 0.1}
        constraint_region:
          primitives: [{type: 2, dimensions: [0.001]}]
          primitive_poses: [{position: {x: 0.4, y: 0.1, z: 0.4}, orientation: {w: 1.0}}]
        weight: 1.0
    orientation_constraints:
      - header: {frame_id: world}
        link_name: panda_hand
        orientation: {x: 1.0, y: 0.0, z: 0.0, w: 0.0}
        absolute_x_axis_tolerance: 0.01
        absolute_y_axis_tolerance: 0.01
        absolute_z_axis_tolerance: 0.01
        weight: 1.0
"""
    spec = to_plan_spec(panda_pm, parse_request_text(text, "pose.yaml"))
    T = spec.request.goal_pose
    assert spec.request.ik_link == "panda_hand" and spec.request.goal is None
    # the hand points down, so the offset point 10 cm along its z is 10 cm below the hand origin
    assert np.allclose(T[:3, 3], [0.4, 0.1, 0.5]) and np.allclose(T[:3, 2], [0, 0, -1])
    e = _err(text.replace("    orientation_constraints:", "    orientation_constraintz:"), panda_pm)
    assert "orientation_constraintz: unknown field (did you mean 'orientation_constraints'?)" in e.message
    # a primitive pose written without an orientation is the message default (0, 0, 0, 0), which
    # MoveIt's tf2::fromMsg turns into the identity: the same goal, not an error
    bare = text.replace("primitive_poses: [{position: {x: 0.4, y: 0.1, z: 0.4}, orientation: {w: 1.0}}]",
                        "primitive_poses: [{position: {x: 0.4, y: 0.1, z: 0.4}}]")
    assert bare != text
    assert np.allclose(to_plan_spec(panda_pm, parse_request_text(bare, "pose.yaml")).request.goal_pose, T)


def test_plan_request_cli(panda_pkg, panda_erd, tmp_path, capsys):
    import json

    from setup_assist.cli import main

    req = tmp_path / "req.yaml"
    req.write_text(GOOD + "max_velocity_scaling_factor: 0.5\nmax_acceleration_scaling_factor: 0.5\n")
    out = tmp_path / "plan.json"
    base = ["plan", str(panda_pkg), "--package-path", str(panda_erd.share)]
    assert main([*base, "--request", str(req), "--seed", "2", "--json", str(out)]) == 0
    assert "start state: --request" in capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["success"] and d["group"] == "arm"
    assert d["points"][-1]["positions"][:2] == [0.5, 0.2]
    # the file gives the goal: goal flags are refused; without a file the flags are required
    assert main([*base, "--request", str(req), "--goal", "ready"]) == 2
    assert "--request gives the start, goal and planner: leave out --goal" in capsys.readouterr().err
    assert main([*base, "--goal", "ready"]) == 2
    assert "--group" in capsys.readouterr().err
    assert main([*base, "--group", "arm"]) == 2
    assert "one of the arguments --goal --goal-joints --goal-pose is required" in capsys.readouterr().err
    # a bad file: exit 1 with file:line: field
    req.write_text(GOOD.replace("position: 0.2", "position: high"))
    assert main([*base, "--request", str(req)]) == 1
    assert f"{req}:11: goal_constraints[0].joint_constraints[1].position: expected a number" in capsys.readouterr().err


def test_pilz_circ_request_reads_the_interim_point(panda_pm, panda_validity):
    import numpy as np
    from scipy.spatial.transform import Rotation

    from setup_assist.runtime import PlanOptions
    from setup_assist.runtime.ik import TipJacobian
    from setup_assist.runtime.request import plan_spec

    q0 = panda_pm.named_state("arm", "ready")
    tj = TipJacobian(panda_pm, "arm")
    T0 = tj.pose_and_jacobian(q0[None])[0][0]
    goal, via = T0[:3, 3] + [0.0, 0.2, -0.05], T0[:3, 3] + [0.0, 0.1, 0.03]
    qx, qy, qz, qw = Rotation.from_matrix(T0[:3, :3]).as_quat()

    def point(p):
        return f"{{position: {{x: {p[0]}, y: {p[1]}, z: {p[2]}}}, orientation: {{w: 1.0}}}}"

    text = f"""group_name: arm
pipeline_id: pilz_industrial_motion_planner
planner_id: CIRC
allowed_planning_time: 5.0
max_velocity_scaling_factor: 0.3
max_acceleration_scaling_factor: 0.3
start_state:
  joint_state: {{name: [{", ".join(f"panda_joint{i}" for i in range(1, 8))}], position: {[round(float(v), 6) for v in q0[panda_pm.group("arm").indices]]}}}
goal_constraints:
  - position_constraints:
      - header: {{frame_id: world}}
        link_name: {tj.tip}
        constraint_region: {{primitives: [{{type: 2, dimensions: [0.001]}}], primitive_poses: [{point(goal)}]}}
        weight: 1.0
    orientation_constraints:
      - header: {{frame_id: world}}
        link_name: {tj.tip}
        orientation: {{x: {qx}, y: {qy}, z: {qz}, w: {qw}}}
        absolute_x_axis_tolerance: 0.01
        absolute_y_axis_tolerance: 0.01
        absolute_z_axis_tolerance: 0.01
        weight: 1.0
path_constraints:
  name: interim
  position_constraints:
    - header: {{frame_id: world}}
      link_name: {tj.tip}
      constraint_region: {{primitives: [{{type: 2, dimensions: [0.001]}}], primitive_poses: [{point(via)}]}}
      weight: 1.0
"""
    spec = to_plan_spec(panda_pm, parse_request_text(text, "circ.yaml"))
    assert spec.pipeline == "pilz" and spec.request.aux_kind == "interim" and np.allclose(spec.request.aux_point, via)
    assert spec.request.path_constraints is None  # CIRC's point, not a constraint on the path
    res = plan_spec(panda_pm, spec, panda_validity, PlanOptions())
    assert res.success, res.message
    Q = np.repeat(q0[None], len(res.trajectory.positions), axis=0)
    Q[:, panda_pm.group("arm").indices] = res.trajectory.positions
    tips = tj.pose_and_jacobian(Q)[0][:, :3, 3]
    # every sample on the circle through the start, the interim point and the goal
    a, b = T0[:3, 3] - via, goal - via
    axb = np.cross(a, b)
    center = via + np.cross(a @ a * b - b @ b * a, axb) / (2 * axb @ axb)
    radius = np.linalg.norm(via - center)
    assert np.abs(np.linalg.norm(tips - center, axis=1) - radius).max() < 1e-3
    assert np.abs((tips - via) @ (axb / np.linalg.norm(axb))).max() < 1e-3
