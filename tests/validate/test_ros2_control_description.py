"""Hardware interfaces as the controller manager reads them: the ``<ros2_control>`` blocks of the
expanded robot description, wherever xacro included them from.

The robot is built here: ``vbot.urdf.xacro`` includes ``vbot_arm.xacro`` (the arm macro), which
includes ``vbot.ros2_control.xacro`` (the vendor's hardware block, a macro with ``${prefix}``
joint names) for every joint but the last, which ``generate`` gives a fake (mock_components)
block in the package, as MoveIt's assistant does. ``validate`` must see both, as the controller
manager does: the package's ``config/vbot.urdf.xacro`` includes the description and its own block.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))

from pkgtools import generate  # noqa: E402

from setup_assist.runtime.package import PackageOptions  # noqa: E402
from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config  # noqa: E402

N = 4

TOP = """<?xml version="1.0"?>
<robot name="vbot" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:include filename="$(find vbot_description)/urdf/vbot_arm.xacro"/>
  <xacro:vbot_arm prefix="$(arg prefix)"/>
</robot>
"""

ARM_HEAD = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="vbot.ros2_control.xacro"/>
  <xacro:macro name="vbot_arm" params="prefix">
    <link name="${prefix}base_link"><collision><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision></link>
"""

ARM_LINK = """    <link name="${{prefix}}link_{i}"><collision><origin xyz="0 0 0.15"/><geometry><box size="0.06 0.06 0.24"/></geometry></collision></link>
    <joint name="${{prefix}}joint_{i}" type="revolute">
      <parent link="${{prefix}}{parent}"/><child link="${{prefix}}link_{i}"/>
      <origin xyz="0 0 {z}"/><axis xyz="{axis}"/>
      <limit lower="-2.5" upper="2.5" effort="10" velocity="1.5"/>
    </joint>
"""

ARM_TAIL = """    <xacro:vbot_hardware name="VbotHardware" prefix="${prefix}"/>
  </xacro:macro>
</robot>
"""

HW_HEAD = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="vbot_hardware" params="name prefix">
    <ros2_control name="${name}" type="system">
      <hardware>
        <plugin>vbot_driver/VbotSystem</plugin>
      </hardware>
"""

HW_JOINT = """      <joint name="${{prefix}}joint_{i}">
        <command_interface name="position"/>
        <state_interface name="position"/>
        <state_interface name="velocity"/>
      </joint>
"""

HW_TAIL = """    </ros2_control>
  </xacro:macro>
