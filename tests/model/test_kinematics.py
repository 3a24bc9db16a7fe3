"""Batch FK equals yourdfpy's FK (the law) on real robots and the bundled one."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st

from setup_assist.model import Kinematics, RobotModel

ERD_ROBOTS = ["panda", "ur5", "xarm7", "a1", "talos", "tiago", "kinova"]


def _yourdfpy(model: RobotModel) -> yourdfpy.URDF:
    import io

    return yourdfpy.URDF.load(
        io.BytesIO(model.urdf_xml.encode("utf-8")),
        load_meshes=False,
        build_scene_graph=True,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )


def _max_error(model: RobotModel, q: np.ndarray) -> float:
    u = _yourdfpy(model)
    T = Kinematics.from_model(model).forward(q)
    kin = Kinematics.from_model(model)
    jv = kin.joint_values(q)
    err = 0.0
    for i in range(len(q)):
        cfg = {k: v for k, v in zip(kin.joint_names, jv[i]) if k in u.actuated_joint_names}
        # yourdfpy skips updates within 1e-8 of its cached configuration: move away first
        u.update_cfg({k: v + 1.0 for k, v in cfg.items()})
        u.update_cfg(cfg)
        for li, ln in enumerate(model.link_names):
            err = max(err, float(np.abs(u.get_transform(ln, model.root_link) - T[i, li]).max()))
    return err


def _random_q(model: RobotModel, n: int, seed: int) -> np.ndarray:
    b = model.bounds
    return np.random.default_rng(seed).uniform(b[:, 0], b[:, 1], size=(n, len(b)))


@pytest.mark.parametrize("name", ERD_ROBOTS)
def test_fk_matches_yourdfpy_on_real_robots(erd_model, name):
    model = erd_model(name)
    assert _max_error(model, _random_q(model, 25, seed=1)) < 1e-9


def test_fk_matches_yourdfpy_on_demo_arm(demo_model):
    assert _max_error(demo_model, _random_q(demo_model, 50, seed=2)) < 1e-9


@functools.lru_cache(maxsize=1)
def _demo_model() -> RobotModel:
    from setup_assist.model import load_robot

    return load_robot(Path(__file__).resolve().parents[2] / "robots/demo_arm/urdf/demo_arm.urdf.xacro")


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-np.pi, np.pi), min_size=7, max_size=7))
def test_fk_property_demo_arm(values):
    model = _demo_model()  # not a fixture: hypothesis would print its (large) repr
    b = model.bounds
    q = np.clip(np.array(values), b[:, 0], b[:, 1])[None, :]
    assert _max_error(model, q) < 1e-9


def test_fk_shapes_and_batch_equals_single(demo_model):
    kin = Kinematics.from_model(demo_model)
    q = _random_q(demo_model, 7, 3)
    T = kin.forward(q)
    assert T.shape == (7, len(demo_model.links), 4, 4)
    np.testing.assert_array_equal(kin.forward(q[3]), T[3])
    np.testing.assert_allclose(T[:, :, 3, :], np.tile([0, 0, 0, 1.0], (7, len(demo_model.links), 1)))
    R = T[:, :, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    with pytest.raises(ValueError):
        kin.forward(np.zeros((2, 3)))


def test_mimic_joint_is_derived(demo_model):
    kin = Kinematics.from_model(demo_model)
    q = _random_q(demo_model, 5, 4)
    jv = kin.joint_values(q)
    left = jv[:, kin.joint_names.index("finger_left_joint")]
    right = jv[:, kin.joint_names.index("finger_right_joint")]
    np.testing.assert_array_equal(left, right)  # multiplier 1, offset 0
    assert "finger_right_joint" not in demo_model.active_joint_names


def test_mimic_multiplier_and_offset(tmp_path):
    from setup_assist.model import load_robot

    p = tmp_path / "m.urdf"
    p.write_text(
        """<robot name="m">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><origin xyz="0.1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="j1" multiplier="-2" offset="0.5"/></joint>
  <joint name="j3" type="prismatic"><parent link="c"/><child link="d"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="j2" multiplier="0.5" offset="0.1"/></joint>
</robot>"""
    )
    m = load_robot(p)
    kin = Kinematics.from_model(m)
    jv = kin.joint_values(np.array([[0.3]]))
    # a mimic of a mimic is flattened, as MoveIt does
    np.testing.assert_allclose(jv[0], [0.3, -2 * 0.3 + 0.5, 0.5 * (-2 * 0.3 + 0.5) + 0.1])
    # yourdfpy only follows one level: compare with j3 mimicking j1 directly
    p2 = tmp_path / "m2.urdf"
    p2.write_text(p.read_text().replace('<mimic joint="j2" multiplier="0.5"', '<mimic joint="j1" multiplier="0.5"'))
    assert _max_error(load_robot(p2), np.array([[0.3], [-0.7]])) < 1e-9
