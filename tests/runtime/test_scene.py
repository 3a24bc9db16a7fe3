"""World obstacles from MoveIt's .scene format and from YAML."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.errors import PlanningError, UsageError
from setup_assist.runtime.scene import load_scene, parse_scene_text, pose_matrix, resolve_frames

NEW_FORMAT = """my scene
* table
0.5 0 0.2
0 0 0 1
2
box
1.0 0.6 0.04
0 0 0
0 0 0 1
0.5 0.5 0.5 1
cylinder
0.02 0.4
0.4 0.25 -0.2
0 0 0.7071068 0.7071068
0 0 0 0
1
corner
0.5 0.3 0
0 0 0 1
* ball
0 0 0
0 0 0 1
1
sphere
0.1
0.3 -0.3 0.6
0 0 0 1
0 0 0 0
0
* tri
0 0 0
0 0 0 1
1
mesh
4 4
0 0 0
0.1 0 0
0 0.1 0
0 0 0.1
0 1 2
0 1 3
0 2 3
1 2 3
1 1 1
0 0 0 1
0 0 0 0
0
.
"""

OLD_FORMAT = """old
* box1
1
box
0.1 0.2 0.3
1 2 3
0 0 0 1
0 0 0 0
.
"""


def test_new_format():
    objs = parse_scene_text(NEW_FORMAT, "s.scene")
    assert [o.name for o in objs] == ["table/0", "table/1", "ball", "tri"]
    assert objs[0].kind == "box" and objs[0].size == (1.0, 0.6, 0.04)
    assert np.allclose(objs[0].pose[:3, 3], (0.5, 0, 0.2))
    cyl = objs[1]
    assert cyl.kind == "cylinder" and cyl.size == (0.02, 0.4)
    assert np.allclose(cyl.pose[:3, 3], (0.9, 0.25, 0.0))  # object pose ∘ shape pose
    assert np.allclose(cyl.pose[:3, :3] @ (1, 0, 0), (0, 1, 0), atol=1e-6)  # 90° about z
    assert objs[2].size == (0.1,) and np.allclose(objs[2].pose[:3, 3], (0.3, -0.3, 0.6))
    tri = objs[3]
    assert tri.kind == "mesh" and tri.vertices.shape == (4, 3) and tri.faces.shape == (4, 3)
    assert np.allclose(tri.pose[:3, 3], (1, 1, 1))


def test_old_format_has_no_object_pose():
    (o,) = parse_scene_text(OLD_FORMAT, "o.scene")
    assert o.name == "box1" and np.allclose(o.pose[:3, 3], (1, 2, 3))


@pytest.mark.parametrize(
    "text, match, line",
    [
        ("s\n* a\n0 0 0\n0 0 0 1\n1\nbox\n1 x 2\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n.\n", "expected a number for box dimension", 7),
        ("s\n* a\n0 0 0\n0 0 0 1\n1\ntorus\n1\n", "unknown shape type 'torus'", 6),
        ("s\n* a\n0 0 0\n0 0 0 1\n1\nbox\n1 1 1\n0 0 0\n0 0 0 0\n0 0 0 0\n0\n.\n", "zero length", 9),
        ("s\n* a\n0 0 0\n0 0 0 1\n1\nsphere\n-1\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n.\n", "dimensions must be positive", 6),
        ("s\n* a\n0 0 0\n0 0 0 1\n1\nsphere\n1\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n", "does not end with a '.'", None),
    ],
)
def test_scene_errors_have_lines(text, match, line):
    with pytest.raises(UsageError, match=match) as e:
        parse_scene_text(text, "bad.scene")
    assert e.value.path == "bad.scene"
    if line is not None:
        assert e.value.line == line


def test_yaml_scene_and_frames(tmp_path, panda_pm):
    import trimesh

    trimesh.creation.box((0.1, 0.1, 0.1)).export(tmp_path / "part.stl")
    f = tmp_path / "scene.yaml"
    f.write_text(
        "- name: table\n  type: box\n  size: [1.0, 0.6, 0.02]\n  pose: [0.5, 0, 0.3, 0, 0, 0, 1]\n"
        "- name: part\n  type: mesh\n  mesh: part.stl\n  scale: 0.5\n  pose: {position: [0.4, 0.1, 0.5]}\n"
        "- name: cam\n  type: sphere\n  size: [0.03]\n  frame: panda_hand\n  pose: [0, 0, 0.1]\n"
    )
    objs = load_scene(f)
    assert [o.name for o in objs] == ["table", "part", "cam"]
    assert np.isclose(np.ptp(objs[1].vertices[:, 0]), 0.05)  # scaled
    q = panda_pm.named_state("arm", "ready")
    res = resolve_frames(objs, panda_pm.model, q, ("world", "panda_link0"))
    hand = panda_pm.kin.forward(q)[panda_pm.model.link_index("panda_hand")]
    assert np.allclose(res[2].pose, hand @ pose_matrix((0, 0, 0.1), (0, 0, 0, 1)))
    assert np.allclose(res[0].pose, objs[0].pose)
    bad = [objs[0].__class__("x", "box", (1, 1, 1), np.eye(4), "nowhere")]
    with pytest.raises(PlanningError, match="frame 'nowhere'"):
        resolve_frames(bad, panda_pm.model, q, ("world",))


@pytest.mark.parametrize(
    "text, match",
    [
        ("- name: a\n  type: cone\n  size: [1, 1]\n", "type must be one of"),
        ("- name: a\n  type: box\n  size: [1, 1]\n", "needs 3 dimension"),
        ("- name: a\n  type: box\n  size: [1, 1, 1]\n- name: a\n  type: sphere\n  size: [1]\n", "two scene objects are called 'a'"),
        ("- name: a\n  type: box\n  size: [1, 1, 1]\n  pose: [1, 2]\n", "pose must be"),
        ("objects: 3\n", "must be a list"),
    ],
)
def test_yaml_scene_errors(tmp_path, text, match):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(UsageError, match=match):
        load_scene(f)
