"""Package discovery follows moveit_configs_utils' rules; the planning model reads the files right."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from pkgtools import edit, write_tiny_packages

from setup_assist.errors import ConfigPackageError, PlanningError
from setup_assist.runtime import PackageOptions, discover_package, load_planning_model
from setup_assist.runtime.package import require_files, split_xacro_args
from setup_assist.runtime.yamlsrc import parse_yaml_text


def test_panda_package_layout(panda_pkg, panda_erd):
    lay = discover_package(panda_pkg, PackageOptions(package_paths=panda_erd.package_paths))
    assert lay.robot_name == "panda" and "MoveItConfigsBuilder" in lay.robot_name_source
    assert lay.urdf_path == panda_erd.urdf.resolve() or lay.urdf_path.samefile(panda_erd.urdf)
    assert lay.urdf_rule.startswith(".setup_assistant urdf")
    assert lay.srdf_path == panda_pkg.resolve() / "config" / "panda.srdf"
    assert lay.paths["controllers"].name == "moveit_controllers.yaml"  # moveit beats ros2
    assert set(lay.controllers_candidates) == {"moveit", "ros2"}
    assert {"kinematics", "joint_limits", "ompl_planning", "controllers", "ros2_controllers", "pilz_cartesian_limits"} <= set(lay.yaml)
    assert not lay.has_error()


def test_missing_urdf_package_is_reported_and_refused(panda_pkg):
    lay = discover_package(panda_pkg, PackageOptions(environ={}))
    d = [x for x in lay.diagnostics if x.code == "urdf-package-not-found"]
    assert d and "example-robot-data" in d[0].message and d[0].line == 3
    with pytest.raises(ConfigPackageError, match="example-robot-data"):
        require_files(lay)


def test_sibling_package_and_xacro_args(tmp_path):
    desc, cfg = write_tiny_packages(tmp_path)
    pm = load_planning_model(cfg, PackageOptions(environ={}))  # no --package-path: the sibling is found
    assert pm.layout.urdf_path == (desc / "urdf" / "tiny.urdf.xacro").resolve()
    assert pm.layout.xacro_args == {"length": "0.4"}
    j2 = pm.model.joint("j2")
    assert np.isclose(j2.origin[2, 3], 0.4)  # xacro arg from .setup_assistant applied
    pm2 = load_planning_model(cfg, PackageOptions(environ={}, xacro_args={"length": "0.7"}))
    assert np.isclose(pm2.model.joint("j2").origin[2, 3], 0.7)  # --xacro-arg overrides it


def test_modified_urdf_xacro_wins_then_fallback(tmp_path):
    desc, cfg = write_tiny_packages(tmp_path)
    # MSA's modified URDF, config/<robot>.urdf.xacro, is preferred over .setup_assistant
    (cfg / "config" / "tiny.urdf.xacro").write_text(
        (desc / "urdf" / "tiny.urdf.xacro").read_text().replace('default="0.5"', 'default="0.3"')
    )
    lay = discover_package(cfg, PackageOptions(environ={}))
    assert lay.urdf_rule == "config/tiny.urdf.xacro"
    # without it and without .setup_assistant's urdf entry: config/<robot>.urdf
    (cfg / "config" / "tiny.urdf.xacro").unlink()
    edit(cfg / ".setup_assistant", "  urdf:\n    package: tiny_description\n    relative_path: urdf/tiny.urdf.xacro\n", "")
    shutil.copy(desc / "urdf" / "tiny.urdf.xacro", cfg / "config" / "tiny.urdf")
    lay = discover_package(cfg, PackageOptions(environ={}))
    assert lay.urdf_rule == "fallback config/tiny.urdf"


def test_controllers_precedence(tmp_path):
    _, cfg = write_tiny_packages(tmp_path)
    c = cfg / "config"
    shutil.copy(c / "moveit_controllers.yaml", c / "tiny_controllers.yaml")
    assert discover_package(cfg).paths["controllers"].name == "moveit_controllers.yaml"
    (c / "moveit_controllers.yaml").rename(c / "moveit2_controllers.yaml")
    assert discover_package(cfg).paths["controllers"].name == "moveit2_controllers.yaml"
    (c / "moveit2_controllers.yaml").rename(c / "gripper_controllers.yaml")
    assert discover_package(cfg).paths["controllers"].name == "tiny_controllers.yaml"  # <robot>_controllers
    (c / "tiny_controllers.yaml").unlink()
    lay = discover_package(cfg)
    assert any(d.code == "controllers-ambiguous" for d in lay.diagnostics)  # gripper + ros2: MoveIt raises
    (c / "gripper_controllers.yaml").unlink()
    lay = discover_package(cfg)  # only ros2_controllers.yaml left: MoveIt would load it as its own
    assert any(d.code == "controllers-wrong-file" for d in lay.diagnostics)


def test_required_files(tmp_path):
    _, cfg = write_tiny_packages(tmp_path)
    (cfg / "config" / "kinematics.yaml").unlink()
    lay = discover_package(cfg)
    assert any(d.code == "kinematics-missing" and d.severity == "error" for d in lay.diagnostics)
    with pytest.raises(ConfigPackageError, match="kinematics"):
        require_files(lay)
    with pytest.raises(ConfigPackageError, match="not a directory"):
        discover_package(tmp_path / "nope")


def test_planning_model_contents(panda_pm):
    pm = panda_pm
    assert set(pm.groups) == {"arm", "hand", "arm_and_hand"}
    arm = pm.group("arm")
    assert arm.variables == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert pm.group("hand").variables == ("panda_finger_joint1",)  # finger_joint2 is mimic + passive
    assert pm.group("arm_and_hand").variables == (*arm.variables, "panda_finger_joint1")
    assert arm.tip_link == "panda_link8"  # end effector's parent_link on parent_group arm
    # ACM: 55 pairs of the 11 collision links, 34 disabled in the SRDF (plus 1 with a geometry-less link? no)
    assert len(pm.enabled_pairs) + len(pm.allowed) == 55
    assert ("panda_link0", "panda_link1") in pm.allowed and ("panda_link0", "panda_link5") in pm.enabled_pairs
    lim = pm.limits
    assert lim.velocity_scaling == 0.5 and lim.acceleration_scaling == 0.5
    assert np.allclose(lim.acceleration[:7], [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0])
    assert pm.kinematics["arm"].timeout == 0.05
    assert pm.group_planners["arm"].planner_configs == ("RRTConnect", "RRT", "KPIECE", "PRM")
    q = pm.named_state("arm", "ready")
    assert np.isclose(q[1], -0.785) and q[7] == 0.0
    q = pm.named_state("arm", "default")  # a state of arm_and_hand covering arm's joints
    assert np.isclose(q[7], 0.001)
    with pytest.raises(PlanningError, match="poses of the group: extended, left, ready"):
        pm.named_state("arm", "nope")
    with pytest.raises(PlanningError, match="groups: arm, arm_and_hand, hand"):
        pm.group("legs")


def test_acm_order_and_contradictions(tmp_path):
    from setup_assist.runtime.robot import compute_acm
    from setup_assist.srdf import parse_srdf

    _, cfg = write_tiny_packages(tmp_path)
    pm = load_planning_model(cfg)
    srdf_text = (cfg / "config" / "tiny.srdf").read_text().replace(
        "</robot>",
        '    <enable_collisions link1="link1" link2="link2" reason="User"/>\n'
        '    <disable_collisions link1="link1" link2="base_link" reason="Adjacent"/>\n'
        '    <disable_default_collisions link="link2"/>\n</robot>',
    )
    s = parse_srdf("t.srdf", text=srdf_text)
    allowed, enabled, diags = compute_acm(pm.model, s)
    # disable_collisions wins over enable_collisions; disable_default_collisions allows link2 with all
    assert ("link1", "link2") in allowed and ("base_link", "link2") in allowed and enabled == ()
    codes = {d.code for d in diags}
    assert {"acm-duplicate", "acm-contradiction"} <= codes


def test_yaml_lines_and_duplicates():
    d = parse_yaml_text("a:\n  b: 1\n  c:\n    - x\n    - y\n  b: 2\n", "t.yaml")
    assert d.data == {"a": {"b": 2, "c": ["x", "y"]}}
    assert d.line("a", "c", 1) == 5 and d.line("a", "zzz") == 1
    assert d.duplicates == ((("a", "b"), 6),)
    with pytest.raises(ConfigPackageError) as e:
        parse_yaml_text("a: [1, 2\nb: 3\n", "bad.yaml")
    assert e.value.line is not None and e.value.path == "bad.yaml"


def test_split_xacro_args():
    assert split_xacro_args("a:=1  b:=x:=y bad") == {"a": "1", "b": "x:=y"}


def test_launch_chains_read_statically(tmp_path):
    from setup_assist.runtime.launchfiles import read_launch_dir, read_launch_file

    src = '''
import os
from moveit_configs_utils import MoveItConfigsBuilder as B  # noqa
cfg = (
    MoveItConfigsBuilder("r", package_name="r_moveit_config")
    .robot_description(file_path=os.path.join("config", "r.urdf.xacro"), mappings={"a": "1", "b": LaunchConfiguration("b")})
    .robot_description_semantic("config/r.srdf.xacro", {"prefix": "x_"})
    .planning_pipelines(pipelines=["ompl", "pilz_industrial_motion_planner"])
    .to_moveit_configs()
)
other = MoveItConfigsBuilder("q").joint_limits(file_path=some_variable).to_moveit_configs()
'''
    calls, err = read_launch_file(tmp_path / "x.launch.py", text=src)
    assert err is None and len(calls) == 2
    a, b = calls
    assert (a.robot_name, a.package_name, a.effective_package) == ("r", "r_moveit_config", "r_moveit_config")
    assert a.files == {"urdf": ("config/r.urdf.xacro", 6), "srdf": ("config/r.srdf.xacro", 7)}
    assert a.mappings == {"urdf": {"a": "1"}, "srdf": {"prefix": "x_"}}
    assert a.pipelines == ("ompl", "pilz_industrial_motion_planner")
    assert a.unresolved == ("robot_description.mappings['b']",)
    assert b.effective_package == "q_moveit_config" and b.files == {} and b.unresolved == ("joint_limits.file_path",)
    # demo.launch.py is read first; a file that is not Python is reported, not run
    (tmp_path / "launch").mkdir()
    (tmp_path / "launch" / "a.launch.py").write_text('MoveItConfigsBuilder("a")\n')
    (tmp_path / "launch" / "demo.launch.py").write_text('MoveItConfigsBuilder("demo")\n')
    (tmp_path / "launch" / "bad.launch.py").write_text("import (\n")
    calls, bad = read_launch_dir(tmp_path)
    assert [c.robot_name for c in calls] == ["demo", "a"]
    assert [p.name for p, _ in bad] == ["bad.launch.py"] and "SyntaxError" in bad[0][1]


def test_launch_for_another_package_is_not_used(tmp_path):
    root = tmp_path / "mine_moveit_config"
    (root / "launch").mkdir(parents=True)
    (root / "config").mkdir()
    (root / "package.xml").write_text("<package><name>mine_moveit_config</name></package>")
    (root / "launch" / "demo.launch.py").write_text(
        'MoveItConfigsBuilder("x", package_name="theirs_moveit_config").robot_description_semantic(file_path="config/x.srdf")\n'
    )
    lay = discover_package(root, PackageOptions(environ={}))
    assert any(d.code == "launch-other-package" for d in lay.diagnostics)
    assert lay.launch_calls == () and "srdf" not in lay.sources
