"""Spec files: structure checks (with file/line and the valid choices) and checks against the robot."""

from __future__ import annotations

from pathlib import Path

import pytest

from setup_assist.emit import build_semantics, load_spec, parse_spec
from setup_assist.emit.spec import OMPL_PLANNERS
from setup_assist.errors import SpecError

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "demo_arm_spec.yaml"


def test_example_spec_loads_with_every_section():
    s = load_spec(EXAMPLE)
    assert s.package_name == "demo_arm_moveit_config" and s.author_email == "jane.doe@example.com"
    assert s.ros_distro == "jazzy" and s.infer is True
    assert [g.name for g in s.groups] == ["arm", "gripper", "arm_with_gripper"]
    assert s.groups[0].chain == ("base_link", "tool0")
    assert {p.name for p in s.named_poses} == {"ready", "open", "closed"}
    assert s.initial_pose == "ready" and s.passive_joints == ()
    assert s.kinematics[0].timeout == 0.05 and s.kinematics[0].attempts == 3
    assert [c.name for c in s.controllers] == ["arm_controller", "gripper_controller"]
    assert dict(s.trajectory_execution)["execution_duration_monitoring"] is True
    assert s.planner_groups[0].default_planner == "RRTstar"
    assert dict(s.max_acceleration)["joint_1"] == 4.0 and s.default_max_acceleration == 2.0
    assert s.sensors[0].name == "wrist_camera" and dict(s.sensors[0].params)["max_range"] == 2.0
    assert len(s.sha256) == 64


def test_empty_spec_is_valid():
    s = parse_spec("")
    assert s.groups == () and s.infer is True and s.virtual_joints is None


@pytest.mark.parametrize(
    ("text", "line", "fragments"),
    [
        ("grups: {}\n", 1, ["unknown key 'grups'", "did you mean 'groups'", "valid: version, package"]),
        (
            "groups:\n  arm:\n    chian: {base: a, tip: b}\n",
            3,
            ["groups.arm", "unknown key 'chian'", "chain, joints, links, subgroups"],
        ),
        ("groups:\n  arm: {}\n", 2, ["groups.arm is empty"]),
        ("ros_distro: iron\n", 1, ["unknown value 'iron'", "humble, jazzy"]),
        ("planning:\n  default_planner: RRTConect\n", 2, ["did you mean 'RRTConnect'"]),
        ("joint_limits:\n  velocity_scaling: 1.5\n", 2, ["(0, 1]"]),
        ("joint_limits:\n  max_acceleration: {j1: -1}\n", 2, ["must be > 0"]),
        ("controllers:\n  c: {type: FollowJointTrajectory}\n", 2, ["exactly one of 'group' or 'joints'"]),
        ("controllers:\n  c: {type: Trajectory, group: arm}\n", 2, ["FollowJointTrajectory, GripperCommand"]),
        ("sensors:\n  - name: cam\n    type: lidar\n", 3, ["point_cloud, depth_image"]),
        (
            "sensors:\n  - name: cam\n    type: point_cloud\n    topic: /x\n",
            4,
            ["unknown key 'topic'", "point_cloud_topic"],
        ),
        ("package:\n  name: My-Robot\n", 2, ["not a valid ROS package name"]),
        ("named_poses:\n  up: {joints: {j: 1}}\n", 2, ["needs 'group'"]),
        ("version: 2\n", 1, ["unsupported spec version"]),
        ("groups: [\n", None, ["invalid YAML"]),
        ("infer: maybe\n", 1, ["true or false"]),
        ("kinematics:\n  arm: {attempts: 0}\n", 2, ["integer >= 1"]),
    ],
)
def test_structure_errors_name_the_line_and_the_valid_choices(tmp_path, text, line, fragments):
    p = tmp_path / "spec.yaml"
    p.write_text(text)
    with pytest.raises(SpecError) as ei:
        load_spec(p)
    e = ei.value
    assert e.path == str(p)
    if line is not None:
        assert e.line == line, str(e)
    for f in fragments:
        assert f in e.message, e.message
    assert str(e).startswith(f"{p}:")


def test_unreadable_spec(tmp_path):
    with pytest.raises(SpecError, match="spec file does not exist") as ei:
        load_spec(tmp_path / "missing.yaml")
    assert ei.value.exit_code == 2  # an unreadable input, like a missing URDF