</robot>
"""


def _vbot(root: Path) -> Path:
    """``root/vbot_description`` (a ROS package); returns the top-level xacro."""
    d = root / "vbot_description"
    (d / "urdf").mkdir(parents=True)
    (d / "package.xml").write_text("<package format=\"3\"><name>vbot_description</name></package>\n")
    arm = ARM_HEAD
    for i in range(1, N + 1):
        parent = "base_link" if i == 1 else f"link_{i - 1}"
        arm += ARM_LINK.format(i=i, parent=parent, z=0.1 if i == 1 else 0.27, axis="0 0 1" if i % 2 else "0 1 0")
    (d / "urdf" / "vbot_arm.xacro").write_text(arm + ARM_TAIL)
    (d / "urdf" / "vbot.ros2_control.xacro").write_text(HW_HEAD + "".join(HW_JOINT.format(i=i) for i in range(1, N)) + HW_TAIL)
    (d / "urdf" / "vbot.urdf.xacro").write_text(TOP)
    return d / "urdf" / "vbot.urdf.xacro"


@pytest.fixture(scope="module")
def vbot_pkg(tmp_path_factory):
    """``(generated package, description package dir)``."""
    root = tmp_path_factory.mktemp("vbot")
    top = _vbot(root / "src")
    pkg = generate(top, root / "ws" / "vbot_moveit_config", "--samples", "2000")
    return pkg, top.parents[1]


def _validate(pkg: Path, desc: Path, *, dynamic: bool = False):
    opts = ValidateOptions(
        package=PackageOptions(package_paths=(f"vbot_description={desc}",)),
        dynamic=dynamic,
        dynamic_options=DynamicOptions(queries=2, seed=1, time=1.0),
    )
    return validate_config(pkg, opts)


def test_generated_package_of_a_robot_with_its_own_blocks_validates_clean(vbot_pkg):
    pkg, desc = vbot_pkg
    # generate left the robot's joints to its own hardware: a fake block only for the last joint
    own = (pkg / "config" / "vbot.ros2_control.xacro").read_text()
    assert f'<joint name="joint_{N}">' in own and "joint_1" not in own
    r = _validate(pkg, desc, dynamic=True)
    errors = [str(f) for f in r.findings if f.severity == "error"]
    assert errors == [] and r.exit_code() == 0, errors


def test_a_missing_command_interface_in_the_included_block_is_caught_there(vbot_pkg, tmp_path):
    pkg0, desc0 = vbot_pkg
    desc = tmp_path / "vbot_description"
    shutil.copytree(desc0, desc)
    pkg = tmp_path / "vbot_moveit_config"
    shutil.copytree(pkg0, pkg)
    hw = desc / "urdf" / "vbot.ros2_control.xacro"
    text = hw.read_text()
    i = text.index('<joint name="${prefix}joint_3">')
    j = text.index("</joint>", i)
    cut = text[i:j].replace('<command_interface name="position"/>', "")
    assert cut != text[i:j]
    hw.write_text(text[:i] + cut + text[j:])
    r = _validate(pkg, desc)
    found = [f for f in r.findings if f.code == "execution-interface-missing"]
    assert len(found) == 1 and found[0].severity == "error", [str(f) for f in r.findings]
    f = found[0]
    assert "joint_3/position" in f.message and "command interface" in f.message
    assert 'ros2_control name="VbotHardware"' in f.message
    assert Path(f.path).resolve() == hw.resolve()
    assert hw.read_text().splitlines()[f.line - 1].strip() == '<joint name="${prefix}joint_3">'
    assert r.exit_code() == 1


def test_two_instances_of_one_macro_trace_to_the_same_lines(tmp_path):
    """Two arms from one macro (``left_``/``right_``): each expanded joint points at its raw line."""
    from setup_assist.model import LoadOptions, load_robot
    from setup_assist.runtime.ros2_control import description_interfaces

    top = _vbot(tmp_path / "src")
    top.write_text(
        TOP.replace('<xacro:vbot_arm prefix="$(arg prefix)"/>', '<link name="world"/>\n  <xacro:vbot_arm prefix="left_"/>\n  <xacro:vbot_arm prefix="right_"/>')
        .replace("<robot name=\"vbot\"", "<robot name=\"twin\"")
    )
    arm = top.parent / "vbot_arm.xacro"
    arm.write_text(arm.read_text().replace('name="VbotHardware"', 'name="${prefix}VbotHardware"'))
    # two roots: tie each arm to the world
    arm.write_text(arm.read_text().replace(
        "    <xacro:vbot_hardware",
        '    <joint name="${prefix}mount" type="fixed"><parent link="world"/><child link="${prefix}base_link"/></joint>\n    <xacro:vbot_hardware',
    ))
    model = load_robot(top, LoadOptions(package_paths=(str(tmp_path / "src"),), load_meshes=False))
    hw = top.parent / "vbot.ros2_control.xacro"
    assert str(hw) in model.source_files and str(arm) in model.source_files
    ifaces = description_interfaces(model)
    lines = hw.read_text().splitlines()
    for side in ("left_", "right_"):
        for i in range(1, N):
            ji = ifaces[f"{side}joint_{i}"]
            assert Path(ji.path) == hw and lines[ji.line - 1].strip() == f'<joint name="${{prefix}}joint_{i}">'
            assert ji.block == f"{side}VbotHardware" and lines[ji.block_line - 1].strip().startswith("<ros2_control")
            assert ji.command == {"position"} and ji.state == {"position", "velocity"}
    assert f"left_joint_{N}" not in ifaces


def test_a_plain_urdf_block_keeps_its_own_line(tmp_path):
    from setup_assist.model import load_robot
    from setup_assist.runtime.ros2_control import description_interfaces

    urdf = tmp_path / "r.urdf"
    urdf.write_text(
        '<robot name="r">\n  <link name="a"/>\n  <link name="b"/>\n'
        '  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
        '  <ros2_control name="Hw" type="system">\n    <hardware><plugin>x/Y</plugin></hardware>\n'
        '    <joint name="j">\n      <command_interface name="velocity"/>\n    </joint>\n  </ros2_control>\n</robot>\n'
    )
    ji = description_interfaces(load_robot(urdf, None))["j"]
    assert (Path(ji.path), ji.line, ji.block, ji.block_line) == (urdf, 7, "Hw", 5)
    assert ji.command == {"velocity"} and ji.state == set()


def test_a_block_in_a_file_lxml_refuses_is_still_located(tmp_path):
    """xacro accepts an undeclared ``xacro:`` prefix, lxml does not: the block is found by text."""
    from setup_assist.runtime.ros2_control import _origin, _raw_blocks

    f = tmp_path / "hw.xacro"
    f.write_text(
        '<robot>\n<xacro:macro name="m" params="p">\n  <ros2_control name="${p}Hw" type="system">\n'
        '    <joint name="${p}j1">\n      <command_interface name="position"/>\n    </joint>\n  </ros2_control>\n'
        "</xacro:macro>\n</robot>\n"
    )
    rb = _origin("left_Hw", ["left_j1"], _raw_blocks([f]))
    assert rb is not None and (rb.path, rb.line, rb.joints[0][2]) == (str(f), 3, 4)
