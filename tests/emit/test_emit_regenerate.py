"""Regeneration: idempotent, edits survive (FILE.new), hand-added SRDF content and User ACM entries
survive, the ACM is reused only when the robot and the ACM options are unchanged."""

from __future__ import annotations

import json

import pytest
from emit_helpers import generate, read_tree

from setup_assist.emit import MANIFEST_NAME, load_spec, parse_spec
from setup_assist.errors import SrdfError
from setup_assist.fileio import sha256_file
from setup_assist.model import LoadOptions, load_robot
from setup_assist.srdf import parse_srdf

SRDF = "config/demo_arm.srdf"


def test_same_inputs_byte_identical(tmp_path, demo_model, demo_pkg):
    src, _ = demo_pkg
    a = tmp_path / "a"
    generate(demo_model, a, jobs=2)  # another process count: same bytes
    ta, tsrc = read_tree(a), read_tree(src)
    ta.pop(MANIFEST_NAME), tsrc.pop(MANIFEST_NAME)
    assert ta == tsrc
    before = read_tree(a)
    mtimes = {p: (a / p).stat().st_mtime_ns for p in before}
    res = generate(demo_model, a, timestamp=None)  # in place, timestamp from the manifest
    assert read_tree(a) == before  # byte-identical, manifest included
    assert {p: (a / p).stat().st_mtime_ns for p in before} == mtimes  # nothing rewritten
    assert res.acm.source == "reused"
    assert set(res.write.by_action("unchanged")) == set(res.files)


