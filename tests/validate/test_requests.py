"""validate --requests DIR: every request file planned as a dynamic check, failures with file, line and field."""

from __future__ import annotations

from setup_assist.cli import main
from setup_assist.runtime import PackageOptions
from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config

ARM = [f"panda_joint{i}" for i in range(1, 8)]
READY = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
EXTENDED = [0, 0.3, 0, -0.5, 0, 1.0, 0.785]


def _joint_request(goal, extra="", time=2.0) -> str:
    jc = "\n".join(f"      - {{joint_name: {j}, position: {v}, tolerance_above: 0.01, tolerance_below: 0.01, weight: 1.0}}" for j, v in zip(ARM, goal))
    return f"""group_name: arm
allowed_planning_time: {time}
start_state:
  joint_state: {{name: [{", ".join(ARM)}], position: {READY}}}
goal_constraints:
  - joint_constraints:
{jc}
{extra}"""


UPRIGHT = """path_constraints:
  orientation_constraints:
    - header: {frame_id: world}
      link_name: panda_hand
      orientation: {x: 1.0, y: 0.0, z: 0.0, w: 0.0}
      absolute_x_axis_tolerance: 0.1
      absolute_y_axis_tolerance: 0.1
      absolute_z_axis_tolerance: 3.1416
      weight: 1.0
"""

FAR_POSE = """group_name: arm
allowed_planning_time: 0.3
goal_constraints:
  - position_constraints:
      - header: {frame_id: world}
        link_name: panda_hand
        constraint_region:
          primitives: [{type: 2, dimensions: [0.001]}]
          primitive_poses: [{position: {x: 2.5, y: 0.0, z: 0.5}, orientation: {w: 1.0}}]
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


def test_requests_folder(handmade_panda, tmp_path):
    root, paths = handmade_panda
    d = tmp_path / "requests"
    (d / "more").mkdir(parents=True)
    (d / "ok.yaml").write_text(_joint_request(EXTENDED))
    (d / "typo.yaml").write_text(_joint_request(EXTENDED).replace("allowed_planning_time", "allowed_planing_time"))
    # the hand points forward at 'extended': the upright constraint cannot hold at the goal
    (d / "more" / "upright.yaml").write_text(_joint_request(EXTENDED, UPRIGHT))
    (d / "far.yml").write_text(FAR_POSE)
    (d / "chomp.yaml").write_text(_joint_request(EXTENDED, "pipeline_id: chomp\n"))
    r = validate_config(
        root,
        ValidateOptions(
            package=PackageOptions(package_paths=paths),
            dynamic_options=DynamicOptions(queries=0, time=1.0, groups=("hand",)),
            requests=str(d),
        ),
    )
    by = {}
    for f in r.findings:
        if f.code.startswith("request-"):
            by.setdefault(f.path.rsplit("/", 1)[-1], []).append(f)
    assert set(by) == {"ok.yaml", "typo.yaml", "upright.yaml", "far.yml", "chomp.yaml"}
    assert [f.code for f in by["ok.yaml"]] == ["request-planned"]
    (typo,) = by["typo.yaml"]
    assert typo.code == "request-invalid" and typo.severity == "error" and typo.line == 2
    assert typo.message == "allowed_planing_time: unknown field (did you mean 'allowed_planning_time'?)"
    (up,) = by["upright.yaml"]
    assert up.code == "request-failed" and up.severity == "error"
    assert up.message.startswith("group 'arm': path_constraints: goal state is invalid: orientation constraint path_constraints.orientation_constraints[0]")
    assert up.line == 14  # the path_constraints line
    (far,) = by["far.yml"]
    assert far.code == "request-failed" and far.message.startswith("group 'arm': goal_constraints[0]: no collision-free IK solution for the goal pose")
    (chomp,) = by["chomp.yaml"]
    assert chomp.code == "request-unsupported" and chomp.severity == "warning" and "pipeline_id: 'chomp'" in chomp.message
    assert r.exit_code() == 1


def test_requests_cli_usage(handmade_panda, tmp_path, capsys):
    root, paths = handmade_panda
    assert main(["validate", str(root), "--package-path", str(paths[0]), "--requests", str(tmp_path / "none")]) == 2
    assert "not a directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["validate", str(root), "--package-path", str(paths[0]), "--requests", str(tmp_path / "empty"), "--no-dynamic"]) == 2
