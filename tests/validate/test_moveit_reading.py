"""Reading a package as MoveIt does, on small packages built in the test (tiny 2-joint robot).

Launch-given paths and mappings (a launch file of our own, read with ``ast``, never run), a
``.srdf.xacro``, a nameless virtual joint (srdfdom skips it; every later check still runs),
initial positions as the start state, duplicate YAML keys, random-walk queries over ±2π joints.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))

from pkgtools import TINY_SRDF, write_tiny_packages  # noqa: E402

from setup_assist.cli import main  # noqa: E402
from setup_assist.runtime.package import PackageOptions, discover_package, load_layout_srdf  # noqa: E402
from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config  # noqa: E402

NO_ENV = PackageOptions(environ={})


@pytest.fixture()
def tiny(tmp_path):
    desc, cfg = write_tiny_packages(tmp_path)
    return desc, cfg


def _validate(cfg: Path, *, dynamic: bool = False, options: PackageOptions = NO_ENV, queries: int = 4):
    return validate_config(cfg, ValidateOptions(package=options, dynamic=dynamic, dynamic_options=DynamicOptions(queries=queries, time=1.0)))


# --- launch files -----------------------------------------------------------------------------

LAUNCH = """
import os
from launch.substitutions import LaunchConfiguration
from moveit_configs_utils import MoveItConfigsBuilder

open("{marker}", "w").write("executed")  # would be written if the launch file were run

def generate_launch_description():
    builder = MoveItConfigsBuilder("tiny", package_name="tiny_moveit_config")
    builder.robot_description(
        file_path=os.path.join("config", "robot.urdf.xacro"),
        mappings={{"length": "0.3", "hw": LaunchConfiguration("hw")}},
    )
    builder = builder.robot_description_semantic(file_path="config/semantic/tiny_custom.srdf")
    cfg = builder.trajectory_execution(file_path="config/my_controllers.yaml").joint_limits(
        file_path="config/limits/hard_joint_limits.yaml"
    ).to_moveit_configs()
    return cfg
