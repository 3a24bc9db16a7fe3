"""Attached objects: PlanningScene attach/detach/allow, and StateValidity honouring them.

Panda (example-robot-data, the hand-made package of conftest.py) with a box held between the
fingers. Geometry claims are checked twice: by the runtime and by an independent check
(yourdfpy forward kinematics, trimesh meshes, python-fcl), which shares no code with
setup_assist's collision stage.
"""

from __future__ import annotations

import numpy as np
import pytest
from attached_checks import Independent, hand_package

from setup_assist.errors import PlanningError
from setup_assist.runtime import StateValidity
from setup_assist.runtime.scene import AttachedObject, PlanningScene, SceneObject, default_touch_links, pose_matrix

FINGERS = ("panda_leftfinger", "panda_rightfinger")


@pytest.fixture(scope="module")
def hand_pm(tmp_path_factory, panda_erd):
    """The panda package with a MoveIt-style hand group (links hand + fingers) as end effector on panda_link8."""
    from setup_assist.runtime import PackageOptions, load_planning_model

    pkg = hand_package(tmp_path_factory.mktemp("hand"), panda_erd)
    return load_planning_model(pkg, PackageOptions(package_paths=panda_erd.package_paths))


@pytest.fixture(scope="module")
def indep(panda_pm, panda_erd):
    return Independent(panda_pm, panda_erd)


def _ready(pm):
    return pm.named_state("arm", "ready")


def _box_at_hand(pm, q, size=(0.04, 0.04, 0.04), z=0.10, name="box"):
    """A world box whose centre is ``z`` along the hand's axis at ``q`` (between the fingers)."""
    T = pm.kin.forward(q[None])[0][pm.model.link_index("panda_hand")]
    return SceneObject(name, "box", size, T @ pose_matrix((0, 0, z), (0, 0, 0, 1)))


# ---------------------------------------------------------------------------------------------
# PlanningScene


def test_attach_moves_object_with_link_and_detach_puts_it_back(panda_pm, indep):
    pm = panda_pm
    q = _ready(pm)
    box = _box_at_hand(pm, q)
    table = SceneObject("table", "box", (1.0, 1.0, 0.02), pose_matrix((0.5, 0, 0.1), (0, 0, 0, 1)))
    scene = PlanningScene.of([box, table])
    assert scene.object_ids() == ("box", "table")
    held = scene.attach(pm, "box", "panda_hand", q, touch_links=FINGERS)
    assert [o.name for o in held.world] == ["table"]
    (ab,) = held.attached
    assert isinstance(ab, AttachedObject)
    assert ab.link == "panda_hand" and ab.touch_links == ("panda_hand", *FINGERS)
    assert ab.shapes[0].frame == "panda_hand"
    # the pose in the link frame is what it was relative to the hand (independent FK)
    T_hand = indep.link_pose(q, "panda_hand")
    assert np.allclose(np.linalg.inv(T_hand) @ box.pose, ab.shapes[0].pose, atol=1e-9)
    assert np.allclose(ab.shapes[0].pose[:3, 3], (0, 0, 0.10), atol=1e-9)
    # detach at another configuration: back in the world where the hand has carried it
    q2 = q.copy()
    q2[0] = 0.7
    back = held.detach(pm, "box", q2)
    assert not back.attached and back.object_ids() == ("table", "box")
    moved = back.world[-1]
    assert moved.frame == "" and np.allclose(moved.pose, indep.link_pose(q2, "panda_hand") @ ab.shapes[0].pose, atol=1e-9)
    # shapes_at: the attached box where the hand carries it, in the planning frame
    table_at, box_at = held.shapes_at(pm, q2)
    assert table_at is table and box_at.attach == ("panda_hand", ("panda_hand", *FINGERS))
    assert np.allclose(box_at.pose, moved.pose, atol=1e-12) and box_at.frame == ""
    # immutable: the original scene is unchanged
    assert scene.object_ids() == ("box", "table") and not scene.attached


