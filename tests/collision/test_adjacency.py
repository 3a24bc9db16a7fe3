"""Adjacent pairs: MoveIt's connection graph with geometry-less links contracted."""

from __future__ import annotations

import pytest
from collision_helpers import box_link, joint

from setup_assist.collision import adjacent_pairs

DEMO_ADJACENT = {
    ("base_link", "shoulder_link"),
    ("shoulder_link", "upper_arm_link"),
    ("forearm_link", "upper_arm_link"),
    ("forearm_link", "wrist_1_link"),
    ("wrist_1_link", "wrist_2_link"),
    ("wrist_2_link", "wrist_3_link"),
    ("gripper_base", "wrist_3_link"),  # through the geometry-less tool0
    ("finger_left_link", "gripper_base"),
    ("finger_right_link", "gripper_base"),
}


def test_demo_arm_adjacent_pairs_follow_its_structure(demo_model):
    adj = adjacent_pairs(demo_model)
    assert adj == DEMO_ADJACENT
    # camera_link has only visual geometry: it takes no part in any pair
    assert not demo_model.link("camera_link").has_collision
    assert all("camera_link" not in p for p in adj)
    assert all(a < b for a, b in adj)


def test_contraction_repeats_until_stable(tiny_robot):
    # a - x - y - b with x, y geometry-less: one pass connects a-y and x-b, the next a-b
    body = (
        box_link("a", (0.1, 0.1, 0.1))
        + box_link("x", None)
        + box_link("y", None)
        + box_link("b", (0.1, 0.1, 0.1))
        + box_link("c", (0.1, 0.1, 0.1))
        + joint("j1", "revolute", "a", "x")
        + joint("j2", "fixed", "x", "y")
        + joint("j3", "prismatic", "y", "b", xyz=(0, 0, 1))
        + joint("j4", "revolute", "b", "c", xyz=(0, 0, 1))
    )
    m = tiny_robot("chain", body)
    assert adjacent_pairs(m) == {("a", "b"), ("b", "c")}


def test_links_joined_through_a_geometric_link_are_not_adjacent(tiny_robot):
    body = (
        box_link("a", (0.1, 0.1, 0.1))
        + box_link("m", (0.1, 0.1, 0.1))
        + box_link("b", (0.1, 0.1, 0.1))
        + joint("j1", "fixed", "a", "m")
        + joint("j2", "fixed", "m", "b")
    )
    assert adjacent_pairs(tiny_robot("rigid", body)) == {("a", "m"), ("b", "m")}


@pytest.mark.parametrize("name", ["panda", "xarm7", "a1", "anymal_c"])
def test_adjacent_equals_reference_srdf(name, erd, erd_model):
    from setup_assist.srdf import parse_srdf

    model = erd_model(name)
    geo = set(model.collision_links)
    ref = parse_srdf(erd(name).srdf)
    ref_adj = {d.key for d in ref.disabled if d.reason == "Adjacent" and d.link1 in geo and d.link2 in geo}
    assert ref_adj, "reference has Adjacent entries"
    assert adjacent_pairs(model) == ref_adj
