"""Robots that used to give packages our own validate refused: zero URDF velocities, a robot
name that is not a valid XML name, zero-width joint ranges."""

from __future__ import annotations

import yaml
from lxml import etree

from setup_assist.cli import main
from setup_assist.model import load_robot

TWO_LINK = """<robot name="{name}">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.03" length="0.4"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.04 0.04 0.3"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05"/>
    <axis xyz="0 0 1"/><limit {j1}/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.45"/>
    <axis xyz="0 0 1"/><limit {j2}/></joint>
</robot>
"""


def _generate(
    tmp_path,
    name="two_link",
    j1='lower="-2" upper="2" effort="1" velocity="0"',
    j2='lower="0" upper="0.2" effort="1" velocity="0"',
):
    urdf = tmp_path / "r.urdf"
    urdf.write_text(TWO_LINK.format(name=name, j1=j1, j2=j2))
    pkg = tmp_path / "pkg"
    assert main(["generate", str(urdf), "-o", str(pkg), "--samples", "500", "-q"]) == 0
    return urdf, pkg


def test_zero_urdf_velocity_gets_a_documented_default_and_validates(tmp_path):
    _, pkg = _generate(tmp_path)
    text = (pkg / "config" / "joint_limits.yaml").read_text()
    limits = yaml.safe_load(text)["joint_limits"]
    assert limits["j1"]["has_velocity_limits"] is True and limits["j1"]["max_velocity"] == 1.0
    assert limits["j2"]["max_velocity"] == 0.1  # prismatic default [m/s]
    assert "no velocity limit in the URDF" in text
    assert main(["validate", str(pkg), "--no-dynamic", "-q"]) == 0


def test_robot_name_starting_with_a_digit_gives_valid_xacro(tmp_path):
    _, pkg = _generate(tmp_path, name="2dof_planar")
    for f in ("2dof_planar.ros2_control.xacro", "2dof_planar.urdf.xacro"):
        etree.parse(str(pkg / "config" / f))  # a valid XML document (QName of the macro)
    model = load_robot(pkg / "config" / "2dof_planar.urdf.xacro", _opts(tmp_path))
    assert model.name == "2dof_planar" and set(model.link_names) == {"base", "l1", "l2"}


def _opts(tmp_path):
    from setup_assist.model import LoadOptions

    return LoadOptions(package_paths=(str(tmp_path),))


def test_zero_width_range_is_a_model_warning_and_a_clear_plan_refusal(tmp_path, capsys):
    urdf, pkg = _generate(tmp_path, j1='effort="1" velocity="1"')
    model = load_robot(urdf)
    zero = [d for d in model.diagnostics if d.code == "joint-zero-range"]
    assert len(zero) == 1 and "no lower and no upper attribute" in zero[0].message
    # the other joint still moves
    assert main(["plan", str(pkg), "--group", "arm", "--goal-joints", "j2=0.1", "-q"]) == 0
    capsys.readouterr()
    both = tmp_path / "both"
    both.mkdir()
    _, pkg2 = _generate(both, j1='effort="1" velocity="1"', j2='effort="1" velocity="1"')
    rc = main(["plan", str(pkg2), "--group", "arm", "--goal-joints", "j2=0", "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and "zero-width position range" in err and "Traceback" not in err