def test_attach_detach_allow_errors_name_what_exists(panda_pm):
    pm = panda_pm
    q = _ready(pm)
    scene = PlanningScene.of([_box_at_hand(pm, q), SceneObject("table", "box", (1, 1, 0.02), np.eye(4))])
    with pytest.raises(PlanningError, match=r"no world object 'cup' to attach; world objects: box, table"):
        scene.attach(pm, "cup", "panda_hand", q)
    with pytest.raises(PlanningError, match=r"link 'panda_palm': no such link in robot 'panda'; links: .*panda_hand"):
        scene.attach(pm, "box", "panda_palm", q)
    with pytest.raises(PlanningError, match=r"touch link\(s\) finger of object .box. \(attached to panda_hand\) are neither links"):
        scene.attach(pm, "box", "panda_hand", q, touch_links=("finger",))
    held = scene.attach(pm, "box", "panda_hand", q)
    with pytest.raises(PlanningError, match=r"'box' is already attached to link panda_hand"):
        held.attach(pm, "box", "panda_hand", q)
    with pytest.raises(PlanningError, match=r"'table' is not attached \(it is a world object\); attached objects: box"):
        held.detach(pm, "table", q)
    with pytest.raises(PlanningError, match="two different names"):
        held.allow("box", "box")


def test_default_touch_links_are_the_end_effector_group(hand_pm, panda_pm):
    # end effector "end_effector" (group hand) hangs on panda_link8: its links touch the object
    assert default_touch_links(hand_pm, "panda_link8") == ("panda_link8", "panda_hand", *FINGERS)
    # a link no end effector hangs on: only the link itself (MoveGroupInterface::attachObject)
    assert default_touch_links(hand_pm, "panda_hand") == ("panda_hand",)
    # the test fixture's hand group is one joint: MoveIt's group has only its child link
    assert default_touch_links(panda_pm, "panda_link8") == ("panda_link8", "panda_leftfinger")
    q = _ready(hand_pm)
    held = PlanningScene.of([_box_at_hand(hand_pm, q)]).attach(hand_pm, "box", "panda_link8", q)
    assert held.attached[0].touch_links == ("panda_link8", "panda_hand", *FINGERS)


def test_multi_shape_object_attaches_whole(panda_pm):
    pm = panda_pm
    q = _ready(pm)
    a, b = _box_at_hand(pm, q, name="tool/0"), _box_at_hand(pm, q, z=0.3, name="tool/1")
    scene = PlanningScene.of([a, b])
    assert scene.object_ids() == ("tool",)
    held = scene.attach(pm, "tool", "panda_hand", q)
    assert [o.name for o in held.attached[0].shapes] == ["tool/0", "tool/1"] and not held.world


# ---------------------------------------------------------------------------------------------
# StateValidity


def test_touch_links_allow_the_fingers_and_others_collide(panda_pm, indep):
    pm = panda_pm
    q = _ready(pm)  # fingers closed (start state 0): they overlap the 4 cm box
    scene = PlanningScene.of([_box_at_hand(pm, q)])
    T_box = scene.world[0].pose
    # independently: the closed fingers intersect the box, the palm does not
    assert indep.box_hits_link((0.04,) * 3, T_box, q, "panda_leftfinger")
    assert indep.box_hits_link((0.04,) * 3, T_box, q, "panda_rightfinger")
    assert not indep.box_hits_link((0.04,) * 3, T_box, q, "panda_hand")
    # in the world, the box collides with the fingers
    v = StateValidity(pm, scene)
    assert v.scene is scene and not v.valid(q)[0]
    assert "link panda_leftfinger collides with world object 'box'" in v.explain(q)
    # attached with the fingers as touch links: valid
    held = scene.attach(pm, "box", "panda_hand", q, touch_links=FINGERS)
    v = StateValidity(pm, held)
    assert v.valid(q)[0] and v.explain(q) is None and not v.in_collision(q[None])[0]
    # attached with only its link: the fingers are links not in touch links
    v = StateValidity(pm, scene.attach(pm, "box", "panda_hand", q, touch_links=()))
    assert not v.valid(q)[0]
    why = v.explain(q)
    assert "attached object 'box' (on panda_hand) collides with link panda_leftfinger" in why
    assert "panda_rightfinger" in why
    # ... unless the scene allows the pairs (ACM entries by object id, as MTC's allowCollisions)
    allowed = scene.attach(pm, "box", "panda_hand", q, touch_links=()).allow("box", FINGERS[0]).allow(FINGERS[1], "box")
    assert StateValidity(pm, allowed).valid(q)[0]
    # forbid takes a pair back out
    again = allowed.forbid(FINGERS[0], "box")
    assert again.allowed == {frozenset((FINGERS[1], "box"))}
    assert "collides with link panda_leftfinger" in StateValidity(pm, again).explain(q)


