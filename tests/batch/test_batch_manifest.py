"""Manifests are untrusted: every problem is a ManifestError with the file and line, exit 2."""

from __future__ import annotations

import pytest

from setup_assist.batch import ManifestError, load_manifest
from setup_assist.batch.run import safe_child
from setup_assist.errors import UsageError


@pytest.fixture
def robot_file(tmp_path):
    p = tmp_path / "arm.urdf"
    p.write_text('<robot name="arm"><link name="a"/></robot>\n')
    return p


def _write(tmp_path, text):
    p = tmp_path / "m.yaml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("robots:\n  - path: arm.urdf\n  bad: [\n", 3, "not valid YAML"),
        ("robots:\n  - path: arm.urdf\nfleet: 1\n", 3, "unknown top-level key 'fleet'"),
        ("robots:\n  - path: arm.urdf\n    colour: red\n", 3, "unknown robot entry key 'colour'"),
        ("robots:\n  - path: nothere.urdf\n", 2, "robot file not found"),
        ("robots:\n  - path: arm.urdf\n  - path: arm.urdf\n", 3, "used twice"),
        ("robots:\n  - path: arm.urdf\n    name: ../escape\n", 3, "plain directory name"),
        ("robots:\n  - path: arm.urdf\n    name: a/b\n", 3, "plain directory name"),
        ("robots:\n  - path: arm.urdf\n    name: .hidden\n", 3, "plain directory name"),
        ("stages: [generate, deploy]\nrobots:\n  - arm.urdf\n", 1, "unknown stage(s) 'deploy'"),
        ("robots:\n  - path: arm.urdf\n    options:\n      samples: many\n", 4, "options.samples must be int"),
        ("robots:\n  - path: arm.urdf\n    options:\n      samples: -5\n", 4, "must be >= 0"),
        ("robots:\n  - path: arm.urdf\n    options: {speed: 3}\n", 3, "unknown options option 'speed'"),
        ("robots:\n  - path: arm.urdf\n    xacro_args: [a]\n", 3, "'xacro_args' must be a mapping"),
        ("defaults:\n  spec: nospec.yaml\nrobots:\n  - arm.urdf\n", 2, "spec file not found"),
        ("robots: []\n", 1, "non-empty list"),
        ("- arm.urdf\n", 1, "must be a mapping"),
        ("robots:\n  - path: arm.urdf\n    path: arm.urdf\n", 3, "duplicate key 'path'"),
    ],
)
def test_bad_manifest_names_file_and_line(tmp_path, robot_file, text, line, words):
    p = _write(tmp_path, text)
    with pytest.raises(ManifestError) as ei:
        load_manifest(p)
    e = ei.value
    assert e.path == str(p)
    assert e.line == line, str(e)
    assert words in e.message
    assert e.exit_code == 2


def test_paths_resolve_against_the_manifest_and_defaults_merge(tmp_path, robot_file):
    (tmp_path / "sub").mkdir()
    (tmp_path / "descr").mkdir()
    p = tmp_path / "sub" / "m.yaml"
    p.write_text(
        "stages: [report, generate]\n"
        "defaults:\n  package_paths: [../descr]\n  options: {samples: 10, seed: 3}\n  xacro_args: {a: '1'}\n"
        "robots:\n  - path: ../arm.urdf\n    options: {samples: 20}\n    xacro_args: {b: true}\n"
        "  - {path: ../arm.urdf, name: arm2, package_paths: []}\n",
        encoding="utf-8",
    )
    m = load_manifest(p)
    assert m.stages == ("generate", "report")  # pipeline order whatever the listing order
    a, b = m.robots
    assert a.name == "arm" and a.path == robot_file.resolve()
    assert a.package_paths == (str((tmp_path / "descr").resolve()),)
    assert a.options == {"samples": 20, "seed": 3}
    assert a.xacro_args == {"a": "1", "b": "true"}
    assert b.name == "arm2" and b.package_paths == () and b.options == {"samples": 10, "seed": 3}


def test_output_names_never_escape_out(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (out / "evil").symlink_to(outside)
    with pytest.raises(UsageError, match="outside the output directory"):
        safe_child(out, "evil")
    with pytest.raises(UsageError):
        safe_child(out, "..")
    assert safe_child(out, "arm") == (out / "arm").resolve()


def test_cli_bad_manifest_exits_2_with_location(tmp_path, robot_file, capsys):
    from setup_assist.cli import main

    p = _write(tmp_path, "robots:\n  - path: arm.urdf\n    colour: red\n")
    rc = main(["batch", str(p), "-o", str(tmp_path / "out"), "-q"])
    assert rc == 2
    err = capsys.readouterr().err
    assert f"{p}:3" in err and "colour" in err
    assert not (tmp_path / "out").exists()  # nothing written for a bad manifest


def test_cli_executor_usage_errors(tmp_path, robot_file, capsys):
    from setup_assist.cli import main

    p = _write(tmp_path, "robots:\n  - arm.urdf\n")
    assert main(["batch", str(p), "-o", str(tmp_path / "o"), "--executor", "dask"]) == 2
    assert "--scheduler" in capsys.readouterr().err
    assert main(["batch", str(p), "-o", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "only used with --executor dask" in capsys.readouterr().err
