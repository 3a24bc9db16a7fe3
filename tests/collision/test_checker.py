"""The checker other stages reuse: batch and single-configuration paths, world objects, padding."""

from __future__ import annotations

import numpy as np
import pytest
from collision_helpers import box_link, joint

from setup_assist.collision import CollisionSetupError
from setup_assist.collision.checker import SMALL_BATCH, CheckerOptions, WorldObject, build_checker
from setup_assist.collision.sampling import uniform_samples


def _pose(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


@pytest.fixture(scope="module")
def panda_checker(erd_model):
    m = erd_model("panda")
    from setup_assist import corpus
    from setup_assist.srdf import parse_srdf

    off = parse_srdf(corpus.locate("panda").srdf).disabled_keys()
    pairs = [p for p in build_checker(m).pairs if p not in off]
    world = [
        WorldObject("table", "box", (1.0, 1.0, 0.04), _pose(0.5, 0.0, -0.05)),
        WorldObject("post", "cylinder", (0.05, 0.8), _pose(0.45, 0.3, 0.4)),
        WorldObject("ball", "sphere", (0.1,), _pose(0.4, -0.3, 0.5)),
    ]
    return m, build_checker(m, CheckerOptions(), pairs=pairs, world=world, padding=0.01)


def test_pairs_are_sorted_and_default_to_all(demo_model):
    chk = build_checker(demo_model)
    links = sorted(demo_model.collision_links)
    assert chk.pairs == tuple((a, b) for i, a in enumerate(links) for b in links[i + 1 :])
    chk2 = build_checker(demo_model, pairs=[("wrist_3_link", "base_link"), ("base_link", "tool0")])
    assert chk2.pairs == (("base_link", "wrist_3_link"),)  # sorted; geometry-less tool0 dropped


def test_single_config_path_equals_batch_path(panda_checker):
    m, chk = panda_checker
    q = uniform_samples(m.bounds, 600, np.random.default_rng(7))
    batch = chk.any_collision(q)
    single = np.array([chk.any_collision(x)[0] for x in q])
    assert 0.05 < batch.mean() < 0.95
    assert (batch == single).all()
    # any_collision is the OR of self pairs and world pairs
    self_hits = chk.collide(q).any(axis=1)
    assert (batch >= self_hits).all()
    assert (batch & ~self_hits).any()  # some configurations only hit the world


def test_small_batches_use_the_fast_path(panda_checker):
    m, chk = panda_checker
    q = uniform_samples(m.bounds, SMALL_BATCH - 1, np.random.default_rng(1))
    assert (chk.any_collision(q) == np.array([chk.any_collision(x)[0] for x in q])).all()
    assert chk._pin is not None  # built and used


def test_colliding_names_world_objects(panda_checker):
    m, chk = panda_checker
    q = uniform_samples(m.bounds, 300, np.random.default_rng(3))
    hits = chk.any_collision(q)
    for x, h in zip(q[:60], hits[:60]):
        names = chk.colliding(x)
        assert bool(names) == bool(h)
        for a, b in names:
            assert (a, b) in chk.pairs or (a, b) in chk.world_pairs
    assert any(b in ("table", "post", "ball") for x in q[:60] for _, b in chk.colliding(x))


def test_padding_inflates_the_robot_for_world_checks_only(tiny_robot):
    body = (
        box_link("base", (0.1, 0.1, 0.1))
        + box_link("arm", (0.1, 0.1, 0.1))
        + joint("j", "revolute", "base", "arm", xyz=(0, 0, 0.1 + 0.004), limits=(-1, 1))
    )
    m = tiny_robot("pad", body)
    ball = WorldObject("ball", "sphere", (0.05,), _pose(0.05 + 0.05 + 0.02, 0.0, 0.0))  # 2 cm from base
    q = np.zeros((1, 1))
    assert not build_checker(m, world=[ball], padding=0.019).any_collision(q)[0]
    assert build_checker(m, world=[ball], padding=0.021).any_collision(q)[0]
    assert build_checker(m, world=[ball], padding=0.021).colliding(q[0]) == [("base", "ball")]
    # self pair base/arm is 4 mm apart: padding does not touch self checks
    chk = build_checker(m, pairs=[("base", "arm")], padding=0.05)
    assert not chk.collide(q)[0, 0] and not chk.any_collision(q)[0]
    d = chk.distance(q[0], 0)
    assert d.distance == pytest.approx(0.004, abs=1e-6)
    assert chk.pairs == (("arm", "base"),)  # sorted names: link1 = arm
    assert (d.element1, d.element2) == ("arm[0]:box", "base[0]:box")
    assert d.point1[2] - d.point2[2] == pytest.approx(0.004, abs=1e-6)  # arm sits above base


def test_world_mesh_object(tiny_robot):
    m = tiny_robot("one", box_link("base", (0.1, 0.1, 0.1)))
    import trimesh

    tm = trimesh.creation.box((0.2, 0.2, 0.2))
    obj = WorldObject("crate", "mesh", pose=_pose(0.12, 0.0, 0.0), vertices=tm.vertices, faces=tm.faces)
    assert build_checker(m, world=[obj]).any_collision(np.zeros((1, 0)))[0]
    obj2 = WorldObject("crate", "mesh", pose=_pose(0.3, 0.0, 0.0), vertices=tm.vertices, faces=tm.faces)
    assert not build_checker(m, world=[obj2]).any_collision(np.zeros((3, 0))).any()


def test_distance_negative_when_penetrating(demo_model):
    chk = build_checker(demo_model, pairs=[("wrist_1_link", "wrist_3_link")])
    q = demo_model.default_configuration()
    assert chk.collide(q[None])[0, 0]  # hull geometry: the Default pair of the demo arm
    assert chk.distance(q, 0).distance < 0


def test_bad_inputs(demo_model):
    with pytest.raises(CollisionSetupError, match="unknown link 'nope'"):
        build_checker(demo_model, pairs=[("base_link", "nope")])
    with pytest.raises(CollisionSetupError, match="unique"):
        build_checker(demo_model, world=[WorldObject("a", "sphere", (0.1,)), WorldObject("a", "sphere", (0.1,))])
    with pytest.raises(CollisionSetupError, match="clash"):
        build_checker(demo_model, world=[WorldObject("base_link", "sphere", (0.1,))])
    with pytest.raises(CollisionSetupError, match="box needs 3"):
        build_checker(demo_model, world=[WorldObject("a", "box", (0.1,))])
    with pytest.raises(CollisionSetupError, match="unknown kind"):
        build_checker(demo_model, world=[WorldObject("a", "cone", (0.1, 0.2))])
    with pytest.raises(CollisionSetupError, match="padding"):
        build_checker(demo_model, padding=-0.1)
    with pytest.raises(ValueError, match="shape"):
        build_checker(demo_model).collide(np.zeros((2, 3)))


def test_attached_bodies_move_with_their_link(erd_model):
    """An attached sphere on panda_hand against a world sphere: the checker agrees with the
    analytic distance of the two centres (batch and single paths), at random configurations."""
    from setup_assist.collision.checker import AttachedBody
    from setup_assist.model import Kinematics

    m = erd_model("panda")
    off_hand = _pose(0.0, 0.0, 0.3)  # 30 cm along the hand's axis: clear of the fingers
    ab = AttachedBody("ball", "panda_hand", (WorldObject("ball/0", "sphere", (0.05,), off_hand),), ())
    world = [WorldObject("target", "sphere", (0.1,), _pose(0.5, 0.0, 0.4))]
    chk = build_checker(m, CheckerOptions(), pairs=[], world=world, attached=[ab])
    assert ("ball", "target") in chk.world_pairs
    # every collision link except its own is a self pair of the attached body
    assert set(chk.pairs) == {tuple(sorted(("ball", ln))) for ln in m.collision_links if ln != "panda_hand"}
    # allowed pairs leave only ball vs target
    allowed = [(ln, "target") for ln in m.link_names] + [("ball", ln) for ln in m.link_names]
    only = build_checker(m, CheckerOptions(), pairs=[], world=world, attached=[ab], allowed=allowed)
    assert only.world_pairs == (("ball", "target"),) and only.pairs == ()
    q = uniform_samples(m.bounds, 400, np.random.default_rng(3))
    T = Kinematics.from_model(m).forward(q)[:, m.link_index("panda_hand")] @ off_hand
    d = np.linalg.norm(T[:, :3, 3] - (0.5, 0.0, 0.4), axis=1) - 0.15
    sure = np.abs(d) > 1e-5
    batch = np.asarray(only.any_collision(q))
    single = np.array([only.any_collision(x)[0] for x in q[:60]])
    assert (batch[sure] == (d[sure] < 0)).all() and 0 < batch.sum() < len(q)
    assert (single == batch[:60]).all()
    assert only.colliding(q[np.argmin(d)]) == [("ball", "target")]


def test_attached_body_errors(erd_model):
    from setup_assist.collision.checker import AttachedBody

    m = erd_model("panda")
    s = (WorldObject("s", "sphere", (0.05,)),)
    with pytest.raises(CollisionSetupError, match="unknown link 'palm'"):
        build_checker(m, attached=[AttachedBody("x", "palm", s)])
    with pytest.raises(CollisionSetupError, match="'panda_link1' is not unique"):
        build_checker(m, attached=[AttachedBody("panda_link1", "panda_hand", s)])
    with pytest.raises(CollisionSetupError, match="'w' is not unique"):
        build_checker(m, world=[WorldObject("w", "sphere", (0.1,))], attached=[AttachedBody("w", "panda_hand", s)])
    with pytest.raises(CollisionSetupError, match="has no shapes"):
        build_checker(m, attached=[AttachedBody("x", "panda_hand", ())])