def test_link_not_in_touch_links_hitting_the_attached_object(panda_pm, indep):
    pm = panda_pm
    q = _ready(pm)
    # a rod held behind the hand, reaching back along the wrist into panda_link7
    rod = _box_at_hand(pm, q, size=(0.02, 0.02, 0.16), z=-0.06, name="rod")
    assert indep.box_hits_link((0.02, 0.02, 0.16), rod.pose, q, "panda_link7")
    held = PlanningScene.of([rod]).attach(pm, "rod", "panda_hand", q, touch_links=FINGERS)
    v = StateValidity(pm, held)
    assert not v.valid(q)[0]
    assert "attached object 'rod' (on panda_hand) collides with link panda_link7" in v.explain(q)
    ok = PlanningScene.of([rod]).attach(pm, "rod", "panda_hand", q, touch_links=(*FINGERS, "panda_link7", "panda_link6"))
    assert StateValidity(pm, ok).valid(q)[0]


def test_attached_object_against_world_and_allowed_world_pairs(panda_pm, indep):
    pm = panda_pm
    q = _ready(pm)
    box = _box_at_hand(pm, q, size=(0.04, 0.04, 0.10), z=0.13)
    bottom = box.pose[2, 3] - 0.05  # the hand points down at "ready": the box's lowest face
    table = SceneObject("table", "box", (0.3, 0.3, 0.02), pose_matrix((box.pose[0, 3] + 0.1, 0, bottom - 0.005), (0, 0, 0, 1)))
    # independently: the box reaches 5 mm into the table top; no robot link is that low
    assert indep.boxes_collide((0.04, 0.04, 0.10), box.pose, (0.3, 0.3, 0.02), table.pose)
    assert not any(indep.box_hits_link((0.3, 0.3, 0.02), table.pose, q, ln) for ln in ("panda_hand", *FINGERS))
    assert StateValidity(pm, [table]).valid(q)[0]
    held = PlanningScene.of([box, table]).attach(pm, "box", "panda_hand", q, touch_links=FINGERS)
    v = StateValidity(pm, held)
    assert not v.valid(q)[0]
    assert v.explain(q) == "attached object 'box' (on panda_hand) collides with world object 'table'"
    assert v.world_objects_hit(q) == ["table"]
    assert StateValidity(pm, held.allow("table", "box")).valid(q)[0]
    # raising the arm frees it
    q2 = q.copy()
    q2[3] += 0.3
    assert StateValidity(pm, held).valid(q2)[0]
    # a robot link vs world object pair can be allowed too (the fingers inside a world box)
    sc = PlanningScene.of([_box_at_hand(pm, q)])
    assert not StateValidity(pm, sc).valid(q)[0]
    assert StateValidity(pm, sc.allow("panda_leftfinger", "box").allow("panda_rightfinger", "box")).valid(q)[0]


def test_two_attached_objects_follow_moveit_rules(panda_pm):
    pm = panda_pm
    q = _ready(pm)
    a, b = _box_at_hand(pm, q, name="a"), _box_at_hand(pm, q, name="b", z=0.11)
    s = PlanningScene.of([a, b]).attach(pm, "a", "panda_hand", q, touch_links=FINGERS)
    # same link: never checked against each other
    assert StateValidity(pm, s.attach(pm, "b", "panda_hand", q, touch_links=FINGERS)).valid(q)[0]
    # on different links: checked (unless one lists the other as a touch link)
    s2 = s.attach(pm, "b", "panda_link7", q, touch_links=(*FINGERS, "panda_hand"))
    v = StateValidity(pm, s2)
    assert "attached object 'a' (on panda_hand) collides with attached object 'b' (on panda_link7)" in v.explain(q)
    assert StateValidity(pm, s.attach(pm, "b", "panda_link7", q, touch_links=(*FINGERS, "panda_hand", "a"))).valid(q)[0]


def test_validity_accepts_plain_lists_and_scene_file_attachments(panda_pm, tmp_path):
    from setup_assist.runtime.scene import load_scene

    pm = panda_pm
    q = _ready(pm)
    f = tmp_path / "s.yaml"
    f.write_text(
        "- name: box\n  type: box\n  size: [0.04, 0.04, 0.04]\n  pose: [0, 0, 0.1, 0, 0, 0, 1]\n"
        "  attach: {link: panda_hand, touch_links: [panda_leftfinger, panda_rightfinger]}\n"
        "- name: nub\n  type: sphere\n  size: [0.02]\n  pose: [0, 0, 0.1]\n  attach: panda_hand\n"
    )
    objs = load_scene(f)
    assert objs[0].attach == ("panda_hand", FINGERS) and objs[0].frame == "panda_hand"
    v = StateValidity(pm, objs)
    assert [a.name for a in v.scene.attached] == ["box", "nub"] and not v.world
    assert v.scene.attached[1].touch_links == ("panda_hand",)  # no end effector on panda_hand here
    # the sphere of 2 cm between the closed fingers touches them: not a touch link -> collision
    assert "attached object 'nub' (on panda_hand) collides with link panda_leftfinger" in v.explain(q)


