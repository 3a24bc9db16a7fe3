"""Planar and floating joints expanded into single-DOF chains: FK places the child as MoveIt's joint would."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from setup_assist.model import Kinematics
from setup_assist.model.multidof import expand_multi_dof, multi_dof_poses

URDF = """<robot name="cart">
  <link name="base"><collision><geometry><box size="0.4 0.3 0.2"/></geometry></collision></link>
  <link name="arm"/>
  <joint name="lift" type="prismatic"><parent link="base"/><child link="arm"/>
    <origin xyz="0.1 0 0.2"/><axis xyz="0 0 1"/><limit lower="0" upper="0.5" velocity="1" effort="1"/></joint>
  <link name="free_body"/>
  <joint name="float_j" type="floating"><parent link="arm"/><child link="free_body"/><origin xyz="0 0.1 0"/></joint>
</robot>
"""


@pytest.fixture()
def cart(tmp_path):
    from setup_assist.model import load_robot

    p = tmp_path / "cart.urdf"
    p.write_text(URDF)
    return load_robot(p)


def test_planar_virtual_joint_places_the_root(cart):
    m = expand_multi_dof(cart, [("vj", "planar", "odom", "base")])
    assert m.root_link == "odom" and cart.root_link == "base"  # the loaded model is untouched
    assert m.active_joint_names[:3] == ("vj/x", "vj/y", "vj/theta")
    assert m.collision_links == ("base",)
    kin = Kinematics.from_model(m)
    q = m.default_configuration()
    names = m.active_joint_names
    q[names.index("vj/x")], q[names.index("vj/y")], q[names.index("vj/theta")] = 1.5, -0.5, 2.0
    q[names.index("lift")] = 0.3
    T = kin.forward(q)
    Tb = T[m.link_index("base")]
    assert np.allclose(Tb[:3, 3], (1.5, -0.5, 0)) and np.allclose(Tb[:3, :3], Rotation.from_euler("z", 2.0).as_matrix())
    # the rest of the tree moves with it, as in the unexpanded model shifted by the base pose
    q0 = cart.default_configuration()
    q0[cart.active_joint_names.index("lift")] = 0.3
    T0 = Kinematics.from_model(cart).forward(q0)
    assert np.allclose(T[m.link_index("arm")], Tb @ T0[cart.link_index("arm")])
    t, quat = multi_dof_poses(m.multi_dof[0], np.array([[1.5, -0.5, 2.0]]))
    assert np.allclose(t[0], (1.5, -0.5, 0)) and np.allclose(Rotation.from_quat(quat[0]).as_matrix(), Tb[:3, :3])


def test_floating_urdf_joint(cart):
    m = expand_multi_dof(cart, [("float_j", "floating", "", "")])
    assert not m.has_joint("float_j") and m.multi_dof[0].parent == "arm" and m.multi_dof[0].child == "free_body"
    mj = m.multi_dof[0]
    vals = np.array([0.2, -0.3, 0.4, 0.7, -0.4, 1.1])  # x y z yaw pitch roll
    q = m.default_configuration()
    for n, v in zip(mj.variables, vals):
        q[m.active_joint_names.index(n)] = v
    T = Kinematics.from_model(m).forward(q)
    rel = np.linalg.inv(T[m.link_index("arm")]) @ T[m.link_index("free_body")]
    t, quat = multi_dof_poses(mj, vals[None])
    assert np.allclose(rel[:3, 3], np.array([0, 0.1, 0]) + t[0])  # the joint's origin, then the translation
    assert np.allclose(rel[:3, :3], Rotation.from_quat(quat[0]).as_matrix())
    assert np.allclose(rel[:3, :3], Rotation.from_euler("ZYX", vals[3:]).as_matrix())


def test_bad_virtual_joint(cart):
    with pytest.raises(ValueError, match="not the URDF root"):
        expand_multi_dof(cart, [("vj", "planar", "odom", "arm")])
    with pytest.raises(ValueError, match="is a link of the robot"):
        expand_multi_dof(cart, [("vj", "planar", "arm", "base")])