"""


def _launch_package(desc: Path, cfg: Path, marker: Path) -> None:
    """Move the files to names only the launch file gives (the URDF into the config package)."""
    (cfg / "launch").mkdir()
    (cfg / "launch" / "demo.launch.py").write_text(LAUNCH.format(marker=marker))
    (cfg / "config" / "robot.urdf.xacro").write_text((desc / "urdf" / "tiny.urdf.xacro").read_text())
    (cfg / "config" / "semantic").mkdir()
    shutil.move(cfg / "config" / "tiny.srdf", cfg / "config" / "semantic" / "tiny_custom.srdf")
    shutil.move(cfg / "config" / "moveit_controllers.yaml", cfg / "config" / "my_controllers.yaml")
    (cfg / "config" / "limits").mkdir()
    shutil.move(cfg / "config" / "joint_limits.yaml", cfg / "config" / "limits" / "hard_joint_limits.yaml")
    (cfg / ".setup_assistant").unlink()


def test_launch_given_paths_and_mappings(tiny, tmp_path):
    desc, cfg = tiny
    marker = tmp_path / "executed.txt"
    _launch_package(desc, cfg, marker)
    lay = discover_package(cfg, NO_ENV)
    assert lay.robot_name == "tiny"
    assert lay.urdf_path == cfg / "config" / "robot.urdf.xacro"
    assert lay.srdf_path == cfg / "config" / "semantic" / "tiny_custom.srdf"
    assert lay.paths["controllers"] == cfg / "config" / "my_controllers.yaml"
    assert lay.paths["joint_limits"] == cfg / "config" / "limits" / "hard_joint_limits.yaml"
    assert lay.xacro_args == {"length": "0.3"}  # literal mappings; the LaunchConfiguration is unknown
    for role in ("urdf", "srdf", "controllers", "joint_limits"):
        assert lay.sources[role].startswith("launch/demo.launch.py:"), (role, lay.sources)
    assert lay.sources["urdf"] == "launch/demo.launch.py:10"  # the line of .robot_description(
    r = _validate(cfg, dynamic=True, queries=2)
    assert not marker.exists(), "the launch file was executed"
    assert r.errors == 0, [str(f) for f in r.findings]
    assert {"urdf", "srdf", "model", "collision", "dynamic"} <= r.stages
    unresolved = [f for f in r.findings if f.code == "launch-unresolved"]
    assert len(unresolved) == 1 and "'hw'" in unresolved[0].message and unresolved[0].severity == "info"
    sa = [f for f in r.findings if f.code == "setup-assistant-missing"]
    assert sa and sa[0].severity == "info"  # the launch file names both URDF and SRDF
    # the mapping really reached xacro: link1 is 0.3 long
    from setup_assist.runtime.robot import load_robot_for_layout

    assert 'size="0.05 0.05 0.3"' in load_robot_for_layout(lay, load_meshes=False).urdf_xml  # not the default 0.5


def test_launch_file_missing_target_and_escape(tiny, tmp_path):
    desc, cfg = tiny
    (cfg / "launch").mkdir()
    (cfg / "launch" / "demo.launch.py").write_text(
        'MoveItConfigsBuilder("tiny").robot_description_semantic(file_path="config/nope.srdf")'
        '.robot_description_kinematics(file_path="../../etc/kinematics.yaml")\n'
    )
    (cfg / "launch" / "broken.launch.py").write_text("def (:\n")
    r = _validate(cfg)
    by = {f.code: f for f in r.findings}
    assert by["srdf-missing"].severity == "error" and "config/nope.srdf" in by["srdf-missing"].message
    assert by["srdf-missing"].path.endswith("demo.launch.py") and by["srdf-missing"].line == 1
    assert "outside the package" in by["kinematics-missing"].message  # never read outside the package
    assert by["launch-unreadable"].severity == "info" and by["launch-unreadable"].path.endswith("broken.launch.py")


def test_override_flags(tiny, tmp_path, capsys):
    desc, cfg = tiny
    other = tmp_path / "elsewhere"
    other.mkdir()
    shutil.move(cfg / "config" / "tiny.srdf", other / "tiny.srdf")
    shutil.move(cfg / "config" / "moveit_controllers.yaml", other / "ctl.yaml")
    r = _validate(cfg)
    assert "srdf-missing" in r.codes()
    r = _validate(cfg, options=PackageOptions(environ={}, srdf=other / "tiny.srdf", controllers=other / "ctl.yaml"))
    assert r.errors == 0 and r.sources["srdf"] == "--srdf" and r.sources["controllers"] == "--controllers", [str(f) for f in r.findings]
    assert main(["validate", str(cfg), "--no-dynamic", "-q", "--srdf", str(other / "tiny.srdf"), "--controllers", str(other / "ctl.yaml")]) == 0
    assert main(["validate", str(cfg), "--no-dynamic", "-q", "--srdf", str(other / "missing.srdf")]) == 2
    assert "--srdf" in capsys.readouterr().err
    assert main(["plan", str(cfg), "--group", "arm", "--goal", "bent", "-q", "--srdf", str(other / "tiny.srdf")]) == 0


# --- SRDF as xacro ----------------------------------------------------------------------------

SRDF_XACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="tiny">
  <xacro:include filename="$(find tiny_moveit_config)/config/arm.xacro"/>
  <xacro:arm prefix=""/>
  <virtual_joint name="virtual_joint" type="fixed" parent_frame="world" child_link="base_link"/>
  <disable_collisions link1="base_link" link2="link1" reason="Adjacent"/>
  <disable_collisions link1="link1" link2="link2" reason="Adjacent"/>
</robot>
"""
ARM_XACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="tiny">
  <xacro:macro name="arm" params="prefix">
    <group name="${prefix}arm"><chain base_link="base_link" tip_link="tool"/></group>
    <group_state name="home" group="${prefix}arm"><joint name="j1" value="0"/><joint name="j2" value="0"/></group_state>
    <group_state name="bent" group="${prefix}arm"><joint name="j1" value="1.0"/><joint name="j2" value="1.2"/></group_state>
  </xacro:macro>
