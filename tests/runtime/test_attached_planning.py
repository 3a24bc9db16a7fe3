"""Attached objects in every planner: OMPL (and its dense re-check), Cartesian paths, the IK
collision filter, Pilz, and ``plan --attach``.

Panda with a long box held in the hand, reaching below the fingertips: obstacles are placed where
the box passes but the robot does not, so each test fails if the attached box were ignored.
Paths are re-checked with the independent yourdfpy + python-fcl check of attached_checks.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from attached_checks import Independent, hand_package

from setup_assist.cli import main
from setup_assist.errors import PlanningError
from setup_assist.runtime import PlanOptions, StateValidity, plan
from setup_assist.runtime.request import PlanRequest, run_request
from setup_assist.runtime.scene import PlanningScene, SceneObject, pose_matrix

FINGERS = ("panda_leftfinger", "panda_rightfinger")
BOX = (0.04, 0.04, 0.20)
BOX_Z = 0.20  # box centre along the hand axis: it spans 0.10-0.30 below the hand, fingertips end at ~0.11


@pytest.fixture(scope="module")
def indep(panda_pm, panda_erd):
    return Independent(panda_pm, panda_erd)


def _hand(pm, q):
    return pm.kin.forward(np.asarray(q)[None])[0][pm.model.link_index("panda_hand")]


def _held(pm, q, *world):
    """A scene with the long box attached to the hand at ``q`` (fingers as touch links), plus ``world``."""
    box = SceneObject("box", "box", BOX, _hand(pm, q) @ pose_matrix((0, 0, BOX_Z), (0, 0, 0, 1)))
    return PlanningScene.of([box, *world]).attach(pm, "box", "panda_hand", q, touch_links=FINGERS)


def _box_pose(indep, q):
    return indep.link_pose(q, "panda_hand") @ pose_matrix((0, 0, BOX_Z), (0, 0, 0, 1))


def _dense(start, idx, path, step=0.005):
    """Full configurations along ``path`` (group columns ``idx``), at most ``step`` rad apart."""
    out = []
    for a, b in zip(path[:-1], path[1:]):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for t in np.arange(k) / k:
            q = start.copy()
            q[idx] = a + t * (b - a)
            out.append(q)
    q = start.copy()
    q[idx] = path[-1]
    return np.array([*out, q])


def test_ompl_avoids_sweeping_the_held_box_through_a_post(panda_pm, indep):
    pm = panda_pm
    s = pm.named_state("arm", "ready")
    g = s.copy()
    g[0] = -1.2  # swing about the base: the box passes through the post, the fingers pass above it
    a = -0.6
    post_size = (0.06, 0.06, 0.22)
    post = SceneObject("post", "box", post_size, pose_matrix((0.307 * np.cos(a), 0.307 * np.sin(a), 0.31), (0, 0, 0, 1)))
    idx = pm.group("arm").indices
    straight = _dense(s, idx, np.stack([s[idx], g[idx]]))
    # independently: the straight swing sweeps the box through the post, the robot misses it
    assert any(indep.boxes_collide(BOX, _box_pose(indep, q), post_size, post.pose) for q in straight[::10])
    assert StateValidity(pm, [post]).valid(straight).all()
    held = StateValidity(pm, _held(pm, s, post))
    assert not held.valid(straight).all()
    r = plan(pm, "arm", s, g, held, PlanOptions(seed=1, time=10.0))
    assert r.success, r.message
    assert r.dense_states > len(r.path)
    path = _dense(s, idx, r.trajectory.positions)
    assert held.valid(path).all()
    assert not any(indep.boxes_collide(BOX, _box_pose(indep, q), post_size, post.pose) for q in path)


def _table_below_box(pm, q, gap=0.02):
    """A table whose top is ``gap`` below the held box's bottom (and ~0.2 m below the fingertips)."""
    bottom = (_hand(pm, q) @ pose_matrix((0, 0, BOX_Z + BOX[2] / 2), (0, 0, 0, 1)))[2, 3]
    x = _hand(pm, q)[0, 3]
    return SceneObject("table", "box", (0.3, 0.3, 0.02), pose_matrix((x + 0.05, 0, bottom - gap - 0.01), (0, 0, 0, 1)))


def test_cartesian_path_stops_where_the_held_box_meets_the_table(panda_pm, indep):
    pm = panda_pm
    s = pm.named_state("arm", "ready")
    table = _table_below_box(pm, s)
    goal = pm.kin.forward(s[None])[0][pm.model.link_index("panda_link8")].copy()
    goal[2, 3] -= 0.06  # 6 cm down: the box would go 4 cm into the table; the fingers stay 14 cm above it
    req = PlanRequest(group="arm", start="ready", goal_pose=goal, cartesian=True, eef_step=0.005)
    free = run_request(pm, req, StateValidity(pm, [table]), PlanOptions(parameterize=False))
    assert free.fraction == pytest.approx(1.0)
    r = run_request(pm, req, StateValidity(pm, _held(pm, s, table)), PlanOptions(parameterize=False))
    assert 0.2 < r.fraction < 0.5, r.fraction  # stops after about the 2 cm gap
    assert "attached object 'box' (on panda_hand) collides with world object 'table'" in r.message
    # independently: every reached state keeps the box out of the table; the next 5 mm would not
    idx = pm.group("arm").indices
    reached = _dense(s, idx, r.path, step=0.002)
    assert not any(indep.boxes_collide(BOX, _box_pose(indep, q), (0.3, 0.3, 0.02), table.pose) for q in reached)


