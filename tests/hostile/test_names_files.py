"""Names from the robot description or spec on their way into a package: never a path out of
it, always encoded for the format they land in, refused (exit 1, named) when MoveIt could not
read them back. Every case asserts the exit code, no traceback, nothing written outside the
output, and (when generated) that the package loads: ``validate --no-dynamic`` exits 0."""

from __future__ import annotations

import pytest
import yaml
from hostile_write_helpers import assert_no_traceback, description_package, snapshot

from setup_assist.cli import main
from setup_assist.names import UnsafeNameError, file_component, inside, text_problem


def _generate(tmp_path, capsys, robot="r", joints=("j1", "j2"), *, raw=False, extra=()):
    urdf = description_package(tmp_path / "src", robot, joints, raw_names=raw)
    before = snapshot(tmp_path)
    rc = main(["generate", str(urdf), "-o", str(tmp_path / "out" / "pkg"), "--samples", "200", "-q", *extra])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    after = snapshot(tmp_path)
    outside = {k: v for k, v in after.items() if not k.startswith("out")}
    assert outside == {k: v for k, v in before.items() if not k.startswith("out")}, "something outside -o changed"
    return rc, err


def _expand(tmp_path, xacro_file):
    """The description MoveIt would get from ``config/<robot>.urdf.xacro`` (xacro expanded)."""
    from lxml import etree

    from setup_assist.model import LoadOptions, load_robot

    model = load_robot(
        xacro_file, LoadOptions(package_paths=(f"rdesc={tmp_path / 'src' / 'rdesc'}",), load_meshes=False)
    )
    return etree.fromstring(model.urdf_xml.encode("utf-8"))


def _validate(tmp_path, capsys) -> str:
    rc = main(
        [
            "validate",
            str(tmp_path / "out" / "pkg"),
            "--no-dynamic",
            "--package-path",
            f"rdesc={tmp_path / 'src' / 'rdesc'}",
        ]
    )
    out = capsys.readouterr()
    assert rc == 0, out.out + out.err
    return out.out


@pytest.mark.parametrize(
    "name",
    ["../../../escape", "a/b", "/abs", "..", " r", "r ", "r&#10;x", "r&#9;x"],
)
def test_unsafe_robot_names_are_refused_and_nothing_is_written(tmp_path, capsys, name):
    rc, err = _generate(tmp_path, capsys, name, raw=True)
    assert rc == 1, err
    assert "robot name" in err and "cannot be used as a file name" in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*.srdf"))
    assert not list(tmp_path.glob("escape*")) and not list(tmp_path.parent.glob("escape*"))


@pytest.mark.parametrize("name", ["ur5.v2", "q'\"\\é", "robot-with-dash", "2dof", "x$y{z}", "x--y", "ünï😀"])
def test_odd_but_valid_robot_names_give_a_package_that_loads(tmp_path, capsys, name):
    rc, err = _generate(tmp_path, capsys, name)
    assert rc == 0, err
    pkg = tmp_path / "out" / "pkg"
    assert (pkg / "config" / f"{name}.srdf").is_file()
    out = _validate(tmp_path, capsys)
    assert f"(robot {name!r})" in out or f"(robot '{name}')" in out, out  # read back from the launch file
    assert "urdf-package-not-found" not in out
    # the modified URDF expands with xacro and carries the ros2_control tags
    doc = _expand(tmp_path, pkg / "config" / f"{name}.urdf.xacro")
    assert doc.find("ros2_control").get("name") == "FakeSystem"


@pytest.mark.parametrize(
    "joints",
    [("a'b", 'c"d'), ("c}d", "{e"), ("x$y", "$"), ("x--y", "-z-"), ("é\\", "j&k<l>"), ("$x}", "a(b)")],
)
def test_joint_names_with_quotes_braces_and_xacro_syntax_read_back_unchanged(tmp_path, capsys, joints):
    rc, err = _generate(tmp_path, capsys, "r", joints)
    assert rc == 0, err
    pkg = tmp_path / "out" / "pkg"
    _validate(tmp_path, capsys)
    doc = _expand(tmp_path, pkg / "config" / "r.urdf.xacro")
    joints_in_control = {j.get("name"): j for j in doc.findall("ros2_control/joint")}
    assert set(joints) <= set(joints_in_control), joints_in_control.keys()
    for j in joints:  # the initial_value expression found the joint's key in initial_positions.yaml
        assert float(joints_in_control[j].find("state_interface/param[@name='initial_value']").text) == 0.0
    limits = yaml.safe_load((pkg / "config" / "joint_limits.yaml").read_text())["joint_limits"]
    assert set(joints) <= set(limits)
    ctrl = yaml.safe_load((pkg / "config" / "ros2_controllers.yaml").read_text())
    assert set(joints) <= {j for v in ctrl.values() for j in (v.get("ros__parameters") or {}).get("joints", [])}