</robot>
"""


def test_srdf_xacro_is_expanded(tiny, tmp_path, capsys):
    desc, cfg = tiny
    (cfg / "config" / "tiny.srdf").unlink()
    (cfg / "config" / "tiny.srdf.xacro").write_text(SRDF_XACRO)
    (cfg / "config" / "arm.xacro").write_text(ARM_XACRO)
    sa = cfg / ".setup_assistant"
    sa.write_text(sa.read_text().replace("config/tiny.srdf", "config/tiny.srdf.xacro"))
    lay = discover_package(cfg, NO_ENV)
    s = load_layout_srdf(lay)
    assert [g.name for g in s.groups] == ["arm"] and {x.name for x in s.group_states} == {"home", "bent"}
    assert s.groups[0].line is None  # lines of expanded text are not the file's
    r = _validate(cfg, dynamic=True, queries=2)
    assert r.errors == 0 and r.warnings == 0, [str(f) for f in r.findings]
    assert r.dynamic["arm"].success_rate == 1.0
    # plan and audit read it too
    assert main(["plan", str(cfg), "--group", "arm", "--start", "home", "--goal", "bent", "-q"]) == 0
    rc = main(["audit", str(desc / "urdf" / "tiny.urdf.xacro"), str(cfg), "--samples", "200", "--budget-s", "1", "--jobs", "1"])
    out = capsys.readouterr()
    assert rc == 0 and "2 entries:" in out.out, out.err


# --- what srdfdom tolerates ---------------------------------------------------------------------

LENIENT_SRDF = """<?xml version="1.0"?>
<robot name="tiny">
  <group name="arm"><chain base_link="base_link" tip_link="tool"/><passive_joint name="j2"/></group>
  <group_state name="home" group="arm"><joint name="j1" value="0"/><joint name="j2" value="0"/></group_state>
  <virtual_joint type="fixed" parent_frame="world" child_link="base_link"/>
  <rotor_params/>
  <disable_collisions link1="base_link" link2="link1" reason="Adjacent"/>
  <disable_collisions link1="link1" link2="link2" reason="Adjacent"/>
  <disable_collisions link1="link1"/>
NEVER
</robot>
"""


def test_nameless_virtual_joint_and_other_tolerated_elements(tiny, capsys):
    desc, cfg = tiny
    never = "".join('  <disable_collisions link1="base_link" link2="link2" reason="Never"/>\n' for _ in range(1))
    (cfg / "config" / "tiny.srdf").write_text(LENIENT_SRDF.replace("NEVER\n", never))
    r = _validate(cfg, dynamic=True, queries=2)
    skipped = [f for f in r.findings if f.code == "srdf-element-skipped"]
    assert {f.message.split(" is skipped")[0] for f in skipped} == {"<virtual_joint>", "<disable_collisions>"}
    assert all(f.severity == "warning" and f.line for f in skipped)
    unknown = {f.message.split(">")[0] + ">" for f in r.findings if f.code == "srdf-unknown-element"}
    assert unknown == {"<group/passive_joint>", "<rotor_params>"}
    # every later check still ran: model, collision, dynamic
    assert {"srdf", "model", "collision", "dynamic"} <= r.stages
    assert r.errors == 0, [str(f) for f in r.findings]
    assert r.dynamic["arm"].success_rate == 1.0
    # plan and audit do not refuse it (audit audits the valid entries)
    assert main(["plan", str(cfg), "--group", "arm", "--goal", "home", "-q"]) == 0
    rc = main(["audit", str(desc / "urdf" / "tiny.urdf.xacro"), str(cfg / "config" / "tiny.srdf"), "--samples", "200", "--budget-s", "1", "--jobs", "1"])
    out = capsys.readouterr()
    assert rc in (0, 1) and "3 entries:" in out.out, out.err
    assert "<virtual_joint> is skipped" in out.err


def test_audit_ten_never_entries_with_a_nameless_virtual_joint(tiny, tmp_path, capsys):
    """The case of the issue: audit exited 2 on an SRDF with 10 valid Never entries."""
    desc, cfg = tiny
    pairs = [("base_link", "link2")] * 10
    body = "".join(f'  <disable_collisions link1="{a}" link2="{b}" reason="Never"/>\n' for a, b in pairs)
    srdf = tmp_path / "x.srdf"
    srdf.write_text(f'<robot name="tiny">\n  <virtual_joint type="fixed" parent_frame="world" child_link="base_link"/>\n{body}</robot>\n')
    rc = main(["audit", str(desc / "urdf" / "tiny.urdf.xacro"), str(srdf), "--samples", "200", "--budget-s", "1", "--jobs", "1"])
    out = capsys.readouterr()
    assert rc != 2, out.err
    assert "entries:" in out.out


# --- start state ------------------------------------------------------------------------------

ROS2_CONTROL = """
  <ros2_control name="Fake" type="system">
    <hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="j1"><command_interface name="position"/>
      <state_interface name="position"><param name="initial_value">0.7</param></state_interface>
      <state_interface name="velocity"><param name="initial_value">5.0</param></state_interface>
    </joint>
  </ros2_control>
