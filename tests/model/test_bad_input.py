"""Every kind of bad input is refused with a typed error naming file, line and element."""

from __future__ import annotations

import struct
import time
from pathlib import Path

import pytest

from setup_assist.cli import main
from setup_assist.errors import (
    MeshLoadError,
    MeshResolutionError,
    ModelLoadError,
    PackageNotFoundError,
    XacroError,
)
from setup_assist.model import LoadOptions, load_robot

GOOD_LINKS = """
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
"""
GOOD_JOINT = """
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
"""


def urdf(body: str, name: str = "r") -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}\n</robot>\n'


def write(tmp_path: Path, text: str | bytes, name: str = "robot.urdf") -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def load_err(p: Path, exc=ModelLoadError, **opts):
    with pytest.raises(exc) as ei:
        load_robot(p, LoadOptions(**opts))
    e = ei.value
    assert e.path is not None and str(p.name) in e.path, e.path
    return e


def test_good_robot_loads(tmp_path):
    m = load_robot(write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT)))
    assert m.name == "r" and m.active_joint_names == ("j1",)


def test_missing_file(tmp_path):
    e = load_err(tmp_path / "nope.urdf")
    assert "does not exist" in e.message


def test_empty_file(tmp_path):
    e = load_err(write(tmp_path, ""))
    assert "empty" in e.message


def test_binary_garbage(tmp_path):
    e = load_err(write(tmp_path, bytes(range(256)) * 4))
    assert "binary" in e.message


def test_mesh_passed_as_robot(tmp_path):
    stl = b"\x00" * 80 + struct.pack("<I", 0)
    e = load_err(write(tmp_path, stl, "part.stl"))
    assert "binary" in e.message


def test_malformed_xml_has_line(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + "<joint name='x' type='fixed'>\n<parent link='base'/>")))
    assert "malformed XML" in e.message
    assert e.line is not None and e.line > 1


def test_billion_laughs_refused_quickly(tmp_path):
    lol = '<?xml version="1.0"?>\n<!DOCTYPE lolz [\n<!ENTITY lol "lol">\n'
    for i in range(1, 10):
        prev = f"lol{i - 1}" if i > 1 else "lol"
        lol += f'<!ENTITY lol{i} "{("&" + prev + ";") * 10}">\n'
    lol += ']>\n<robot name="r"><link name="&lol9;"/></robot>\n'
    t = time.perf_counter()
    e = load_err(write(tmp_path, lol))
    assert time.perf_counter() - t < 2.0
    assert "entit" in e.message.lower()


def test_xxe_never_reads_the_file(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    xxe = (
        f'<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY xxe SYSTEM "file://{secret}">]>\n'
        '<robot name="r"><link name="&xxe;"/></robot>\n'
    )
    e = load_err(write(tmp_path, xxe))
    assert "TOPSECRET" not in str(e)
    assert "entit" in e.message.lower()


def test_empty_robot(tmp_path):
    e = load_err(write(tmp_path, '<?xml version="1.0"?>\n<robot name="r">\n</robot>\n'))
    assert "no <link>" in e.message and e.line == 2


def test_not_a_robot(tmp_path):
    e = load_err(write(tmp_path, '<?xml version="1.0"?>\n<package><name>x</name></package>\n'))
    assert "expected <robot>" in e.message


def test_joint_names_missing_link(tmp_path):
    body = GOOD_LINKS + GOOD_JOINT.replace('child link="l1"', 'child link="ghost"')
    e = load_err(write(tmp_path, urdf(body)))
    assert "ghost" in e.message and e.element == "joint 'j1'" and e.line is not None


def test_cycle(tmp_path):
    body = GOOD_LINKS + GOOD_JOINT + """
  <joint name="j2" type="fixed"><parent link="l1"/><child link="base"/></joint>"""
    e = load_err(write(tmp_path, urdf(body)))
    assert "cycle" in e.message


def test_cycle_with_root_elsewhere(tmp_path):
    body = GOOD_LINKS + """
  <link name="a"/><link name="b"/>
  <joint name="j1" type="fixed"><parent link="base"/><child link="l1"/></joint>
  <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint>"""
    e = load_err(write(tmp_path, urdf(body)))
    assert "cycle" in e.message


def test_several_roots(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS)))
    assert "2 root links" in e.message and "base" in e.message and "l1" in e.message