def test_timestamp_from_clock_then_kept(tmp_path, demo_model, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1234567890")
    r1 = generate(demo_model, tmp_path / "p", timestamp=None, samples=200)
    assert "generated_timestamp: 1234567890" in r1.files[".setup_assistant"]
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    r2 = generate(demo_model, tmp_path / "p", timestamp=None, samples=200)  # unchanged inputs: from the manifest
    assert r2.files[".setup_assistant"] == r1.files[".setup_assistant"]
    r3 = generate(demo_model, tmp_path / "p", timestamp=None, samples=200, ros_distro="humble")  # changed: the clock
    assert "generated_timestamp: 1234567890" not in r3.files[".setup_assistant"]


def test_edited_file_survives_and_new_version_is_beside_it(demo_copy, demo_model):
    kin = demo_copy / "config/kinematics.yaml"
    edited = kin.read_text().replace("kinematics_solver_timeout: 0.005", "kinematics_solver_timeout: 0.05")
    kin.write_text(edited)
    res = generate(
        demo_model, demo_copy, spec=parse_spec("planning:\n  default_planner: RRTstar\n")
    )  # a real change too
    assert kin.read_text() == edited  # the user's edit is kept
    new = demo_copy / "config/kinematics.yaml.new"
    assert new.read_text() == res.files["config/kinematics.yaml"]
    assert [(a.path, a.action, a.new_path) for a in res.write.actions if a.action == "kept"] == [
        ("config/kinematics.yaml", "kept", "config/kinematics.yaml.new")
    ]
    assert "config/ompl_planning.yaml" in res.write.by_action("updated")  # unedited files follow the spec
    # the edit persists over further runs; FILE.new stays in sync
    res2 = generate(demo_model, demo_copy, spec=parse_spec("planning:\n  default_planner: RRTstar\n"))
    assert kin.read_text() == edited and res2.write.by_action("kept") == ("config/kinematics.yaml",)
    # --force overwrites it, and the stale FILE.new goes away
    res3 = generate(demo_model, demo_copy, force=True, spec=parse_spec("planning:\n  default_planner: RRTstar\n"))
    assert kin.read_text() == res3.files["config/kinematics.yaml"] and not new.exists()
    assert res3.write.by_action("overwritten") == ("config/kinematics.yaml",)
    man = json.loads((demo_copy / MANIFEST_NAME).read_text())
    assert man["files"]["config/kinematics.yaml"] == sha256_file(kin) and man["pending_new"] == {}


def test_edited_moveit_cpp_survives_a_spec_change(demo_copy, demo_model):
    cpp = demo_copy / "config/moveit_cpp.yaml"
    edited = cpp.read_text().replace("wait_for_initial_state_timeout: 10.0", "wait_for_initial_state_timeout: 30.0")
    assert edited != cpp.read_text()
    cpp.write_text(edited)
    res = generate(demo_model, demo_copy, spec=parse_spec("planning:\n  default_planner: RRTstar\n"))
    assert cpp.read_text() == edited and "config/moveit_cpp.yaml" in res.write.by_action("kept")
    new = (demo_copy / "config/moveit_cpp.yaml.new").read_text()
    assert "planner_id: RRTstar" in new and "wait_for_initial_state_timeout: 10.0" in new  # the new default, beside it


def test_user_acm_entries_and_hand_added_group_survive(demo_copy, demo_model, demo_xacro):
    srdf = demo_copy / SRDF
    text = srdf.read_text()
    text = text.replace(
        "    <!--GROUP STATES",
        '    <group name="wrist">\n        <joint name="joint_4"/>\n        <joint name="joint_5"/>\n        <joint name="joint_6"/>\n'
        "    </group>\n    <!--GROUP STATES",
    )
    text = text.replace(
        "    <!--END EFFECTOR",
        '    <group_state name="tucked" group="wrist">\n        <joint name="joint_4" value="0.5"/>\n'
        '        <joint name="joint_5" value="0"/>\n        <joint name="joint_6" value="0"/>\n    </group_state>\n'
        "    <!--END EFFECTOR",
    )
    # a User entry on a pair the sampler leaves enabled, and one overriding a computed reason
    text = text.replace(
        "</robot>", '    <disable_collisions link1="upper_arm_link" link2="wrist_1_link" reason="User"/>\n</robot>'
    )
    assert 'link1="base_link" link2="forearm_link" reason="Never"' in text
    text = text.replace(
        'link1="base_link" link2="forearm_link" reason="Never"', 'link1="base_link" link2="forearm_link" reason="User"'
    )
    srdf.write_text(text)

    # 1. unchanged robot: the ACM is reused as edited
    res = generate(demo_model, demo_copy)
    assert res.acm.source == "reused"
    check_kept(parse_srdf(srdf))
    assert "hand-added group 'wrist'" in res.semantics.kept and "hand-added pose 'wrist/tucked'" in res.semantics.kept
    assert res.semantics.groups["wrist"].variables == ("joint_4", "joint_5", "joint_6")  # kinematics etc. include it
    # 2. a changed robot (other xacro args -> other URDF): the ACM is re-sampled, User entries and the group kept
    model2 = load_robot(demo_xacro, LoadOptions(xacro_args={"with_gripper": "true"}))
    res2 = generate(model2, demo_copy, samples=1000)
    assert res2.acm.source == "computed" and res2.acm.kept_user == 2
    check_kept(parse_srdf(srdf))
    # 3. and again with the same: reused, byte-identical
    before = read_tree(demo_copy)
    res3 = generate(model2, demo_copy, samples=1000)
    assert res3.acm.source == "reused" and read_tree(demo_copy) == before


def check_kept(s):
    pairs = {d.key: d.reason for d in s.disabled}
    assert pairs[("upper_arm_link", "wrist_1_link")] == "User"
    assert pairs[("base_link", "forearm_link")] == "User"
    assert [g.name for g in s.groups] == ["arm", "gripper", "wrist"]
    assert ("tucked", "wrist") in {(x.name, x.group) for x in s.group_states}
    assert ("home", "arm") in {(x.name, x.group) for x in s.group_states}


def test_acm_recomputed_when_options_change(demo_copy, demo_model):
    res = generate(demo_model, demo_copy, seed=7)
    assert res.acm.source == "computed"
    res = generate(demo_model, demo_copy, seed=7)
    assert res.acm.source == "reused"
    res = generate(demo_model, demo_copy, seed=7, geometry="mesh")
    assert res.acm.source == "computed"


def test_user_changed_generated_element_kept_unless_force(demo_copy, demo_model):
    srdf = demo_copy / SRDF
    srdf.write_text(srdf.read_text().replace('tip_link="tool0"', 'tip_link="wrist_3_link"'))
    res = generate(demo_model, demo_copy)
    assert parse_srdf(srdf).group("arm").chains == (("base_link", "wrist_3_link"),)
    assert any(k.startswith("user-changed group 'arm'") for k in res.semantics.kept)
    res = generate(demo_model, demo_copy, force=True)
    assert parse_srdf(srdf).group("arm").chains == (("base_link", "tool0"),)


def test_spec_change_updates_unedited_files_and_removes_dropped_ones(demo_copy, demo_model):
    from emit_helpers import REPO

    spec = load_spec(REPO / "docs/examples/demo_arm_spec.yaml")
    res = generate(demo_model, demo_copy, spec=spec)
    assert (demo_copy / "config/sensors_3d.yaml").is_file() and "config/sensors_3d.yaml" in res.write.by_action(
        "created"
    )
    assert parse_srdf(demo_copy / SRDF).group("gripper").joints == ("finger_left_joint", "finger_right_joint")
    res = generate(demo_model, demo_copy)  # back to no spec: the sensor file is no longer generated
    assert not (demo_copy / "config/sensors_3d.yaml").exists() and res.write.by_action("removed") == (
        "config/sensors_3d.yaml",
    )
    s = parse_srdf(demo_copy / SRDF)
    assert "arm_with_gripper" not in {g.name for g in s.groups}  # spec-made, not hand-added: dropped with the spec
    assert s.group("gripper").links == ("gripper_base", "finger_left_link", "finger_right_link", "tcp")


def test_foreign_files_are_not_overwritten(tmp_path, demo_model):
    pkg = tmp_path / "pkg"
    (pkg / "config").mkdir(parents=True)
    (pkg / "config/joint_limits.yaml").write_text("# mine\njoint_limits: {}\n")
    res = generate(demo_model, pkg, samples=200)
    assert (pkg / "config/joint_limits.yaml").read_text() == "# mine\njoint_limits: {}\n"
    assert (pkg / "config/joint_limits.yaml.new").is_file() and res.write.by_action("kept") == (
        "config/joint_limits.yaml",
    )


def test_unreadable_old_srdf(demo_copy, demo_model):
    (demo_copy / SRDF).write_text("<robot name='demo_arm'><group>")
    with pytest.raises(SrdfError, match="fix it, delete it, or pass --force"):
        generate(demo_model, demo_copy)
    res = generate(demo_model, demo_copy, force=True)
    assert res.acm.source == "computed" and parse_srdf(demo_copy / SRDF).groups


def test_output_path_is_a_file(tmp_path, demo_model):
    from setup_assist.errors import UsageError

    f = tmp_path / "x"
    f.write_text("")
    with pytest.raises(UsageError, match="not a directory"):
        generate(demo_model, f)