def test_ik_filters_solutions_that_put_the_held_box_in_the_table(panda_pm):
    pm = panda_pm
    s = pm.named_state("arm", "ready")
    table = _table_below_box(pm, s)
    goal = pm.kin.forward(s[None])[0][pm.model.link_index("panda_link8")].copy()
    goal[2, 3] -= 0.06
    req = PlanRequest(group="arm", start="ready", goal_pose=goal)
    ok = run_request(pm, req, StateValidity(pm, [table]), PlanOptions(seed=0, time=1.0, parameterize=False))
    assert ok.success
    with pytest.raises(PlanningError, match=r"no collision-free IK solution .* solutions in collision"):
        run_request(pm, req, StateValidity(pm, _held(pm, s, table)), PlanOptions(seed=0, time=0.5, parameterize=False))


def test_pilz_lin_and_ptp_refuse_moving_the_held_box_through_obstacles(panda_pm):
    from setup_assist.runtime.pilz import PilzRequest, plan_pilz

    pm = panda_pm
    s = pm.named_state("arm", "ready")
    # LIN 6 cm down: the box would enter the table
    table = _table_below_box(pm, s)
    goal = pm.kin.forward(s[None])[0][pm.model.link_index("panda_link8")].copy()
    goal[2, 3] -= 0.06
    lin = PilzRequest("LIN", goal_pose=goal, velocity_scaling=0.3, acceleration_scaling=0.3)
    assert plan_pilz(pm, "arm", s, lin, StateValidity(pm, [table])).success
    r = plan_pilz(pm, "arm", s, lin, StateValidity(pm, _held(pm, s, table)))
    # Pilz's IK is collision-aware (MoveIt reports NO_IK_SOLUTION): the first sample past the 2 cm gap fails
    assert not r.success and r.status == "pilz-unreachable" and "no collision-free IK solution" in r.message
    drop = goal[2, 3] + 0.06 - float(r.message.split("position (")[1].split(")")[0].split(",")[2])
    assert 0.02 < drop < 0.045, drop
    # PTP swinging about the base: the box would pass through the post
    a = -0.6
    post = SceneObject("post", "box", (0.06, 0.06, 0.22), pose_matrix((0.307 * np.cos(a), 0.307 * np.sin(a), 0.31), (0, 0, 0, 1)))
    g = s.copy()
    g[0] = -1.2
    ptp = PilzRequest("PTP", goal_q=g, velocity_scaling=0.3, acceleration_scaling=0.3)
    assert plan_pilz(pm, "arm", s, ptp, StateValidity(pm, [post])).success
    r = plan_pilz(pm, "arm", s, ptp, StateValidity(pm, _held(pm, s, post)))
    assert not r.success
    assert "PTP: the joint-space motion collides: attached object 'box' (on panda_hand) collides with world object 'post'" in r.message


# ---------------------------------------------------------------------------------------------
# plan --attach


@pytest.fixture(scope="module")
def hand_pkg(tmp_path_factory, panda_erd):
    return hand_package(tmp_path_factory.mktemp("handcli"), panda_erd)


def _scene_file(tmp_path, pm, q):
    T = _hand(pm, q) @ pose_matrix((0, 0, 0.10), (0, 0, 0, 1))
    f = tmp_path / "pick.yaml"
    f.write_text(
        f"- name: box\n  type: box\n  size: [0.04, 0.04, 0.04]\n  pose: [{T[0, 3]}, {T[1, 3]}, {T[2, 3]}, 0, 0, 0, 1]\n"
        "- name: table\n  type: box\n  size: [0.3, 0.3, 0.02]\n  pose: [0.5, 0.4, 0.1]\n"
    )
    return f


def _args(pkg, erd, *rest):
    return ["plan", str(pkg), "--package-path", str(erd.share), "--group", "arm", "--start", "ready", *rest]


