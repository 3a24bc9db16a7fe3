"""Loading: xacro args, package lookup, URI forms, scales, geometry records, corpus coverage."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from setup_assist import corpus
from setup_assist.cli import main
from setup_assist.errors import ModelLoadError
from setup_assist.model import LoadOptions, PackageMap, load_robot
from setup_assist.model.meshes import mesh_candidates

DEMO_COLLISION_LINKS = {
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "gripper_base",
    "finger_left_link",
    "finger_right_link",
}


def test_demo_arm_with_gripper(demo_model):
    m = demo_model
    assert m.name == "demo_arm" and m.root_link == "base_link"
    assert set(m.collision_links) == DEMO_COLLISION_LINKS
    assert {ln.name for ln in m.links if not ln.has_collision} == {"camera_link", "tool0", "tcp"}
    assert [d.code for d in m.diagnostics if d.severity == "warning"] == ["link-visual-only"]
    assert len(m.link("forearm_link").collisions) == 2
    kinds = {c.kind for ln in m.links for c in ln.collisions}
    assert kinds == {"box", "cylinder", "sphere", "mesh"}
    types = {j.type for j in m.joints}
    assert types == {"revolute", "continuous", "prismatic", "fixed"}
    assert m.joint("finger_right_joint").mimic.joint == "finger_left_joint"
    # soft limits intersect hard limits
    j2 = m.joint("joint_2")
    lo, hi = j2.limit.bounds
    assert j2.limit.lower < lo and hi < j2.limit.upper
    assert tuple(m.bounds[m.active_joint_names.index("joint_2")]) == (lo, hi)
    # continuous joint sampled in [-pi, pi]
    assert tuple(m.bounds[m.active_joint_names.index("joint_6")]) == (-np.pi, np.pi)


def test_demo_arm_scales_and_uri_forms(demo_model):
    upper = demo_model.link("upper_arm_link").collisions[0]
    assert upper.scale == (0.001, 0.001, 0.001)
    assert np.abs(upper.mesh.vertices).max() < 1.0  # millimetres scaled to metres
    left, right = (demo_model.link(n).collisions[0] for n in ("finger_left_link", "finger_right_link"))
    assert right.scale[1] < 0
    np.testing.assert_allclose(right.mesh.vertices[:, 1], -left.mesh.vertices[:, 1])
    import trimesh

    for c in (left, right):  # mirroring keeps outward normals (positive volume)
        assert trimesh.Trimesh(c.mesh.vertices, c.mesh.faces, process=False).volume > 0
    uris = {c.mesh_uri for ln in demo_model.links for c in ln.collisions if c.kind == "mesh"}
    assert all(u.startswith("package://demo_arm_description/") for u in uris)


def test_relative_and_file_mesh_uris_load(tmp_path, demo_model):
    import shutil

    (tmp_path / "urdf").mkdir()
    (tmp_path / "meshes").mkdir()
    src = demo_model.link("finger_left_link").collisions[0].mesh_path
    shutil.copy(src, tmp_path / "meshes" / "f.stl")
    p = tmp_path / "urdf" / "r.urdf"
    p.write_text(
        f"""<robot name="r">
  <link name="a"><collision><geometry><mesh filename="../meshes/f.stl"/></geometry></collision></link>
  <link name="b"><collision><geometry><mesh filename="file://{tmp_path}/meshes/f.stl" scale="2 2 2"/></geometry></collision></link>
  <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
