"""Kinematic paths between link pairs: the joints that matter, path FK, distance gradient."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.collision.search import SearchOptions
from setup_assist.collision.search.checking import make_checker
from setup_assist.collision.search.kinpath import pair_path, path_forward
from setup_assist.collision.search.searcher import PairSearcher
from setup_assist.model import Kinematics


def _random_q(model, n, seed):
    b = model.bounds
    return b[:, 0] + (b[:, 1] - b[:, 0]) * np.random.default_rng(seed).random((n, len(b)))


@pytest.mark.erd
def test_panda_path_columns(erd_model):
    m = erd_model("panda")
    names = m.active_joint_names

    def cols(a, b):
        return [names[c] for c in pair_path(m, a, b).columns]

    assert cols("panda_link1", "panda_link5") == ["panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5"]
    assert cols("panda_link5", "panda_link1") == cols("panda_link1", "panda_link5")
    assert cols("panda_link0", "panda_hand") == [f"panda_joint{i}" for i in range(1, 8)]
    # both fingers move, driven by one active joint (finger_joint2 mimics finger_joint1)
    p = pair_path(m, "panda_leftfinger", "panda_rightfinger")
    assert cols("panda_leftfinger", "panda_rightfinger") == ["panda_finger_joint1"]
    assert p.ancestor == "panda_hand" and set(p.joint_names) == {"panda_finger_joint1", "panda_finger_joint2"}


def test_demo_path_through_a_geometry_less_frame(demo_model):
    p = pair_path(demo_model, "gripper_base", "wrist_3_link")
    assert p.columns == () and p.ancestor == "wrist_3_link"  # rigidly attached through tool0


@pytest.mark.parametrize("robot", ["demo", "panda"])
def test_path_forward_gives_the_relative_pose_of_full_fk(robot, demo_model, erd_model):
    m = demo_model if robot == "demo" else erd_model("panda")
    kin = Kinematics.from_model(m)
    links = m.collision_links
    Q = _random_q(m, 5, 0)
    T = kin.forward(Q)
    for a in links:
        for b in links:
            if a >= b:
                continue
            p = pair_path(m, a, b)
            ia, ib, ic = m.link_index(a), m.link_index(b), m.link_index(p.ancestor)
            for i, q in enumerate(Q):
                pose = path_forward(p, q)
                np.testing.assert_allclose(pose.T1, np.linalg.inv(T[i, ic]) @ T[i, ia], atol=1e-12)
                np.testing.assert_allclose(pose.T2, np.linalg.inv(T[i, ic]) @ T[i, ib], atol=1e-12)


@pytest.mark.parametrize(
    "robot,pairs",
    [
        ("panda", [("panda_link1", "panda_link5"), ("panda_link2", "panda_link6"), ("panda_link0", "panda_hand")]),
        (
            "demo",
            [
                ("finger_left_link", "finger_right_link"),
                ("upper_arm_link", "wrist_1_link"),
                ("base_link", "gripper_base"),
            ],
        ),
    ],
)
def test_distance_gradient_matches_finite_differences(robot, pairs, demo_model, erd_model):
    """Separated configurations (penetrating ones fall back to finite differences), prismatic mimic fingers.

    Where several point pairs are closest the minimum distance has a kink; there the gradient of
    the reported piece lies between the forward and backward difference quotients.
    """
    m = demo_model if robot == "demo" else erd_model("panda")
    ch = make_checker(m, "hull", "coal", pairs)
    s = PairSearcher(m, pairs, ch, ch, SearchOptions(), "hull")
    Q = _random_q(m, 400, 1)
    hits = ch.collide(Q)
    checked = 0
    for k in range(len(pairs)):
        f, cols = s._objective(ch, k)
        rows = list(np.flatnonzero(~hits[:, k])[:3]) + list(np.flatnonzero(hits[:, k])[:2])
        for r in rows:
            x = Q[r, cols]
            v, g = f(x)
            assert v == pytest.approx(ch.distance(s.full(k, x), k).distance, abs=1e-12)
            if v < 0:
                assert g is None
                continue
            assert g is not None
            checked += 1
            h = 1e-6
            fwd = np.array([(f(x + h * e)[0] - v) / h for e in np.eye(len(x))])
            bwd = np.array([(v - f(x - h * e)[0]) / h for e in np.eye(len(x))])
            tol = 3e-4  # GJK closest points on curved primitives are approximate (~1e-4 m)
            assert np.all(g >= np.minimum(fwd, bwd) - tol) and np.all(g <= np.maximum(fwd, bwd) + tol), (g, fwd, bwd)
    assert checked >= 6
