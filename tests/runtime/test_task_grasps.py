"""Grasp candidates and the task file, without a robot."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.errors import UsageError
from setup_assist.runtime.scene import SceneObject, pose_matrix
from setup_assist.runtime.task.grasps import grasp_candidates, half_extent, order_by_wrist_turn
from setup_assist.runtime.task.spec import load_task_file


def _obj(kind, size, yaw=0.0, roll=0.0):
    from scipy.spatial.transform import Rotation

    q = Rotation.from_euler("xz", [roll, yaw]).as_quat()
    return SceneObject("o", kind, size, pose_matrix([0.5, 0, 0.3], q))


def test_widths_of_box_cylinder_sphere():
    box = _obj("box", (0.04, 0.06, 0.1))
    g = grasp_candidates(box, np.radians(90))
    top = [x for x in g if x.family == "top"]
    side = [x for x in g if x.family == "side"]
    assert len(top) == 4 and len(side) == 8  # side grasps: the hand either way up
    assert sorted(round(x.width, 6) for x in top) == [0.04, 0.04, 0.06, 0.06]
    assert all(abs(x.engage - 0.05) < 1e-9 for x in top)  # half the height: the approach is vertical
    assert all(np.allclose(x.frame[:3, 2], [0, 0, -1]) for x in top)
    for x in side:  # horizontal approach towards the centre, horizontal closing axis
        assert abs(x.frame[2, 2]) < 1e-9 and abs(x.frame[2, 1]) < 1e-9
        assert np.allclose(x.frame[:3, 3], [0.5, 0, 0.3])
    # a 45 degree box is wider between the fingers; a cylinder lying on its side is long one way
    assert half_extent(_obj("box", (0.04, 0.04, 0.04), yaw=np.pi / 4), np.array([1.0, 0, 0])) == pytest.approx(0.02 * np.sqrt(2))
    lying = _obj("cylinder", (0.02, 0.2), roll=np.pi / 2)
    assert half_extent(lying, np.array([0, 1.0, 0])) == pytest.approx(0.1)
    assert half_extent(lying, np.array([1.0, 0, 0])) == pytest.approx(0.02)
    assert all(x.width == pytest.approx(0.06) for x in grasp_candidates(_obj("sphere", (0.03,)), np.radians(30)))
    with pytest.raises(ValueError):
        half_extent(SceneObject("m", "mesh", (), np.eye(4)), np.array([1.0, 0, 0]))


def test_order_top_first_least_turn_first():
    g = order_by_wrist_turn(grasp_candidates(_obj("cylinder", (0.02, 0.1)), np.radians(30)), np.array([0.0, 1.0, 0.0]))
    assert [x.family for x in g[:12]] == ["top"] * 12
    assert abs(g[0].frame[1, 1]) == pytest.approx(1.0)  # closing along y first


def test_task_file_errors(tmp_path):
    p = tmp_path / "t.yaml"
    p.write_text("pick: box\nplace: [0.1, 0.2]\n")
    with pytest.raises(UsageError, match="place needs x,y,z"):
        load_task_file(p)
    p.write_text("pick: box\nplace: [0.1, 0.2, 0.3]\nlift: [0.2, 0.1]\n")
    with pytest.raises(UsageError, match="lift distance"):
        load_task_file(p)
    p.write_text("pick: box\nplace: [0.1, 0.2, 0.3]\nseed: one\n")
    with pytest.raises(UsageError) as e:
        load_task_file(p)
    assert e.value.line == 3 and "seed" in e.value.message
    p.write_text("pick: box\nplace: [0.1, 0.2, 0.3]\nscene: s.yaml\n")
    spec = load_task_file(p)
    assert spec.scene == str(tmp_path / "s.yaml") and spec.place == (0.1, 0.2, 0.3)
    T = spec.place_pose(pose_matrix([0, 0, 0], [0, 0, np.sin(0.3), np.cos(0.3)]))
    assert np.allclose(T[:3, 3], [0.1, 0.2, 0.3]) and T[0, 1] != 0  # orientation kept


def test_validate_task_needs_dynamic(tmp_path, capsys):
    from setup_assist.cli import main

    assert main(["validate", str(tmp_path), "--task", str(tmp_path / "t.yaml"), "--no-dynamic"]) == 2
    assert "--task is a dynamic check" in capsys.readouterr().err