</robot>"""


def test_initial_positions_are_the_start_state(tiny, tmp_path):
    from setup_assist.runtime.robot import build_planning_model

    desc, cfg = tiny
    # 1. no initial positions: MoveIt's default state
    pm = build_planning_model(discover_package(cfg, NO_ENV), load_meshes=False)
    assert pm.initial.source.startswith("MoveIt's default state") and np.allclose(pm.start_state(), 0.0)
    # 2. config/initial_positions.yaml
    (cfg / "config" / "initial_positions.yaml").write_text("initial_positions:\n  j1: 0.25\n  j2: -0.5\n")
    pm = build_planning_model(discover_package(cfg, NO_ENV), load_meshes=False)
    assert pm.initial.source == "config/initial_positions.yaml"
    assert np.allclose(pm.start_state(), [0.25, -0.5])
    # named poses keep the start state for joints they do not set
    q = pm.named_state("arm", "home")
    assert np.allclose(q, [0.0, 0.0])
    # 3. the URDF's ros2_control initial_value wins (what mock_components starts from)
    x = desc / "urdf" / "tiny.urdf.xacro"
    x.write_text(x.read_text().replace("</robot>", ROS2_CONTROL))
    pm = build_planning_model(discover_package(cfg, NO_ENV), load_meshes=False)
    assert pm.initial.source.startswith("ros2_control initial_value in")
    assert np.allclose(pm.start_state(), [0.7, 0.0])
    r = _validate(cfg)
    assert r.sources["start_state"].startswith("ros2_control initial_value")


def test_pose_check_uses_start_state(tiny):
    """A pose of one group is checked with the other joints where the robot starts, not at zero."""
    desc, cfg = tiny
    srdf = cfg / "config" / "tiny.srdf"
    # a second group for j2 only, and a pose of 'arm1' (j1 only) that collides only when j2 = 0
    text = TINY_SRDF.replace(
        '<group_state name="home"',
        '<group name="arm1"><joint name="j1"/></group>\n    <group_state name="flat" group="arm1"><joint name="j1" value="0"/></group_state>\n    <group_state name="home"',
    )
    srdf.write_text(text)
    x = desc / "urdf" / "tiny.urdf.xacro"
    # an obstacle link on the base where link2 is when j2 = 0 (straight up)
    x.write_text(
        x.read_text().replace(
            '<link name="tool"/>',
            '<link name="tool"/><link name="post"><collision><origin xyz="0 0 0.8"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>'
            '<joint name="post_joint" type="fixed"><parent link="base_link"/><child link="post"/></joint>',
        )
    )
    srdf.write_text(srdf.read_text().replace("</robot>", '    <disable_collisions link1="base_link" link2="post" reason="Adjacent"/>\n</robot>'))
    r = _validate(cfg)
    flat = [f for f in r.findings if f.code == "pose-in-collision" and "'flat'" in f.message]
    assert flat and "MoveIt's default state" in flat[0].message, [str(f) for f in r.findings]  # j2 at 0: link2 hits the post
    (cfg / "config" / "initial_positions.yaml").write_text("initial_positions:\n  j1: 0.0\n  j2: 1.5\n")
    r = _validate(cfg)
    flat = [f for f in r.findings if f.code == "pose-in-collision" and "'flat'" in f.message]
    assert not flat, [str(f) for f in r.findings]


# --- duplicate YAML keys ----------------------------------------------------------------------


def test_duplicate_keys_with_file_and_line(tiny):
    desc, cfg = tiny
    sa = cfg / ".setup_assistant"
    sa.write_text(sa.read_text() + "  srdf:\n    relative_path: config/other.srdf\n")  # a second 'srdf' key
    k = cfg / "config" / "kinematics.yaml"
    k.write_text(k.read_text() + "  kinematics_solver_timeout: 0.1\n")
    r = _validate(cfg)
    dups = sorted((Path(f.path).name, f.line) for f in r.findings if f.code == "yaml-duplicate-key")
    n_sa = len(sa.read_text().splitlines())
    assert dups == [(".setup_assistant", n_sa - 1), ("kinematics.yaml", 4)], [str(f) for f in r.findings]


def test_duplicate_key_detection_sits_on_any_loader():
    import yaml

    from setup_assist.runtime.yamlsrc import duplicate_keys

    text = "a: 1\nb:\n  c: 2\n  c: 3\na: 4\n"
    assert duplicate_keys(text) == [(("b", "c"), 4), (("a",), 5)]
    assert duplicate_keys(text, loader=yaml.BaseLoader) == [(("b", "c"), 4), (("a",), 5)]
    assert duplicate_keys("a: 1\nb: 2\n") == []


# --- dynamic queries --------------------------------------------------------------------------


def test_random_walk_goals_are_reachable_and_seeded(tiny):
    from setup_assist.runtime import StateValidity, ValidityOptions
    from setup_assist.runtime.robot import build_planning_model
    from setup_assist.validate.dynamic import random_valid_configs, random_walk_goals

    desc, cfg = tiny
    pm = build_planning_model(discover_package(cfg, NO_ENV), load_meshes=False)
    v = StateValidity(pm, (), ValidityOptions())
    rng = np.random.default_rng(3)
    S = random_valid_configs(pm, "arm", v, 6, rng)
    G = random_walk_goals(pm, "arm", v, S, np.random.default_rng(5))
    G2 = random_walk_goals(pm, "arm", v, S, np.random.default_rng(5))
    assert np.array_equal(G, G2)
    assert v.valid(G).all() and v.in_bounds(G).all()
    assert (np.linalg.norm(G - S, axis=1) > 0.3).all()  # the walks travel


def test_two_pi_joints_plan_like_moveit(tiny):
    """±2π ranges (UR arms): every random query succeeds with the group's own planner."""
    desc, cfg = tiny
    x = desc / "urdf" / "tiny.urdf.xacro"
    x.write_text(x.read_text().replace('lower="-3.0" upper="3.0"', 'lower="-6.2832" upper="6.2832"').replace('lower="-2.0" upper="2.0"', 'lower="-6.2832" upper="6.2832"'))
    r = _validate(cfg, dynamic=True, queries=10)
    assert r.dynamic["arm"].success_rate == 1.0, r.dynamic["arm"].to_dict()
    assert "dynamic-random-plan" not in r.codes()


