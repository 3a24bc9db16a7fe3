"""Group inference and MoveIt's group-membership rules."""

from __future__ import annotations

import pytest

from setup_assist.emit.groups import GroupDef, GroupResolutionError, group_members, infer_arms, tree_order
from setup_assist.model import LoadOptions, load_robot


def test_demo_arm_arm_and_gripper(demo_model):
    inf = infer_arms(demo_model)
    assert len(inf.arms) == 1 and inf.names == (("arm", "gripper"),)
    arm = inf.arms[0]
    assert (arm.base, arm.tip) == ("base_link", "tool0")
    assert arm.joints == ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")
    # the gripper hangs from tool0: its base, both fingers (one of them mimic) and the tcp frame
    assert arm.gripper.links == ("gripper_base", "finger_left_link", "finger_right_link", "tcp")
    assert arm.gripper.joints == ("finger_left_joint", "finger_right_joint")
    assert inf.combined is None and inf.ungrouped == ()


def test_demo_arm_without_gripper_ends_at_tool0(demo_xacro):
    m = load_robot(demo_xacro, LoadOptions(xacro_args={"with_gripper": "false"}, load_meshes=False))
    inf = infer_arms(m)
    assert [(a.base, a.tip, a.gripper) for a in inf.arms] == [("base_link", "tool0", None)]


def test_prefixed_single_arm_is_still_called_arm(demo_xacro):
    m = load_robot(demo_xacro, LoadOptions(xacro_args={"prefix": "left_"}, load_meshes=False))
    inf = infer_arms(m)
    assert inf.names == (("arm", "gripper"),)
    assert (inf.arms[0].base, inf.arms[0].tip) == ("left_base_link", "left_tool0")


@pytest.mark.erd
def test_panda_ur5_xarm7(erd_model):
    panda = infer_arms(erd_model("panda"))
    a = panda.arms[0]
    assert (a.base, a.tip) == ("panda_link0", "panda_link8")  # as in moveit_resources' panda config
    assert len(a.joints) == 7
    assert a.gripper.joints == ("panda_finger_joint1", "panda_finger_joint2")
    assert "panda_hand" in a.gripper.links
    ur5 = infer_arms(erd_model("ur5")).arms
    # wrist_3_link forks into ee_link and tool0 (both fixed): the tool0 frame is preferred
    assert [(x.base, x.tip, len(x.joints), x.gripper) for x in ur5] == [("base_link", "tool0", 6, None)]
    xarm = infer_arms(erd_model("xarm7")).arms
    assert [(x.base, x.tip, len(x.joints)) for x in xarm] == [("link_base", "link_eef", 7)]


def test_dual_arm_gets_a_group_per_arm_and_a_combined_one(dual_arm_model):
    inf = infer_arms(dual_arm_model)
    assert inf.names == (("left_arm", "left_gripper"), ("right_arm", "right_gripper"))
    assert [(a.base, a.tip) for a in inf.arms] == [("left_base_link", "left_tool0"), ("right_base_link", "right_tool0")]
    assert inf.combined == "both_arms"
    assert all(a.gripper and len(a.gripper.joints) == 2 for a in inf.arms)


@pytest.mark.erd
def test_mobile_manipulator_side_branches_stay_out(erd_model):
    inf = infer_arms(erd_model("tiago"))
    assert len(inf.arms) == 1
    # wheels and the head are not part of the arm, and are reported
    assert {"wheel_left_joint", "wheel_right_joint", "head_1_joint", "head_2_joint"} <= set(inf.ungrouped)
    assert "torso_lift_joint" in inf.arms[0].joints  # the lift sits below the arm, serially


def test_group_members_follow_moveit_rules(demo_model):
    groups = {
        "arm": GroupDef("arm", chains=(("base_link", "tool0"),)),
        "wrist": GroupDef("wrist", joints=("joint_4", "joint_5", "joint_6")),
        "hand": GroupDef("hand", links=("gripper_base", "finger_left_link")),
        "both": GroupDef("both", subgroups=("wrist", "hand")),
    }
    joints, links = group_members(demo_model, groups, "arm")
    # chain: joints from the tip up to (not including) the base's parent joint, in tree order
    assert joints == ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6", "tool0_joint")
    assert links[0] == "base_link" and links[-1] == "tool0" and "camera_link" not in links
    joints, links = group_members(demo_model, groups, "hand")  # a link brings its parent joint
    assert joints == ("gripper_mount_joint", "finger_left_joint")
    joints, _ = group_members(demo_model, groups, "both")
    assert joints == ("joint_4", "joint_5", "joint_6", "gripper_mount_joint", "finger_left_joint")
    order = tree_order(demo_model)
    assert list(joints) == sorted(joints, key=order.index)


def test_group_members_errors(demo_model):
    with pytest.raises(GroupResolutionError, match="not below"):
        group_members(demo_model, {"g": GroupDef("g", chains=(("tool0", "base_link"),))}, "g")
    with pytest.raises(GroupResolutionError, match="contains itself"):
        group_members(demo_model, {"a": GroupDef("a", subgroups=("b",)), "b": GroupDef("b", subgroups=("a",))}, "a")
    with pytest.raises(GroupResolutionError, match="'nope' is not in the URDF"):
        group_members(demo_model, {"g": GroupDef("g", joints=("nope",))}, "g")