def test_duplicate_link(tmp_path):
    body = GOOD_LINKS + '\n  <link name="l1"/>' + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)))
    assert "duplicate link name 'l1'" in e.message and e.line is not None


def test_duplicate_joint(tmp_path):
    body = GOOD_LINKS + '<link name="l2"/>' + GOOD_JOINT + GOOD_JOINT.replace('"l1"', '"l2"')
    e = load_err(write(tmp_path, urdf(body)))
    assert "duplicate joint name 'j1'" in e.message


def test_link_with_two_parents(tmp_path):
    body = GOOD_LINKS + '<link name="l2"/>' + GOOD_JOINT + GOOD_JOINT.replace('name="j1"', 'name="j2"')
    e = load_err(write(tmp_path, urdf(body)))
    assert "already the child" in e.message


def test_unknown_joint_type(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT.replace("revolute", "hinge"))))
    assert "unknown joint type 'hinge'" in e.message and "revolute" in e.message


def test_zero_axis(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT.replace('xyz="0 0 1"', 'xyz="0 0 0"'))))
    assert "zero vector" in e.message and e.element == "joint 'j1'"


@pytest.mark.parametrize("jtype", ["revolute", "prismatic"])
def test_missing_limit(tmp_path, jtype):
    j = GOOD_JOINT.replace("revolute", jtype).replace('<limit lower="-1" upper="1" effort="1" velocity="1"/>', "")
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + j)))
    assert "needs <limit" in e.message


def test_lower_above_upper(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT.replace('lower="-1" upper="1"', 'lower="2" upper="1"'))))
    assert "greater than upper" in e.message


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "1e999"])
def test_nan_inf_numbers(tmp_path, bad):
    body = GOOD_LINKS.replace('size="0.1 0.1 0.1"', f'size="0.1 {bad} 0.1"') + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)))
    assert "NaN or inf" in e.message and "link 'base'" in str(e)


def test_nan_in_origin(tmp_path):
    j = GOOD_JOINT.replace("<axis", '<origin xyz="0 NaN 0"/><axis')
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + j)))
    assert "NaN" in e.message


def test_not_a_number(tmp_path):
    e = load_err(write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT.replace('upper="1"', 'upper="one"'))))
    assert "not a number" in e.message


@pytest.mark.parametrize(
    "geom",
    ['<box size="0.1 0 0.1"/>', '<box size="0.1 -1 0.1"/>', '<sphere radius="0"/>', '<cylinder radius="-0.1" length="1"/>', '<cylinder radius="0.1" length="0"/>'],
)
def test_nonpositive_primitive_sizes(tmp_path, geom):
    body = GOOD_LINKS.replace('<sphere radius="0.05"/>', geom) + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)))
    assert "positive" in e.message and "link 'l1'" in str(e)


def test_mesh_not_found_lists_every_place(tmp_path):
    body = GOOD_LINKS.replace('<sphere radius="0.05"/>', '<mesh filename="package://nopkg/meshes/x.stl"/>') + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)), MeshResolutionError)
    assert e.uri == "package://nopkg/meshes/x.stl"
    assert len(e.candidates) >= 2 and all("x.stl" in c for c in e.candidates)
    assert "nopkg" in e.message and "--package-path" in e.message
    assert e.line is not None


def test_relative_mesh_not_found(tmp_path):
    body = GOOD_LINKS.replace('<sphere radius="0.05"/>', '<mesh filename="meshes/missing.stl"/>') + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)), MeshResolutionError)
    assert e.candidates == (str(tmp_path / "meshes" / "missing.stl"),)


def test_file_that_is_not_a_mesh(tmp_path):
    (tmp_path / "fake.stl").write_text("this is not an STL file at all\n" * 3)
    body = GOOD_LINKS.replace('<sphere radius="0.05"/>', '<mesh filename="fake.stl"/>') + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)), MeshLoadError)
    assert e.mesh_path.endswith("fake.stl")


def test_unsupported_mesh_type(tmp_path):
    (tmp_path / "part.step").write_text("ISO-10303-21;")
    body = GOOD_LINKS.replace('<sphere radius="0.05"/>', '<mesh filename="part.step"/>') + GOOD_JOINT
    e = load_err(write(tmp_path, urdf(body)), MeshLoadError)
    assert "unsupported" in e.message