def test_generate_over_a_package_with_an_srdf_xacro_keeps_its_content(tiny, tmp_path):
    """Regeneration reads the SRDF MoveIt loads (here a .srdf.xacro), so User entries and poses survive."""
    desc, cfg = tiny
    (cfg / "config" / "tiny.srdf").unlink()
    xacro = SRDF_XACRO.replace(
        "</robot>", '  <disable_collisions link1="base_link" link2="link2" reason="User"/>\n</robot>'
    )
    (cfg / "config" / "tiny.srdf.xacro").write_text(xacro)
    (cfg / "config" / "arm.xacro").write_text(ARM_XACRO)
    sa = cfg / ".setup_assistant"
    sa.write_text(sa.read_text().replace("config/tiny.srdf", "config/tiny.srdf.xacro"))
    from setup_assist.runtime.package import regeneration_srdf

    assert regeneration_srdf(cfg, "config/tiny.srdf") == cfg / "config" / "tiny.srdf.xacro"
    rc = main(["generate", str(desc / "urdf" / "tiny.urdf.xacro"), "-o", str(cfg), "--samples", "300", "--jobs", "1", "-q", "--xacro-arg", "length:=0.4"])
    assert rc == 0
    from setup_assist.srdf import parse_srdf

    s = parse_srdf(cfg / "config" / "tiny.srdf")
    assert ("base_link", "link2", "User") in {(d.link1, d.link2, d.reason) for d in s.disabled}
    assert {g.name for g in s.groups} >= {"arm"} and "bent" in {x.name for x in s.group_states}


