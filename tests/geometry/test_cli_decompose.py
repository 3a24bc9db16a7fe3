"""``setup-assist decompose`` in-process."""

from __future__ import annotations

import json

import pytest
from geom_helpers import box, flat_square, l_shape, make_robot

from setup_assist.cli import main


def test_decompose_demo_writes_dir_table_and_json(demo_xacro, tmp_path, capsys):
    out, report = tmp_path / "out", tmp_path / "report.json"
    argv = ["decompose", str(demo_xacro), "-o", str(out), "--cache-dir", str(tmp_path / "c"), "--json", str(report)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "shoulder_link[0]" in text and "coacd" in text and "wrote " in text
    assert "demo_arm: 5 mesh elements" in text and "0/5 from cache" in text
    rep = json.loads(report.read_text())
    assert rep["totals"]["elements"] == 5 and rep["totals"]["decomposed"] == 2 and rep["totals"]["cache_hits"] == 0
    sh = next(e for e in rep["elements"] if e["link"] == "shoulder_link")
    assert sh["union_ratio"] < 1.05 < 2.0 < sh["hull_ratio"]
    assert (out / "demo_arm_collision.urdf").is_file() and (out / "decomposition.json").is_file()
    # second run: everything from the cache
    assert main(argv) == 0
    assert "5/5 from cache" in capsys.readouterr().out
    assert json.loads(report.read_text())["totals"]["cache_hits"] == 5


def test_json_to_stdout_and_xacro_args(demo_xacro, tmp_path, capsys):
    rc = main(
        [
            "decompose",
            str(demo_xacro),
            "-o",
            str(tmp_path / "o"),
            "--no-cache",
            "--json",
            "-",
            "--xacro-arg",
            "with_gripper:=false",
            "--xacro-arg",
            "prefix:=r_",
        ]
    )
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)  # only JSON on stdout
    assert {e["link"] for e in rep["elements"]} == {"r_shoulder_link", "r_upper_arm_link", "r_wrist_1_link"}
    assert (tmp_path / "o" / "meshes" / "r_shoulder_link").is_dir()


def test_strict_fails_on_fallback_and_bad_values_are_usage_errors(tmp_path, capsys):
    urdf = make_robot(tmp_path, {"flat": (flat_square(), None), "b": (box(), None)})
    base = ["decompose", str(urdf), "-o", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c")]
    assert main(base) == 0
    captured = capsys.readouterr()
    assert "fallback flat[0]:mesh" in captured.out and "mesh-flat" in captured.err
    assert main([*base, "--strict"]) == 1
    capsys.readouterr()
    assert main([*base, "--threshold", "3"]) == 2
    assert "threshold" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ei:  # argparse refuses it
        main([*base, "--jobs", "0"])
    assert ei.value.code == 2


def test_missing_robot_is_a_clear_error(tmp_path, capsys):
    rc = main(["decompose", str(tmp_path / "nope.urdf"), "-o", str(tmp_path / "o")])
    assert rc != 0 and rc != 3
    assert "does not exist" in capsys.readouterr().err


def test_time_budget_flag(tmp_path, capsys):
    urdf = make_robot(tmp_path, {"l": (l_shape(), None)})
    rc = main(["decompose", str(urdf), "-o", str(tmp_path / "o"), "--no-cache", "--time-budget", "0.01", "--json", "-"])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["elements"][0]["fallback_kind"] == "timeout" and rep["options"]["time_budget_s"] == 0.01