</robot>"""
    )
    m = load_robot(p)
    a, b = (m.link(n).collisions[0] for n in "ab")
    assert a.mesh_path == b.mesh_path == str((tmp_path / "meshes" / "f.stl").resolve())
    np.testing.assert_allclose(b.mesh.vertices, 2 * a.mesh.vertices)


def test_demo_arm_without_gripper(demo_xacro):
    m = load_robot(demo_xacro, LoadOptions(xacro_args={"with_gripper": "false"}))
    assert "gripper_base" not in m.link_names and not m.mimic_joints
    assert len(m.active_joints) == 6


def test_demo_arm_prefix(demo_xacro):
    m = load_robot(demo_xacro, LoadOptions(xacro_args={"prefix": "left_"}))
    assert all(n.startswith("left_") for n in m.link_names)
    assert m.joint("left_finger_right_joint").mimic.joint == "left_finger_left_joint"


def test_package_uri_forms(tmp_path):
    pkg = tmp_path / "src" / "p"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>p</name></package>")
    packages = PackageMap.from_options([str(tmp_path / "src")], environ={})
    base = tmp_path / "urdf"
    assert mesh_candidates("package://p/meshes/a.stl", base, packages)[0] == pkg / "meshes" / "a.stl"
    assert mesh_candidates("package:///p/meshes/a.stl", base, packages)[0] == pkg / "meshes" / "a.stl"
    assert mesh_candidates("file:///abs/a.stl", base, packages) == [Path("/abs/a.stl")]
    assert mesh_candidates("a.stl", base, packages) == [base / "a.stl"]


def test_ros_package_path_and_ament_prefix(tmp_path):
    pkg = tmp_path / "ws" / "deep" / "p1"
    pkg.mkdir(parents=True)
    (pkg / "package.xml").write_text("<package format='3'>\n  <name>p1</name>\n</package>")
    share = tmp_path / "install" / "share" / "p2"
    share.mkdir(parents=True)
    env = {"ROS_PACKAGE_PATH": str(tmp_path / "ws"), "AMENT_PREFIX_PATH": str(tmp_path / "install")}
    pm = PackageMap.from_options([], environ=env)
    assert pm.find("p1") == pkg.resolve() and pm.find("p2") == share.resolve() and pm.find("p3") is None
    assert str(tmp_path / "ws") in " ".join(pm.searched("p3"))


def test_explicit_package_path_wins(tmp_path):
    a = tmp_path / "a"
    a.mkdir()
    pm = PackageMap.from_options([f"mypkg={a}"], environ={})
    assert pm.find("mypkg") == a.resolve()


def test_several_collision_elements_per_link(erd_model):
    m = erd_model("panda_collision")
    counts = [len(ln.collisions) for ln in m.links]
    assert max(counts) >= 3
    assert {c.kind for ln in m.links for c in ln.collisions} >= {"cylinder", "sphere"}


def test_inspect_json_keys(demo_xacro, capsys):
    assert main(["inspect", str(demo_xacro), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for k in ("robot_name", "links", "joints", "active_joints", "collision_links", "diagnostics"):
        assert k in data
    assert data["robot_name"] == "demo_arm"
    assert {"name", "type", "parent", "child"} <= set(data["joints"][0])
    assert set(data["collision_links"]) == DEMO_COLLISION_LINKS


def test_inspect_text_and_xacro_arg(demo_xacro, capsys):
    assert main(["inspect", str(demo_xacro), "--xacro-arg", "with_gripper:=false"]) == 0
    out = capsys.readouterr().out
    assert "robot demo_arm" in out and "gripper_base" not in out and "link-visual-only" in out


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and "setup-assist" in capsys.readouterr().out


#: URDFs of example-robot-data that are broken in the file itself, and why.
ERD_BROKEN = {
    "ur3.urdf": "no <link>",  # an empty <robot> (xacro output without its arguments)
    "alex_psyonic_hands.urdf": "mimics joint 'index_q1', which does not exist",
}


@pytest.mark.slow
def test_every_erd_urdf_loads_or_fails_clearly(erd_share):
    urdfs = corpus.all_urdfs()
    assert len(urdfs) > 50
    failures = {}
    for u in urdfs:
        try:
            m = load_robot(u, LoadOptions(package_paths=(str(erd_share),)))
            assert m.links
        except ModelLoadError as e:
            assert e.path and str(u) in e.path and e.line
            failures[u.name] = e.message
    assert set(failures) == set(ERD_BROKEN), failures
    for name, needle in ERD_BROKEN.items():
        assert needle in failures[name]


def test_talos_mimic_on_fixed_joint_is_a_diagnostic(erd_model):
    m = erd_model("talos")
    assert any(d.code == "mimic-ignored" for d in m.diagnostics)
    assert len(m.collision_links) > 30
