"""One YAML and one JSON loader: alias bombs, deep nesting, huge integers, wrong types, bad encodings."""

from __future__ import annotations

import json
import shutil

import pytest
import yaml
from hostile_helpers import chain_urdf, run_limited
from hypothesis import given, settings
from hypothesis import strategies as st

from setup_assist import readers
from setup_assist.cli import main
from setup_assist.errors import ConfigPackageError
from setup_assist.readers import YamlLimitError, load_json, load_yaml
from setup_assist.runtime.yamlsrc import read_yaml


def bomb(levels: int = 9, width: int = 9) -> str:
    """The classic "billion laughs": ``width ** levels`` strings from about 1 KB of YAML."""
    names = [f"n{k}" for k in range(levels)]
    text = f"{names[0]}: &{names[0]} [" + ", ".join(['"lol"'] * width) + "]\n"
    for k in range(1, levels):
        text += f"{names[k]}: &{names[k]} [" + ", ".join([f"*{names[k - 1]}"] * width) + "]\n"
    return text


def test_bomb_is_small_and_refused_with_its_line():
    text = bomb()
    assert len(text) < 1100
    with pytest.raises(YamlLimitError) as ei:
        load_yaml(text, "b.yaml")
    assert "alias" in ei.value.message and ei.value.path == "b.yaml" and ei.value.line is not None


@pytest.mark.parametrize(("levels", "width"), [(2, 3), (3, 9), (5, 10), (6, 10), (7, 7)])
def test_refused_exactly_when_the_expansion_is_over_the_limit(levels, width):
    # nodes once expanded: each level-k list holds width copies of level k-1, plus itself
    per = [width + 1]
    for _ in range(1, levels):
        per.append(width * per[-1] + 1)
    total = sum(per) + 2 * levels + 1  # + the keys and the top mapping
    text = bomb(levels, width)
    if total > readers.YAML_MAX_NODES:
        with pytest.raises(YamlLimitError):
            load_yaml(text)
    else:
        assert load_yaml(text) == yaml.safe_load(text)


def test_recursive_alias_refused():
    with pytest.raises(YamlLimitError, match="recursive"):
        load_yaml("a: &x [1, *x]\n")


@pytest.mark.parametrize("depth", [65, 1000, 100_000])
def test_deep_nesting_refused_not_recursion_error(depth):
    with pytest.raises(YamlLimitError, match="deeper than"):
        load_yaml("a: " + "[" * depth + "]" * depth)
    with pytest.raises(YamlLimitError, match="deeper than"):
        load_json("[" * depth + "]" * depth)


@pytest.mark.parametrize("text", ["a: " + "1" * 500, "a: -" + "9" * 5000, "a: 9223372036854775808", "a: 0x" + "f" * 17])
def test_integers_beyond_64_bits_refused_with_the_line(text):
    with pytest.raises(YamlLimitError, match="out of range") as ei:
        load_yaml("x: 1\n" + text, "i.yaml")
    assert ei.value.line == 2


def test_int64_bounds_accepted():
    assert load_yaml("a: 9223372036854775807\nb: -9223372036854775808\n") == {"a": 2**63 - 1, "b": -(2**63)}
    with pytest.raises(YamlLimitError):
        load_json('{"a": ' + "1" * 500 + "}")
    assert load_json('{"a": -9223372036854775808, "b": "[[[[", "c": 1.5e300}') == {
        "a": -(2**63),
        "b": "[[[[",
        "c": 1.5e300,
    }


_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**63), 2**63 - 1), st.floats(allow_nan=False), st.text(max_size=20)
)
_docs = st.recursive(
    _scalars,
    lambda c: st.one_of(st.lists(c, max_size=5), st.dictionaries(st.text(max_size=8), c, max_size=5)),
    max_leaves=30,
)


@settings(max_examples=150, deadline=None)
@given(_docs)
def test_same_result_as_pyyaml_safe_load_within_the_limits(doc):
    text = yaml.safe_dump(doc)
    assert load_yaml(text) == yaml.safe_load(text)
    j = json.dumps(doc)
    assert load_json(j) == json.loads(j)


def test_package_yaml_bomb_is_a_clear_error(tmp_path):
    p = tmp_path / "kinematics.yaml"
    p.write_text(bomb())
    with pytest.raises(ConfigPackageError, match="alias bomb") as ei:
        read_yaml(p)
    assert ei.value.path == str(p) and ei.value.line


def test_package_yaml_not_utf8_names_the_line(tmp_path):
    p = tmp_path / "joint_limits.yaml"
    p.write_bytes(b"a: 1\nb: \xff\xfe\n")
    with pytest.raises(ConfigPackageError, match="not UTF-8") as ei:
        read_yaml(p)
    assert ei.value.line == 2


