"""Generated packages load anywhere, with the flags they were generated with (issue 11, points 3-5).

* one package, two names: ``--package-path example-robot-data=DIR`` where ``DIR/package.xml``
  says ``example_robot_descriptions``; the same flags work for generate, validate, plan, audit
  and report;
* no machine path in any generated file; a moved package still validates;
* generate proves its own output loads (a robot declaring ``initial_positions_file`` itself, a
  deliberately broken wrapper).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from emit_helpers import REPO
from moveit_rules import load_package

from setup_assist import corpus
from setup_assist.cli import main
from setup_assist.model import PackageMap


def flags(*package_paths: str | Path) -> list[str]:
    return [x for p in package_paths for x in ("--package-path", str(p))]


def assert_no_machine_paths(pkg: Path, *paths: str | Path) -> None:
    """No file of ``pkg`` holds any of ``paths`` (absolute directories of this machine)."""
    needles = [str(Path(p).resolve()) for p in paths] + [str(p) for p in paths]
    for f in sorted(pkg.rglob("*")):
        if f.is_file():
            data = f.read_bytes()
            for n in needles:
                assert n.encode() not in data, f"{f.relative_to(pkg)} contains the machine path {n}"


def gen(robot: Path, out: Path, *extra: str, samples: int = 1000) -> dict:
    rep = out.parent / f"{out.name}.json"
    rc = main(
        ["generate", str(robot), "-o", str(out), "--samples", str(samples), "--jobs", "1", "-q", "--json", str(rep)]
        + list(extra)
    )
    assert rc == 0
    return json.loads(rep.read_text())


# ---------------------------------------------------------------------------------------------
# one package, two names


def test_a_named_dir_answers_to_both_names(erd_share, tmp_path):
    d = erd_share / "example-robot-data"
    pm = PackageMap.from_options([f"example-robot-data={d}"], environ={})
    assert pm.find("example-robot-data") == d and pm.find("example_robot_descriptions") == d
    assert pm.ros_name(d) == "example-robot-data"  # the ament index name (the URDF's package:// URIs use it)
    pm = PackageMap.from_options([f"example_robot_descriptions={d}"], environ={})
    assert pm.find("example-robot-data") is None and pm.ros_name(d) == "example-robot-data"  # still what ROS says
    # a search root: the install space's ament index name, which ROS's $(find) resolves
    assert PackageMap.from_options([str(erd_share)], environ={}).ros_name(d) == "example-robot-data"
    # a source package: its package.xml name; an explicit name still wins over the alias
    src = tmp_path / "src" / "whatever_dir"
    src.mkdir(parents=True)
    (src / "package.xml").write_text("<package><name>real_name</name></package>")
    assert PackageMap.from_options([str(tmp_path / "src")], environ={}).ros_name(src) == "real_name"
    other = tmp_path / "other"
    other.mkdir()
    pm = PackageMap.from_options([f"alias={src}", f"real_name={other}"], environ={})
    assert pm.find("alias") == src and pm.find("real_name") == other.resolve()
    pm = PackageMap.from_options([f"alias={src}"], environ={})
    assert pm.find("real_name") == src and pm.ros_name(src) == "real_name"  # colcon installs it as real_name


def test_mesh_uris_naming_the_package_otherwise_are_flagged(tmp_path, demo_model):
    """A source package whose URDF calls it by a name its package.xml does not declare: a warning."""
    d = tmp_path / "ws" / "demo_arm"
    shutil.copytree(REPO / "robots/demo_arm", d)
    (d / "package.xml").write_text((d / "package.xml").read_text().replace("demo_arm_description", "other_name"))
    (d / "urdf/plain.urdf").write_text(demo_model.urdf_xml)
    pkg = tmp_path / "ws" / "cfg"
    rep = gen(d / "urdf/plain.urdf", pkg, *flags(f"demo_arm_description={d}"), samples=300)
    assert rep["urdf"]["package"] == "other_name"
    (w,) = [x for x in rep["diagnostics"] if x["code"] == "mesh-package-name"]
    assert "package://demo_arm_description/" in w["message"] and "'other_name'" in w["message"]
    assert main(["validate", str(pkg), *flags(f"demo_arm_description={d}"), "--no-dynamic", "-q"]) == 0


ERD_ROBOTS = ("panda", "ur5", "xarm7")


@pytest.mark.parametrize("name", ERD_ROBOTS)
def test_erd_robot_with_name_dir_flags_end_to_end(name, erd, tmp_path):
    """generate -> validate -> plan -> audit -> report, every one with the very same flags."""
    r = erd(name)
    same = flags(f"example-robot-data={r.share / 'example-robot-data'}")
    pkg = tmp_path / "ws" / f"{name}_moveit_config"
    rep = gen(r.urdf, pkg, *same)
    robot = rep["urdf"]
    assert robot["package"] == "example-robot-data" and not robot["vendored"]
    model_name = next(pkg.glob("config/*.srdf")).stem
    wrapper = pkg / f"config/{model_name}.urdf.xacro"
    if name != "xarm7":
        assert f'filename="$(find example-robot-data)/{robot["relative_path"]}"' in wrapper.read_text()
    else:  # its URDF has <ros2_control> for every joint: no wrapper, MoveIt loads it via .setup_assistant
        assert not wrapper.exists()
    sa = yaml.safe_load((pkg / ".setup_assistant").read_text())["moveit_setup_assistant_config"]
    assert sa["urdf"]["package"] == "example-robot-data"
    assert "<exec_depend>example-robot-data</exec_depend>" in (pkg / "package.xml").read_text()

    # moveit_configs_utils' rules (tests/emit/moveit_rules.py), packages found as ROS would find them installed
    pm = PackageMap.from_options(
        [f"example-robot-data={r.share / 'example-robot-data'}", f"{rep['package_name']}={pkg}"]
    )
    loaded = load_package(pkg, model_name, lambda n: pm.find(n) or pytest.fail(f"package {n} not installed"))
    assert not loaded.warnings and loaded.urdf_path.is_file()

    validate = ["validate", str(pkg), *same, "-q"]
    assert main(validate + (["--queries", "1", "--time", "1"] if name == "panda" else ["--no-dynamic"])) == 0
    group, pose = rep["named_poses"][0].split("/")
    assert main(["plan", str(pkg), *same, "--group", group, "--goal", pose, "--time", "1", "-q"]) == 0
    audit = ["audit", str(r.urdf), str(pkg), *same, "--samples", "300", "--budget-s", "1", "--jobs", "1", "-q"]
    assert main(audit) == 0
    html = tmp_path / "r.html"
    assert main(["report", str(r.urdf), "--package", str(pkg), *same, "-o", str(html), "--no-pictures", "-q"]) == 0
    assert_no_machine_paths(pkg, tmp_path, r.share, REPO)


def test_summary_says_it_loads_and_how_to_check_it(erd, tmp_path, capsys):
    r = erd("ur5")
    d = r.share / "example-robot-data"
    pkg = tmp_path / "ur5_moveit_config"
    assert main(["generate", str(r.urdf), "-o", str(pkg), "--samples", "200", *flags(f"example-robot-data={d}")]) == 0
    out = capsys.readouterr().out
    assert (
        f"loads as MoveIt will load it; check it with: setup-assist validate {pkg} --package-path example-robot-data={d}\n"
        in out
    )
    for bad in (f"a={tmp_path / 'nope'}", "a=", "=x", "9bad"):  # clear usage errors, nothing written
        assert main(["generate", str(r.urdf), "-o", str(tmp_path / "x"), "--description-package", bad]) == 2
    assert not (tmp_path / "x").exists()


def test_an_old_package_naming_the_package_xml_name_still_validates(erd, tmp_path):
    """``$(find example_robot_descriptions)`` (what generate wrote before) resolves with the same flag."""
    r = erd("ur5")
    same = flags(f"example-robot-data={r.share / 'example-robot-data'}")
    pkg = tmp_path / "ur5_moveit_config"
    gen(r.urdf, pkg, *same, samples=300)
    x = pkg / "config/ur5.urdf.xacro"
    x.write_text(x.read_text().replace("$(find example-robot-data)", "$(find example_robot_descriptions)"))
    assert main(["validate", str(pkg), *same, "--no-dynamic", "-q"]) == 0


@pytest.mark.parametrize("root", ["share", "package dir"])
def test_a_search_root_flag_works_too(root, erd, tmp_path):
    """``--package-path SHARE`` or ``--package-path SHARE/example-robot-data``: the name written is the
    ament index one, and the same flag validates (the package dir answers to its directory name too)."""
    r = erd("ur5")
    same = flags(r.share if root == "share" else r.share / "example-robot-data")
    pkg = tmp_path / "ur5_moveit_config"
    rep = gen(r.urdf, pkg, *same, samples=300)
    assert rep["urdf"]["package"] == "example-robot-data"
    assert main(["validate", str(pkg), *same, "--no-dynamic", "-q"]) == 0


# ---------------------------------------------------------------------------------------------
# no machine paths; moved packages


def test_moved_package_validates_where_it_lands(erd, tmp_path):
    r = erd("ur5")
    same = flags(f"example-robot-data={r.share / 'example-robot-data'}")
    first = tmp_path / "a" / "ur5_moveit_config"
    gen(r.urdf, first, *same, samples=300)
    moved = tmp_path / "elsewhere" / "deeper" / "ur5_moveit_config"
    moved.parent.mkdir(parents=True)
    shutil.move(str(first), str(moved))
    shutil.rmtree(tmp_path / "a")
    assert main(["validate", str(moved), *same, "--no-dynamic", "-q"]) == 0


def test_robot_outside_any_package_is_vendored_and_moves_freely(tmp_path, demo_model, capsys):
    """The default for a file outside a package: copied in with its meshes; no flags needed afterwards."""
    src = tmp_path / "downloads" / "demo.urdf"
    src.parent.mkdir()
    src.write_text(demo_model.urdf_xml)  # package:// and file:// mesh URIs into robots/demo_arm
    pkg = tmp_path / "out" / "demo_arm_moveit_config"
    rep = gen(src, pkg, *flags(REPO / "robots"), samples=500)
    assert rep["urdf"] == {
        "package": "demo_arm_moveit_config",
        "relative_path": "description/urdf/demo_arm.urdf",
        "xacro_args": {},
        "vendored": True,
    }
    assert "urdf-vendored" in {d["code"] for d in rep["diagnostics"]}
    meshes = sorted(p.relative_to(pkg).as_posix() for p in (pkg / "description/meshes").rglob("*") if p.is_file())
    assert "description/meshes/demo_arm_description/meshes/visual/gripper_base.stl" in meshes  # a file:// URI
    assert (pkg / meshes[0]).read_bytes() == (REPO / "robots/demo_arm" / meshes[0].split("/", 3)[3]).read_bytes()
    assert_no_machine_paths(pkg, tmp_path, REPO)

    moved = tmp_path / "ws" / "src" / "demo_arm_moveit_config"
    moved.parent.mkdir(parents=True)
    shutil.move(str(pkg), str(moved))
    shutil.rmtree(tmp_path / "downloads")
    assert main(["validate", str(moved), "--no-dynamic", "-q"]) == 0
    # moveit_configs_utils' rules: the description is found in the package itself
    pm = PackageMap.from_options([f"demo_arm_moveit_config={moved}"], environ={})
    loaded = load_package(moved, "demo_arm", lambda n: pm.find(n) or pytest.fail(f"package {n} looked up"))
    assert loaded.urdf_path == moved / "config/demo_arm.urdf.xacro" and not loaded.warnings


def test_description_package_option(tmp_path, demo_xacro, demo_model):
    """``--description-package NAME=DIR``: the config refers to that package; a file outside it is refused."""
    desc = tmp_path / "my_desc_dir"
    (desc / "urdf").mkdir(parents=True)
    (desc / "urdf/demo.urdf").write_text(demo_model.urdf_xml)
    pkg = tmp_path / "cfg"
    rep = gen(desc / "urdf/demo.urdf", pkg, "--description-package", f"my_desc={desc}", *flags(REPO / "robots"))
    assert rep["urdf"]["package"] == "my_desc" and rep["urdf"]["relative_path"] == "urdf/demo.urdf"
    assert rep["validate_package_paths"][:2] == [str(REPO / "robots"), f"my_desc={desc}"]
    assert main(["validate", str(pkg), *flags(*rep["validate_package_paths"]), "--no-dynamic", "-q"]) == 0
    assert_no_machine_paths(pkg, tmp_path, REPO)
    with pytest.raises(SystemExit) as e:
        main(
            [
                "generate",
                str(demo_xacro),
                "-o",
                str(tmp_path / "x"),
                "--description-package",
                "a",
                "--vendor-description",
            ]
        )
    assert e.value.code == 2
    rc = main(["generate", str(demo_xacro), "-o", str(tmp_path / "y"), "--description-package", f"my_desc={desc}"])
    assert rc == 2


# ---------------------------------------------------------------------------------------------
# generate proves its output loads

IPF_XACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="ipf">
  <xacro:arg name="initial_positions_file" default="$(find ipf_description)/config/start.yaml"/>
  <xacro:property name="start" value="${xacro.load_yaml('$(arg initial_positions_file)')}"/>
  <link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <xacro:macro name="seg" params="n parent z">
    <joint name="j${n}" type="revolute"><parent link="${parent}"/><child link="l${n}"/>
      <origin xyz="0 0 ${z}"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="l${n}"><collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.03" length="0.3"/></geometry>
      </collision></link>
  </xacro:macro>
  <xacro:seg n="1" parent="base" z="${start['base_height']}"/>
  <xacro:seg n="2" parent="l1" z="0.3"/>
  <xacro:seg n="3" parent="l2" z="0.3"/>
</robot>
"""