def test_mimic_of_missing_joint(tmp_path):
    body = GOOD_LINKS + '<link name="l2"/>' + GOOD_JOINT + GOOD_JOINT.replace('name="j1"', 'name="j2"').replace(
        'child link="l1"', 'child link="l2"'
    ).replace("<axis", '<mimic joint="ghost"/><axis')
    e = load_err(write(tmp_path, urdf(body)))
    assert "ghost" in e.message


XACRO_HEAD = '<?xml version="1.0"?>\n<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'


def test_xacro_undefined_property(tmp_path):
    p = write(tmp_path, XACRO_HEAD + '<link name="${undefined_thing}"/>\n</robot>\n', "r.urdf.xacro")
    e = load_err(p, XacroError)
    assert "undefined_thing" in e.message


def test_xacro_missing_argument(tmp_path):
    p = write(tmp_path, XACRO_HEAD + '<link name="$(arg ur_type)"/>\n</robot>\n', "r.xacro")
    e = load_err(p, XacroError)
    assert "ur_type" in e.message and "--xacro-arg ur_type:=" in e.message


def test_xacro_argument_given(tmp_path):
    p = write(tmp_path, XACRO_HEAD + '<xacro:arg name="n" default="right"/>\n<link name="$(arg n)_base"/>\n</robot>\n', "r.xacro")
    m = load_robot(p, LoadOptions(xacro_args={"n": "left"}))
    assert m.link_names == ("left_base",) and m.xacro_args == (("n", "left"),)


def test_xacro_find_unknown_package(tmp_path):
    p = write(tmp_path, XACRO_HEAD + '<xacro:include filename="$(find no_such_pkg)/x.xacro"/>\n<link name="a"/>\n</robot>\n', "r.xacro")
    e = load_err(p, PackageNotFoundError)
    assert e.package == "no_such_pkg"


def test_xacro_find_resolved_by_package_path(tmp_path):
    pkg = tmp_path / "ws" / "my_pkg"
    pkg.mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>my_pkg</name></package>")
    (pkg / "inc.xacro").write_text(XACRO_HEAD.replace('name="x" ', "") + '<link name="from_include"/>\n</robot>\n')
    p = write(tmp_path, XACRO_HEAD + '<xacro:include filename="$(find my_pkg)/inc.xacro"/>\n</robot>\n', "r.xacro")
    m = load_robot(p, LoadOptions(package_paths=(str(tmp_path / "ws"),)))
    assert m.link_names == ("from_include",)
    m2 = load_robot(p, LoadOptions(package_paths=(f"my_pkg={pkg}",)))
    assert m2.link_names == ("from_include",)


def test_xacro_malformed_include(tmp_path):
    (tmp_path / "bad.xacro").write_text("<robot><link name='a'></robot>")
    p = write(tmp_path, XACRO_HEAD + '<xacro:include filename="bad.xacro"/>\n</robot>\n', "r.xacro")
    with pytest.raises(XacroError) as ei:
        load_robot(p)
    assert ei.value.path.endswith("bad.xacro") and ei.value.line == 1 and "malformed XML" in ei.value.message


def test_comments_mentioning_xacro_are_plain_urdf(tmp_path):
    body = "<!-- generated from $(find x)/robot.xacro with ${prefix} -->\n" + GOOD_LINKS + GOOD_JOINT
    m = load_robot(write(tmp_path, urdf(body)))
    assert "(expanded by xacro)" not in m.diagnostics[0].path if m.diagnostics else True
    assert m.source_path.endswith("robot.urdf")


@pytest.mark.parametrize(
    "args,needle",
    [
        (["inspect", "/definitely/missing.urdf"], "does not exist"),
        (["inspect", "X", "--xacro-arg", "novalue"], "NAME:=VALUE"),
    ],
)
def test_cli_errors_are_clean(tmp_path, capsys, args, needle):
    rc = main(args)
    err = capsys.readouterr().err
    assert rc in (1, 2) and needle in err and "Traceback" not in err


def test_cli_bad_robot_exit_code(tmp_path, capsys):
    p = write(tmp_path, urdf(GOOD_LINKS + GOOD_JOINT.replace("revolute", "hinge")))
    rc = main(["inspect", str(p)])
    err = capsys.readouterr().err
    assert rc == 1 and f"{p}:" in err and "hinge" in err and "Traceback" not in err