def test_validate_with_a_bomb_in_the_package_stays_bounded(arm_pkg, tmp_path):
    pkg = tmp_path / "pkg"
    shutil.copytree(arm_pkg, pkg, symlinks=True)
    (pkg / "config" / "kinematics.yaml").write_text(bomb())
    rc, err = run_limited(["validate", str(pkg), "--no-dynamic"])
    assert rc == 1 and "kinematics.yaml" in err and "alias bomb" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        (bomb(), "alias bomb"),
        ("- " + "[" * 200 + "]" * 200 + "\n", "deeper than"),
        ("- {name: s, type: sphere, size: [" + "1" * 500 + "]}\n", "out of range"),
        ("- {name: s, type: sphere, size: [abc]}\n", "size must be a list of numbers"),
        ("- {name: s, type: box, size: [1, 1, 1], pose: [a, b, c]}\n", "bad pose"),
        ("- {name: s, type: box, size: [1, 1, 1], pose: {position: 5}}\n", "bad pose"),
        ("- {name: s, type: box, size: [1, 1, 1], pose: [1e300, 0, 0]}\n", "bad pose"),
        ("- {name: s, type: box, size: [1e200, 1, 1]}\n", "beyond"),
        ("- {name: s, type: mesh, mesh: part.stl, scale: abc}\n", "scale must be"),
        ("- {name: s, type: mesh, mesh: part.stl, scale: [1, 1]}\n", "scale must be"),
        ("- {name: s, type: mesh, mesh: part.stl, scale: [1e200, 1e200, 1e200]}\n", "beyond"),
        ("- {name: s, type: mesh, mesh: quad.stl, scale: [1, 1, nan]}\n", "scale must be"),
        ("- {name: s, type: mesh, mesh: missing.stl}\n", "does not exist"),
        ("{objects: 5}\n", "must be a list"),
    ],
)
def test_bad_scene_files_are_clear_usage_errors(arm_pkg, tmp_path, capsys, body, needle):
    from hostile_mutate import DEGENERATE_MESHES, cube_stl

    (tmp_path / "part.stl").write_bytes(cube_stl())
    (tmp_path / "quad.stl").write_bytes(DEGENERATE_MESHES["quad.stl"])
    scene = tmp_path / "scene.yaml"
    scene.write_text(body)
    rc = main(["plan", str(arm_pkg), "-g", "arm", "--goal-joints", "j0=0.5", "--scene", str(scene), "-q"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert str(scene) in err and needle in err and "Traceback" not in err and "internal error" not in err


def test_scene_text_format_with_huge_numbers(arm_pkg, tmp_path, capsys):
    scene = tmp_path / "s.scene"
    scene.write_text("s\n* box\n" + "1" * 500 + " 0 0\n0 0 0 1\n1\nbox\n1 1 1\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n.\n")
    rc = main(["plan", str(arm_pkg), "-g", "arm", "--goal-joints", "j0=0.5", "--scene", str(scene), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and f"{scene}:3" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("body", "needle"),
    [(bomb(), "alias bomb"), ("package: {name: " + "[" * 100 + "]" * 100 + "}\n", "deeper than"),
     ("version: " + "1" * 500 + "\n", "out of range")],
)  # fmt: skip
def test_bad_spec_files_are_clear_errors(tmp_path, capsys, body, needle):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(chain_urdf(2, 1.0))
    spec = tmp_path / "spec.yaml"
    spec.write_text(body)
    rc = main(["generate", str(urdf), "--spec", str(spec), "-o", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and f"{spec}:" in err and needle in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_missing_spec_is_exit_2(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(chain_urdf(2, 1.0))
    assert main(["generate", str(urdf), "--spec", str(tmp_path / "missing.yaml"), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "missing.yaml" in err and ("not found" in err or "does not exist" in err)


def test_non_utf8_srdf_for_collisions_names_file_and_line(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(chain_urdf(2, 1.0))
    srdf = tmp_path / "arm.srdf"
    srdf.write_bytes(b'<?xml version="1.0"?>\n<robot name="arm">\n<!-- caf\xe9 -->\n</robot>\n')
    rc = main(["collisions", str(urdf), "--srdf", str(srdf), "--samples", "20", "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and f"{srdf}:3" in err and "not UTF-8" in err and "Traceback" not in err


@pytest.mark.parametrize(
    "manifest",
    [
        {"files": ["config/x.yaml"]},
        {"files": {"config/kinematics.yaml": 5}},
        {"pending_new": "x"},
        [1, 2, 3],
        "[" * 10_000 + "]" * 10_000,
        '{"files": {"a": ' + "1" * 500 + "}}",
    ],
)
def test_manifest_with_wrong_types_is_ignored_not_a_crash(arm_pkg, tmp_path, capsys, manifest):
    from setup_assist.emit.write import MANIFEST_NAME

    pkg = tmp_path / "pkg"
    shutil.copytree(arm_pkg, pkg, symlinks=True)
    text = manifest if isinstance(manifest, str) else json.dumps(manifest)
    (pkg / MANIFEST_NAME).write_text(text)
    urdf = arm_pkg.parent / "arm.urdf"
    rc = main(["generate", str(urdf), "-o", str(pkg), "--samples", "300", "-q"])
    err = capsys.readouterr().err
    assert rc in (0, 1) and "Traceback" not in err and "internal error" not in err
    assert (arm_pkg.parent / "arm.urdf").read_text() == urdf.read_text()


def test_decomposition_manifest_too_deep_is_a_clear_error(tmp_path, capsys):
    from setup_assist.geometry.export import MANIFEST

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(chain_urdf(2, 1.0))
    d = tmp_path / "dec"
    d.mkdir()
    (d / MANIFEST).write_text("[" * 50_000 + "]" * 50_000)
    rc = main(
        ["collisions", str(urdf), "--geometry", "decomposed", "--decomposition-dir", str(d), "--samples", "20", "-q"]
    )
    err = capsys.readouterr().err
    assert rc in (1, 2) and "deeper than" in err and "Traceback" not in err