def test_every_check_has_its_consequence_documented():
    """The severity rule is applied check by check: each id says what happens in MoveIt, in the docs too."""
    from setup_assist.validate import CHECKS
    from setup_assist.validate.severity import CONSEQUENCE

    assert set(CONSEQUENCE) == set(CHECKS)
    doc = (Path(__file__).resolve().parents[2] / "docs" / "validate-ci.md").read_text()
    for cid, why in CONSEQUENCE.items():
        assert f"| `{cid}` | {CHECKS[cid].severity} |" in doc and why in doc, cid


def test_launch_path_in_another_package(tiny, tmp_path):
    """file_path=os.path.join(get_package_share_directory("pkg"), ...) resolves through the package map."""
    desc, cfg = tiny
    (cfg / "launch").mkdir()
    (cfg / "launch" / "demo.launch.py").write_text(
        "import os\nfrom ament_index_python.packages import get_package_share_directory\n"
        'MoveItConfigsBuilder("tiny", package_name="tiny_moveit_config").robot_description(\n'
        '    file_path=os.path.join(get_package_share_directory("tiny_description"), "urdf", "tiny.urdf.xacro"),\n'
        '    mappings={"length": "0.3"},\n'
        ').robot_description_semantic(file_path=Path(get_package_share_directory("tiny_moveit_config")) / "config" / "tiny.srdf")\n'
    )
    (cfg / ".setup_assistant").unlink()
    lay = discover_package(cfg, NO_ENV)
    assert lay.urdf_path == desc.resolve() / "urdf" / "tiny.urdf.xacro", lay.diagnostics
    assert lay.srdf_path == cfg / "config" / "tiny.srdf"
    assert lay.sources["urdf"] == "launch/demo.launch.py:3" and lay.xacro_args == {"length": "0.3"}
    (cfg / "launch" / "demo.launch.py").write_text(
        'MoveItConfigsBuilder("tiny").robot_description(file_path=get_package_share_directory("nowhere_description") + "/urdf/x.urdf")\n'
    )
    lay = discover_package(cfg, NO_ENV)
    bad = [d for d in lay.diagnostics if d.code == "urdf-package-not-found"]
    assert bad and "nowhere_description" in bad[0].message and bad[0].line == 1


def test_duplicate_keys_in_other_config_yaml(tiny):
    desc, cfg = tiny
    (cfg / "config" / "initial_positions.yaml").write_text("initial_positions:\n  j1: 0.1\n  j1: 0.2\n")
    r = _validate(cfg)
    dups = [(Path(f.path).name, f.line) for f in r.findings if f.code == "yaml-duplicate-key"]
    assert dups == [("initial_positions.yaml", 3)]