def test_detached_object_is_a_world_obstacle_again(panda_pm, indep):
    pm = panda_pm
    q = _ready(pm)
    held = PlanningScene.of([_box_at_hand(pm, q)]).attach(pm, "box", "panda_hand", q, touch_links=FINGERS)
    assert StateValidity(pm, held).valid(q)[0]
    placed = held.detach(pm, "box", q)
    v = StateValidity(pm, placed)
    assert not v.valid(q)[0] and v.world_objects_hit(q) == ["box"]
    # moving the arm away frees it: the box stays where it was released
    q2 = q.copy()
    q2[0] = 0.8
    assert v.valid(q2)[0]
    assert not indep.box_hits_link((0.04,) * 3, placed.world[0].pose, q2, "panda_leftfinger")


@pytest.mark.parametrize(
    ("attach", "message"),
    [
        ("{link: panda_hand, touch: [a]}", "unknown attach key(s) touch (link, touch_links)"),
        ("{touch_links: [a]}", "attach needs 'link: LINK'"),
        ("{link: panda_hand, touch_links: 3}", "touch_links must be a list of link names"),
        ("[panda_hand]", "attach must be a link name or {link: L, touch_links: [...]}"),
    ],
)
def test_scene_yaml_attach_errors(tmp_path, attach, message):
    from setup_assist.errors import UsageError
    from setup_assist.runtime.scene import load_scene

    f = tmp_path / "s.yaml"
    f.write_text(f"- name: ok\n  type: sphere\n  size: [0.1]\n- name: box\n  type: sphere\n  size: [0.1]\n  attach: {attach}\n")
    with pytest.raises(UsageError) as e:
        load_scene(f)
    assert message in e.value.message and e.value.line == 4


def test_scene_yaml_attach_frame_and_link_checks(panda_pm, tmp_path):
    from setup_assist.errors import UsageError
    from setup_assist.runtime.scene import load_scene

    f = tmp_path / "s.yaml"
    f.write_text("- name: box\n  type: sphere\n  size: [0.1]\n  frame: world\n  attach: panda_hand\n")
    with pytest.raises(UsageError, match=r"an attached object's pose is in its link's frame \(panda_hand\); drop 'frame: world'"):
        load_scene(f)
    f.write_text("- name: box\n  type: sphere\n  size: [0.1]\n  attach: {link: palm}\n")
    with pytest.raises(PlanningError, match=r"object 'box' is attached to link 'palm': no such link in robot 'panda'"):
        StateValidity(panda_pm, load_scene(f))
    f.write_text("- name: box\n  type: sphere\n  size: [0.1]\n  attach: {link: panda_hand, touch_links: [pinky]}\n")
    with pytest.raises(PlanningError, match=r"touch link\(s\) pinky of object 'box'"):
        StateValidity(panda_pm, load_scene(f))


@pytest.mark.parametrize("geometry", ["mesh", "hull"])
def test_attached_mesh_object_behaves_as_its_box(panda_pm, geometry):
    from setup_assist.runtime import ValidityOptions

    pm = panda_pm
    q = _ready(pm)
    h = np.array([0.02, 0.02, 0.05])
    v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * h
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], dtype=np.int64)
    box = _box_at_hand(pm, q, size=tuple(2 * h), z=0.13)
    mesh = SceneObject("box", "mesh", (), box.pose, "", v, f)
    rng = np.random.default_rng(5)
    Q = np.repeat(q[None], 40, axis=0)
    Q[:, pm.group("arm").indices] += rng.uniform(-0.25, 0.25, (40, 7))
    table = SceneObject("table", "box", (0.3, 0.3, 0.02), pose_matrix((0.4, 0, 0.38), (0, 0, 0, 1)))
    opts = ValidityOptions(geometry=geometry)
    a = StateValidity(pm, PlanningScene.of([box, table]).attach(pm, "box", "panda_hand", q, FINGERS), opts).valid(Q)
    b = StateValidity(pm, PlanningScene.of([mesh, table]).attach(pm, "box", "panda_hand", q, FINGERS), opts).valid(Q)
    assert a.any() and not a.all()
    assert (a == b).all()