@pytest.mark.parametrize(
    ("joint", "why"),
    [
        ("j&#10;1", "U+000A"),
        (" j1", "whitespace"),
        ("j1 ", "whitespace"),
        ("j&#13;x", "U+000D"),
        # the loader expands the URDF as xacro does ('$${x}' -> '${x}'); the package's xacro would
        # expand it once more when it includes the URDF, so MoveIt would see another name
        ("$${x}", "xacro evaluates"),
        ("$$(env HOME)", "xacro evaluates"),
    ],
)
def test_joint_names_moveit_would_read_differently_are_refused(tmp_path, capsys, joint, why):
    rc, err = _generate(tmp_path, capsys, "r", (joint, "j2"), raw=True)
    assert rc == 1, err
    assert "joint" in err and why in err and "rename it where it is defined" in err and "r.urdf" in err
    assert not (tmp_path / "out" / "pkg" / "config").exists()


def test_a_name_longer_than_a_yaml_key_may_be_is_refused(tmp_path, capsys):
    long = "j" * 1100
    rc, err = _generate(tmp_path, capsys, "r", (long, "j2"))
    assert rc == 1, err
    assert "1024" in err and "YAML key" in err
    assert not (tmp_path / "out" / "pkg" / "config").exists()
    rc, err = _generate(tmp_path / "ok", capsys, "r", ("j" * 1000, "j2"))  # under the limit: fine
    assert rc == 0, err


def test_spec_group_name_with_a_newline_is_refused(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text('groups:\n  - name: "arm\\nx"\n    chain: [base, l1]\n')
    rc, err = _generate(tmp_path, capsys, extra=("--spec", str(spec)))
    assert rc == 1, err
    assert "group" in err and "U+000A" in err and str(spec) in err  # names the spec, not the URDF


# ---- the functions themselves ----------------------------------------------------------------


@pytest.mark.parametrize("bad", ["", ".", "..", "a/b", " a", "a\n", "a\x00b", "x" * 250])
def test_file_component_refuses(bad):
    with pytest.raises(UnsafeNameError, match="cannot be used as a file name"):
        file_component(bad, what="robot name", suffix=".srdf")


@pytest.mark.parametrize("ok", ["r", "ur5.v2", "a\\b", "é", "x" * 200, ".hidden"])
def test_file_component_keeps_safe_names_unchanged(ok):
    assert file_component(ok, what="robot name", suffix=".srdf") == ok + ".srdf"


def test_text_problem_is_none_exactly_for_names_that_survive_xml_and_yaml():
    from setup_assist.emit.encode import xml
    from setup_assist.emit.yamlfmt import yaml_scalar

    for s in ["a", "a b", "é😀", "q'\"\\", "{}$x()", "x" * 50]:
        assert text_problem(s) is None
        assert yaml.safe_load("k: " + yaml_scalar(s))["k"] == s
        from lxml import etree

        assert etree.fromstring(f'<a n="{xml(s)}"/>').get("n") == s
    for s in ["", " a", "a\t", "a\nb", "\x85", "\u2028", "${x}", "a$(b)"]:
        assert text_problem(s) is not None


@pytest.mark.parametrize("rel", ["../x", "/etc/passwd", "a/../../x", "a//b", "./a", "", "a\x00"])
def test_inside_refuses_paths_that_leave(tmp_path, rel):
    from setup_assist.names import OutsideError

    with pytest.raises(OutsideError):
        inside(tmp_path, rel)


def test_inside_refuses_a_symlinked_directory_pointing_out(tmp_path):
    from setup_assist.names import OutsideError

    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "config").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(OutsideError, match="outside"):
        inside(tmp_path / "pkg", "config/x.yaml")
    (tmp_path / "pkg" / "real").mkdir()
    (tmp_path / "pkg" / "alias").symlink_to("real")
    assert inside(tmp_path / "pkg", "alias/x.yaml") == tmp_path / "pkg" / "alias" / "x.yaml"


@pytest.mark.parametrize("name", ["../../x", "a/b", "..", ".", "", "é" * 200, "x" * 300, "a\nb", "-rf"])
def test_encoded_component_is_always_one_safe_component(name):
    from setup_assist.names import encoded_component, name_problem

    enc = encoded_component(name)
    assert name_problem(enc, suffix="_c0_p0.stl") is None and "/" not in enc and not enc.startswith(".")
    assert encoded_component("x" * 300) != encoded_component("x" * 299 + "y")  # long names stay distinct


def test_projection_evaluator_skips_joint_names_its_parser_would_split(tmp_path, capsys):
    rc, err = _generate(tmp_path, capsys, "r", ("a,b", "c)d", "j3"))
    assert rc == 0, err
    ompl = yaml.safe_load((tmp_path / "out" / "pkg" / "config" / "ompl_planning.yaml").read_text())
    assert ompl["arm"]["projection_evaluator"] == "joints(j3)"
    _validate(tmp_path, capsys)
