"""Malformed files become findings with the right id, never a crash (tiny robot, static checks)."""

from __future__ import annotations

import shutil

import pytest
from pkgtools import write_tiny_packages

from setup_assist.runtime import PackageOptions
from setup_assist.validate import ValidateOptions, validate_config

CASES = {
    "kinematics.yaml is a list": ("config/kinematics.yaml", "- a\n- b\n", "kinematics-schema"),
    "joint_limits.yaml is a number": ("config/joint_limits.yaml", "42\n", "joint-limits-schema"),
    "joint_limits is a list": ("config/joint_limits.yaml", "joint_limits: [1, 2]\n", "joint-limits-schema"),
    "limits with bad types": ("config/joint_limits.yaml", "joint_limits:\n  j1:\n  j2: {has_velocity_limits: maybe, max_velocity: x}\n", "joint-limits-schema"),
    "ompl_planning.yaml is a list": ("config/ompl_planning.yaml", "[1, 2]\n", "ompl-schema"),
    "planner config without type": ("config/ompl_planning.yaml", "arm: [1]\nplanner_configs: {X: 3}\n", "ompl-schema"),
    "moveit_controllers.yaml is a string": ("config/moveit_controllers.yaml", "hello\n", "controllers-schema"),
    "controller_names is a string": ("config/moveit_controllers.yaml", "moveit_simple_controller_manager:\n  controller_names: arm\n", "controllers-schema"),
    "ros2_controllers without manager block": ("config/ros2_controllers.yaml", "controller_manager: 5\n", "ros2-controllers-schema"),
    ".setup_assistant without its mapping": (".setup_assistant", "moveit_setup_assistant_config: 5\n", "setup-assistant-schema"),
    ".setup_assistant urdf with bad types": (".setup_assistant", "moveit_setup_assistant_config:\n  urdf: {package: [1], relative_path: 3}\n", "setup-assistant-schema"),
    "SRDF is not XML": ("config/tiny.srdf", "not xml", "srdf-parse"),
    "SRDF value not a number": ("config/tiny.srdf", '<robot name="tiny"><group_state name="h" group="arm"><joint name="j1" value="a"/></group_state></robot>', "srdf-element-skipped"),  # srdfdom skips the joint value
    "SRDF chain of unknown links": ("config/tiny.srdf", '<robot name="tiny"><group name="arm"><chain base_link="x" tip_link="y"/></group></robot>', "srdf-unknown-link"),
    "SRDF subgroup cycle": ("config/tiny.srdf", '<robot name="tiny"><group name="a"><group name="b"/></group><group name="b"><group name="a"/></group></robot>', "srdf-group-cycle"),
    "pilz file is a list": ("config/pilz_cartesian_limits.yaml", "[1]\n", "pilz-schema"),
    "initial position out of bounds": ("config/initial_positions.yaml", "initial_positions: {j1: 9, jx: 0}\n", "initial-positions"),
    "kinematics solver not a string": ("config/kinematics.yaml", "arm:\n  kinematics_solver: 5\n", "kinematics-schema"),
    "kinematics timeout negative": ("config/kinematics.yaml", "arm:\n  kinematics_solver: kdl_kinematics_plugin/KDLKinematicsPlugin\n  kinematics_solver_timeout: -1\n", "kinematics-schema"),
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return write_tiny_packages(tmp_path_factory.mktemp("tiny"))


@pytest.mark.parametrize("name", list(CASES))
def test_malformed_file(tiny, tmp_path, name):
    desc, cfg = tiny
    rel, text, code = CASES[name]
    shutil.copytree(desc, tmp_path / desc.name)
    pkg = tmp_path / cfg.name
    shutil.copytree(cfg, pkg)
    (pkg / rel).write_text(text)
    r = validate_config(pkg, ValidateOptions(package=PackageOptions(environ={}), dynamic=False))
    assert code in r.codes(), [str(f) for f in r.findings]
    assert any(f.code == code and f.path for f in r.findings)


def test_empty_directory_lists_every_missing_file(tmp_path):
    r = validate_config(tmp_path, ValidateOptions(package=PackageOptions(environ={})))
    assert {"kinematics-missing", "joint-limits-missing", "pilz-limits-missing", "srdf-missing", "urdf-missing"} <= r.codes()
    assert r.stages == frozenset({"files"})


def test_tiny_package_is_clean(tiny):
    _, cfg = tiny
    r = validate_config(cfg, ValidateOptions(package=PackageOptions(environ={}), dynamic=True))
    assert r.errors == 0 and r.warnings == 0, [str(f) for f in r.findings]
    assert r.dynamic["arm"].success_rate == 1.0 and len(r.dynamic["arm"].queries) == 11  # 1 named pair + 10 random


def test_relative_mesh_uri_warned(tiny, tmp_path):
    import trimesh

    desc, cfg = tiny
    d2, c2 = tmp_path / desc.name, tmp_path / cfg.name
    shutil.copytree(desc, d2)
    shutil.copytree(cfg, c2)
    (d2 / "meshes").mkdir()
    trimesh.creation.box((0.1, 0.1, 0.1)).export(d2 / "meshes" / "tool.stl")
    x = d2 / "urdf" / "tiny.urdf.xacro"
    x.write_text(x.read_text().replace('<link name="tool"/>', '<link name="tool"><collision><geometry><mesh filename="../meshes/tool.stl"/></geometry></collision></link>'))
    r = validate_config(c2, ValidateOptions(package=PackageOptions(environ={}), dynamic=False))
    f = [x for x in r.findings if x.code == "mesh-uri-relative"]
    # a collision mesh MoveIt cannot load leaves the link's collisions unchecked: unsafe, so an error
    assert f and f[0].severity == "error" and "../meshes/tool.stl" in f[0].message