def test_plan_attach_defaults_to_the_end_effector_and_lists_it(hand_pkg, panda_erd, panda_pm, tmp_path, capsys):
    scene = _scene_file(tmp_path, panda_pm, panda_pm.named_state("arm", "ready"))
    # in the world, the box is between the closed fingers: the start state collides
    assert main(_args(hand_pkg, panda_erd, "--goal", "left", "--scene", str(scene), "-q")) == 1
    assert "world object 'box'" in capsys.readouterr().err
    out = tmp_path / "p.json"
    rc = main(_args(hand_pkg, panda_erd, "--goal", "left", "--scene", str(scene), "--attach", "box", "--json", str(out)))
    text = capsys.readouterr()
    assert rc == 0, text.err
    assert "attached: box on panda_link8 (touch links: panda_link8, panda_hand, panda_leftfinger, panda_rightfinger)" in text.out
    (a,) = json.loads(out.read_text())["attached_objects"]
    assert a["name"] == "box" and a["link"] == "panda_link8"
    assert a["touch_links"] == ["panda_link8", "panda_hand", *FINGERS]
    (shape,) = a["shapes"]
    assert shape["type"] == "box" and shape["size"] == [0.04, 0.04, 0.04]
    # the box is 0.1 m along the hand axis; panda_hand sits at link8's origin, on the same axis
    assert np.allclose(shape["pose"][:3], (0, 0, 0.1), atol=1e-6)
    assert np.isclose(np.linalg.norm(shape["pose"][3:]), 1.0)
    # an explicit link
    rc = main(_args(hand_pkg, panda_erd, "--goal", "left", "--scene", str(scene), "--attach", "box:panda_hand", "-q"))
    assert rc == 1 and "attached object 'box' (on panda_hand) collides with link panda_leftfinger" in capsys.readouterr().err


def test_plan_attach_wrong_names_are_clear_errors(hand_pkg, panda_erd, panda_pm, tmp_path, capsys):
    from pkgtools import edit_re

    scene = _scene_file(tmp_path, panda_pm, panda_pm.named_state("arm", "ready"))
    rc = main(_args(hand_pkg, panda_erd, "--goal", "left", "--scene", str(scene), "--attach", "cup"))
    assert rc == 1 and "no world object 'cup' to attach; world objects: box, table" in capsys.readouterr().err
    rc = main(_args(hand_pkg, panda_erd, "--goal", "left", "--scene", str(scene), "--attach", "box:palm"))
    err = capsys.readouterr().err
    assert rc == 1 and "link 'palm': no such link in robot 'panda'; links: panda_link0" in err
    rc = main(_args(hand_pkg, panda_erd, "--goal", "left", "--attach", "box"))
    assert rc == 2 and "--attach needs --scene" in capsys.readouterr().err
    # no end effector in the SRDF and no link given
    noee = hand_package(tmp_path / "noee", panda_erd)
    edit_re(noee / "config" / "panda.srdf", r"<end_effector [^>]*/>", "")
    rc = main(_args(noee, panda_erd, "--goal", "left", "--scene", str(scene), "--attach", "box"))
    err = capsys.readouterr().err
    assert rc == 1 and "group 'arm' has no end effector in the SRDF" in err and "--attach box:LINK" in err


def test_plan_attach_on_the_demo_arm_gripper(demo_pkg, tmp_path, capsys):
    """The bundled arm's generated package: its end effector (group gripper) hangs on tool0."""
    scene = tmp_path / "demo.yaml"
    # a 3 cm cube between the fingers at the default state (tool0 at (0.48, 0, 0.68), axis +x)
    scene.write_text("- name: cube\n  type: box\n  size: [0.03, 0.03, 0.03]\n  pose: [0.545, 0, 0.68]\n")
    base = ["plan", str(demo_pkg), "--group", "arm", "--goal-joints", "joint_1=1.0,joint_2=0.3", "--scene", str(scene)]
    assert main([*base, "-q"]) == 1
    assert "world object 'cube'" in capsys.readouterr().err
    out = tmp_path / "demo.json"
    rc = main([*base, "--attach", "cube", "--json", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    (a,) = json.loads(out.read_text())["attached_objects"]
    assert a["link"] == "tool0"
    assert a["touch_links"] == ["tool0", "gripper_base", "finger_left_link", "finger_right_link", "tcp"]


def test_plan_attach_on_moveit_resources_panda(tmp_path, capsys):
    """MoveIt's own panda config (made with the real Setup Assistant): --attach takes the hand end
    effector's parent link and the hand group's links, as MoveIt's pick pipeline does."""
    from pathlib import Path

    real = (Path(__file__).resolve().parents[3] / "shared" / "realpkgs" / "moveit_resources").resolve()
    if not (real / "panda_moveit_config").is_dir():
        pytest.skip(f"{real} is absent (real MoveIt packages, see /work/shared/realpkgs/README.md)")
    scene = tmp_path / "real.yaml"
    # a 2 cm cube 10 cm along the hand axis at the default state (hand at (0.307, 0, 0.59), axis down)
    scene.write_text("- name: cube\n  type: box\n  size: [0.02, 0.02, 0.02]\n  pose: [0.307, 0, 0.49]\n")
    out = tmp_path / "real.json"
    rc = main(["plan", str(real / "panda_moveit_config"), "--package-path", str(real), "--group", "panda_arm",
               "--goal-joints", "panda_joint1=0.8", "--scene", str(scene), "--attach", "cube", "--json", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    (a,) = json.loads(out.read_text())["attached_objects"]
    assert a["link"] == "panda_link8"
    assert a["touch_links"] == ["panda_link8", "panda_hand", "panda_leftfinger", "panda_rightfinger"]
    assert np.allclose(a["shapes"][0]["pose"][:3], (0, 0, 0.1), atol=1e-3)