def test_all_planners_known():
    assert "RRTConnect" in OMPL_PLANNERS and len(OMPL_PLANNERS) == 24


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("groups:\n  g: {joints: [joint_7]}\n", ["unknown joint 'joint_7'", "valid: joint_1"]),
        ("groups:\n  g: {chain: {base: base_link, tip: tool1}}\n", ["unknown link 'tool1'", "did you mean 'tool0'"]),
        ("groups:\n  g: {chain: {base: tool0, tip: base_link}}\n", ["not below base"]),
        ("groups:\n  g: {subgroups: [arms]}\n", ["unknown subgroup 'arms'", "did you mean 'arm'"]),
        ("named_poses:\n  up: {group: arms, joints: {}}\n", ["unknown group 'arms'"]),
        (
            "named_poses:\n  up: {group: arm, joints: {finger_left_joint: 0.01}}\n",
            ["joint 'finger_left_joint' is not in group 'arm'", "valid: joint_1"],
        ),
        ("named_poses:\n  up: {group: gripper, joints: {finger_right_joint: 0.01}}\n", ["mimics 'finger_left_joint'"]),
        (
            "end_effectors:\n  e: {parent_link: gripper_base, group: gripper}\n",
            ["part of the end effector's own group"],
        ),
        ("end_effectors:\n  e: {parent_link: tool0, group: gripper, parent_group: nope}\n", ["unknown group 'nope'"]),
        ("virtual_joints:\n  v: {child_link: tool0}\n", ["must be the URDF root link 'base_link'"]),
        ("virtual_joints:\n  v: {parent_frame: tool0, child_link: base_link}\n", ["is a link of the robot"]),
        ("passive_joints: [tool0_joint]\n", ["only moving joints can be passive"]),
    ],
)
def test_names_are_checked_against_the_robot(demo_model, text, fragments):
    spec = parse_spec(text, path="spec.yaml")
    with pytest.raises(SpecError) as ei:
        build_semantics(demo_model, spec)
    msg = ei.value.message
    for f in fragments:
        assert f in msg, msg
    assert ei.value.path == "spec.yaml"


def test_pose_out_of_bounds_is_a_clear_error(demo_model):
    spec = parse_spec("named_poses:\n  up:\n    group: arm\n    joints: {joint_3: 2.0}\n", path="s.yaml")
    with pytest.raises(SpecError) as ei:
        build_semantics(demo_model, spec)
    e = ei.value
    assert "joint_3 = 2 is outside the joint limits [-3.05433, 1.44862]" in e.message
    assert e.line == 2


def test_continuous_joint_takes_any_value(demo_model):
    spec = parse_spec("named_poses:\n  spun: {group: arm, joints: {joint_6: 7.0}}\n")
    sem = build_semantics(demo_model, spec)
    (spun,) = [s for s in sem.srdf.group_states if s.name == "spun"]
    assert spun.as_dict()["joint_6"] == 7.0


def test_spec_replaces_and_adds(demo_model):
    spec = load_spec(EXAMPLE)
    sem = build_semantics(demo_model, spec)
    assert list(sem.groups) == ["arm", "gripper", "arm_with_gripper"]
    assert sem.groups["gripper"].links == ("finger_left_link", "finger_right_link")  # replaced: joints, not links
    assert sem.groups["arm_with_gripper"].variables == (
        "joint_1",
        "joint_2",
        "joint_3",
        "joint_4",
        "joint_5",
        "joint_6",
        "finger_left_joint",
    )
    states = {(s.group, s.name): s.as_dict() for s in sem.srdf.group_states}
    assert states[("arm", "ready")] == {
        "joint_1": 0.0,
        "joint_2": -0.5,
        "joint_3": 1.0,
        "joint_4": 0.0,
        "joint_5": -0.5,
        "joint_6": 0.0,
    }
    assert ("arm", "home") in states and states[("gripper", "open")] == {"finger_left_joint": 0.04}


def test_infer_false_uses_only_the_spec(demo_model):
    spec = parse_spec("infer: false\ngroups:\n  wrist: {joints: [joint_4, joint_5, joint_6]}\n")
    sem = build_semantics(demo_model, spec)
    assert list(sem.groups) == ["wrist"]
    assert sem.srdf.virtual_joints == () and sem.srdf.end_effectors == ()
    assert sem.groups["wrist"].is_chain  # a serial run of joints is a chain for the IK solver


def test_spec_md_full_example_is_the_example_file():
    import re

    import yaml

    doc = (EXAMPLE.parents[1] / "spec.md").read_text()
    block = re.search(r"## Full example.*?```yaml\n(.*?)```", doc, re.S).group(1)
    assert yaml.safe_load(block) == yaml.safe_load(EXAMPLE.read_text())
    # every top-level key of the format is documented
    from setup_assist.emit.spec import _TOP_KEYS

    for key in _TOP_KEYS:
        assert f"### `{key}`" in doc, key