def _ipf_package(root: Path) -> Path:
    d = root / "ipf_description"
    (d / "urdf").mkdir(parents=True)
    (d / "config").mkdir()
    (d / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="3"><name>ipf_description</name></package>\n'
    )
    (d / "config/start.yaml").write_text("base_height: 0.1\n")
    (d / "urdf/ipf.urdf.xacro").write_text(IPF_XACRO)
    return d / "urdf/ipf.urdf.xacro"


def test_robot_declaring_initial_positions_file_generates_a_package_that_loads(tmp_path):
    xacro = _ipf_package(tmp_path / "ws")
    pkg = tmp_path / "ws" / "ipf_moveit_config"
    gen(xacro, pkg, samples=300)
    wrapper = (pkg / "config/ipf.urdf.xacro").read_text()
    assert '<xacro:arg name="initial_positions_file"' not in wrapper  # the robot's own argument keeps its default
    assert '<xacro:arg name="moveit_initial_positions_file" default="initial_positions.yaml" />' in wrapper
    assert 'initial_positions_file="$(arg moveit_initial_positions_file)"' in wrapper
    assert main(["validate", str(pkg), "--no-dynamic", "-q"]) == 0  # the sibling description is found


def test_broken_wrapper_makes_generate_exit_1_with_the_reason(tmp_path, demo_xacro, monkeypatch, capsys):
    from setup_assist.emit import context

    real = context.urdf_xacro_context

    def broken(inp):
        c = real(inp)
        return {**c, "urdf_location": c["urdf_location"].replace("demo_arm.urdf.xacro", "no_such_robot.urdf.xacro")}

    monkeypatch.setattr(context, "urdf_xacro_context", broken)
    rc = main(["generate", str(demo_xacro), "-o", str(tmp_path / "pkg"), "--samples", "200", "--jobs", "1", "-q"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "does not load as MoveIt will load it" in err and "no_such_robot.urdf.xacro" in err


def test_shadowing_wrapper_is_caught_by_the_self_check(tmp_path, monkeypatch, capsys):
    """The known failure, reproduced by switching the fix off: generate exits 1 with xacro's reason."""
    import setup_assist.emit.description as d

    monkeypatch.setattr(d, "declared_xacro_args", lambda model, packages: frozenset())
    xacro = _ipf_package(tmp_path / "ws")
    rc = main(["generate", str(xacro), "-o", str(tmp_path / "ws" / "ipf_moveit_config"), "--samples", "200", "-q"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "does not load as MoveIt will load it" in err and "initial_positions.yaml" in err


REALPKGS = (REPO.parent / "shared" / "realpkgs" / "moveit_resources").resolve()


@pytest.mark.parametrize("robot", ["panda", "fanuc"])
def test_real_description_package_is_referred_to_as_msa_does(robot, tmp_path):
    """On moveit_resources' descriptions the reference is what the real Setup Assistant wrote."""
    if not REALPKGS.is_dir():
        pytest.skip(f"{REALPKGS} is absent (real MoveIt packages, see /work/shared/realpkgs/README.md)")
    urdf = REALPKGS / f"{robot}_description" / "urdf" / f"{robot}.urdf"
    pkg = tmp_path / f"{robot}_moveit_config"
    rep = gen(urdf, pkg, samples=300)
    real = yaml.safe_load((REALPKGS / f"{robot}_moveit_config" / ".setup_assistant").read_text())
    want = real["moveit_setup_assistant_config"]["URDF"]
    assert (rep["urdf"]["package"], rep["urdf"]["relative_path"]) == (want["package"], want["relative_path"])
    assert rep["validate_package_paths"] == [f"{want['package']}={REALPKGS / f'{robot}_description'}"]
    assert main(["validate", str(pkg), *flags(REALPKGS), "--no-dynamic", "-q"]) == 0
    assert_no_machine_paths(pkg, tmp_path, REALPKGS)


def test_regenerating_from_the_vendored_copy_keeps_it(tmp_path, demo_model):
    """The original is gone; the package is regenerated from its own description/ copy: same reference,
    meshes kept, and a second run is byte-identical."""
    src = tmp_path / "dl" / "demo.urdf"
    src.parent.mkdir()
    src.write_text(demo_model.urdf_xml)
    pkg = tmp_path / "demo_arm_moveit_config"
    gen(src, pkg, *flags(REPO / "robots"), samples=300)
    shutil.rmtree(tmp_path / "dl")
    meshes = sorted(p for p in (pkg / "description/meshes").rglob("*") if p.is_file())
    copy = pkg / "description/urdf/demo_arm.urdf"
    rep = gen(copy, pkg, samples=300)
    assert rep["urdf"]["package"] == "demo_arm_moveit_config"
    assert rep["urdf"]["relative_path"] == "description/urdf/demo_arm.urdf"
    assert not [f for f in rep["files"] if f["action"] == "removed"]
    assert sorted(p for p in (pkg / "description/meshes").rglob("*") if p.is_file()) == meshes
    assert "install(DIRECTORY description" in (pkg / "CMakeLists.txt").read_text()
    before = {p: p.read_bytes() for p in pkg.rglob("*") if p.is_file()}
    rep = gen(copy, pkg, samples=300)
    assert {f["action"] for f in rep["files"]} == {"unchanged"}
    assert {p: p.read_bytes() for p in pkg.rglob("*") if p.is_file()} == before
    assert main(["validate", str(pkg), "--no-dynamic", "-q"]) == 0


def test_vendored_copy_writes_package_paths_as_find_and_refuses_other_machine_paths(tmp_path, capsys):
    """Absolute paths inside the expanded URDF (a controllers file, say): ``$(find pkg)`` when a known
    package holds them, else a refusal that names the options to use."""
    bringup = tmp_path / "ws" / "bringup"
    (bringup / "config").mkdir(parents=True)
    (bringup / "package.xml").write_text("<package><name>my_bringup</name></package>")
    (bringup / "config/ctrl.yaml").write_text("{}\n")
    loose = tmp_path / "loose.yaml"
    loose.write_text("{}\n")
    robot = (
        '<robot name="two"><link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
        '</link><link name="b"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.05"/></geometry>'
        '</collision></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "<gazebo><plugin><parameters>{}</parameters></plugin></gazebo></robot>\n"
    )
    src = tmp_path / "dl" / "two.urdf"
    src.parent.mkdir()
    src.write_text(robot.format(bringup / "config/ctrl.yaml"))
    pkg = tmp_path / "out" / "two_moveit_config"
    gen(src, pkg, *flags(tmp_path / "ws"), samples=200)
    text = (pkg / "description/urdf/two.urdf").read_text()
    assert "<parameters>$(find my_bringup)/config/ctrl.yaml</parameters>" in text
    assert "<exec_depend>my_bringup</exec_depend>" in (pkg / "package.xml").read_text()
    assert_no_machine_paths(pkg, tmp_path)
    assert main(["validate", str(pkg), *flags(tmp_path / "ws"), "--no-dynamic", "-q"]) == 0

    src.write_text(robot.format(loose))
    capsys.readouterr()
    rc = main(["generate", str(src), "-o", str(tmp_path / "out2"), "--samples", "200", "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and str(loose) in err and "--description-package" in err and "--package-path" in err
    assert not (tmp_path / "out2").exists() or not any((tmp_path / "out2").rglob("*.urdf"))


def test_wrapper_with_other_collision_geometry_is_caught(tmp_path, monkeypatch, capsys):
    """The package must load the very geometry the collision matrix was computed on."""
    from setup_assist.emit import context

    xacro = _ipf_package(tmp_path / "ws")
    fat = xacro.with_name("ipf_fat.urdf.xacro")
    fat.write_text(IPF_XACRO.replace('radius="0.03"', 'radius="0.05"'))
    real = context.urdf_xacro_context
    monkeypatch.setattr(
        context,
        "urdf_xacro_context",
        lambda inp: {**real(inp), "urdf_location": real(inp)["urdf_location"].replace("ipf.urdf", "ipf_fat.urdf")},
    )
    rc = main(["generate", str(xacro), "-o", str(tmp_path / "ws" / "ipf_moveit_config"), "--samples", "200", "-q"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "other collision geometry than the robot the collision matrix was computed for" in err
    assert "link 'l1'" in err


OTHER_ERD = sorted(set(corpus.ROBOTS) - set(ERD_ROBOTS))


@pytest.mark.slow
@pytest.mark.erd
@pytest.mark.parametrize("name", OTHER_ERD)
def test_every_erd_robot_makes_a_package_that_loads_anywhere(name, erd, tmp_path):
    """Every corpus robot: generated with NAME=DIR (every other one vendored), moved, validated there."""
    r = erd(name)
    same = flags(f"example-robot-data={r.share / 'example-robot-data'}")
    vendor = OTHER_ERD.index(name) % 2 == 1
    pkg = tmp_path / "a" / "cfg"
    # portability, not the matrix: --no-falsify (with 200 samples tiago has ~1,400 candidates)
    rep = gen(r.urdf, pkg, *same, *(["--vendor-description"] if vendor else []), "--no-falsify", samples=200)
    assert rep["urdf"]["vendored"] == vendor
    assert rep["urdf"]["package"] == (rep["package_name"] if vendor else "example-robot-data")
    assert_no_machine_paths(pkg, tmp_path, r.share, REPO)
    moved = tmp_path / "b" / "c" / "cfg"
    moved.parent.mkdir(parents=True)
    shutil.move(str(pkg), str(moved))
    assert main(["validate", str(moved), *([] if vendor else same), "--no-dynamic", "-q"]) == 0
