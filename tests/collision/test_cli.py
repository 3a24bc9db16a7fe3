"""``setup-assist collisions``: outputs, SRDF updates, bad input."""

from __future__ import annotations

import json

import pytest

from setup_assist.cli import main
from setup_assist.srdf import parse_srdf

SRDF_IN = """<?xml version="1.0" encoding="UTF-8"?>
<robot name="demo_arm">
    <!-- my hand-written note -->
    <group name="arm">
        <chain base_link="base_link" tip_link="tool0"/>
    </group>
    <group_state name="home" group="arm">
        <joint name="joint_1" value="0"/>
    </group_state>
    <disable_collisions link1="base_link" link2="wrist_3_link" reason="User"/>
    <disable_collisions link1="base_link" link2="gripper_base" reason="Never"/>
</robot>
"""


def _run(capsys, *argv):
    rc = main(["collisions", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, out, err


def test_summary_table(capsys, demo_xacro):
    rc, out, err = _run(capsys, demo_xacro, "--samples", 500, "--jobs", 1)
    assert rc == 0, err
    assert "demo_arm: 10 links with collision geometry, 45 pairs" in out
    assert "Adjacent 9" in out
    assert "gripper_base       wrist_3_link       Adjacent" in out


def test_minimal_srdf_and_json(capsys, tmp_path, demo_xacro):
    srdf, rep = tmp_path / "out.srdf", tmp_path / "report.json"
    rc, out, err = _run(capsys, demo_xacro, "--samples", 800, "-o", srdf, "--json", rep, "-q")
    assert rc == 0, err
    assert out == ""
    s = parse_srdf(srdf)
    report = json.loads(rep.read_text())
    assert s.robot_name == "demo_arm" and not s.groups
    want = {(p["link1"], p["link2"]): p["reason"] for p in report["pairs"] if p["reason"]}
    assert {d.key: d.reason for d in s.disabled} == want
    text = srdf.read_text()
    assert 'reason="Adjacent"' in text and "DISABLE COLLISIONS" in text
    assert report["samples"] == 800 and report["seed"] == 0 and report["geometry"] == "hull"


def test_update_keeps_everything_but_the_acm(capsys, tmp_path, demo_xacro):
    src = tmp_path / "in.srdf"
    src.write_text(SRDF_IN)
    out_path = tmp_path / "out.srdf"
    rc, _, err = _run(capsys, demo_xacro, "--samples", 500, "--srdf", src, "-o", out_path)
    assert rc == 0, err
    text = out_path.read_text()
    assert "<!-- my hand-written note -->" in text
    assert '<chain base_link="base_link" tip_link="tool0"/>' in text and 'group_state name="home"' in text
    s = parse_srdf(out_path)
    d = {x.key: x.reason for x in s.disabled}
    assert d[("base_link", "wrist_3_link")] == "User"  # kept, though it collides sometimes
    assert ("base_link", "gripper_base") not in d  # the stale Never was recomputed: it collides
    assert d[("base_link", "shoulder_link")] == "Adjacent"
    assert src.read_text() == SRDF_IN  # input untouched


def test_jobs_do_not_change_the_bytes(capsys, tmp_path, demo_xacro):
    outs = {}
    for j in (1, 2):
        srdf, rep = tmp_path / f"j{j}.srdf", tmp_path / f"j{j}.json"
        rc, _, err = _run(
            capsys, demo_xacro, "--samples", 2500, "--seed", 9, "--jobs", j, "-o", srdf, "--json", rep, "-q"
        )
        assert rc == 0, err
        report = json.loads(rep.read_text())
        report.pop("elapsed_s")
        outs[j] = (srdf.read_bytes(), json.dumps(report, sort_keys=True))
    assert outs[1] == outs[2]


def test_srdf_of_another_robot_is_an_error(capsys, tmp_path, demo_xacro):
    src = tmp_path / "other.srdf"
    src.write_text(SRDF_IN.replace('name="demo_arm"', 'name="panda"'))
    rc, _, err = _run(capsys, demo_xacro, "--samples", 10, "--srdf", src, "-o", tmp_path / "x.srdf")
    assert rc == 1
    assert f"{src}: this SRDF is for robot 'panda' but the URDF is robot 'demo_arm'" in err
    assert not (tmp_path / "x.srdf").exists()


def test_unknown_link_in_srdf_is_reported_and_dropped(capsys, tmp_path, demo_xacro):
    src = tmp_path / "in.srdf"
    src.write_text(SRDF_IN.replace('link2="wrist_3_link" reason="User"', 'link2="wrist_9_link" reason="User"'))
    out_path = tmp_path / "out.srdf"
    rc, _, err = _run(capsys, demo_xacro, "--samples", 10, "--srdf", src, "-o", out_path)
    assert rc == 0
    assert f"{src}:10: warning: [srdf-unknown-link]" in err and "'wrist_9_link'" in err
    assert "wrist_9_link" not in out_path.read_text()


def test_malformed_srdf(capsys, tmp_path, demo_xacro):
    src = tmp_path / "bad.srdf"
    src.write_text("<robot name='demo_arm'><disable_collisions link1='a'/>")
    rc, _, err = _run(capsys, demo_xacro, "--samples", 10, "--srdf", src)
    assert rc == 1 and err.startswith("error: ") and str(src) in err


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--decomposition-dir", "x"], "only used with --geometry decomposed"),
    ],
)
def test_usage_errors(capsys, demo_xacro, argv, msg):
    rc, _, err = _run(capsys, demo_xacro, *argv)
    assert rc == 2 and msg in err


def test_bad_fraction_is_an_argparse_error(capsys, demo_xacro):
    with pytest.raises(SystemExit) as e:
        main(["collisions", str(demo_xacro), "--min-collision-fraction", "1.5"])
    assert e.value.code == 2
    assert "must be in (0, 1]" in capsys.readouterr().err


def test_json_to_stdout(capsys, demo_xacro):
    rc, out, _ = _run(capsys, demo_xacro, "--samples", 10, "--json", "-")
    assert rc == 0
    assert json.loads(out)["robot"] == "demo_arm"


def test_decomposed_on_demand_uses_the_cache(capsys, tmp_path, monkeypatch, demo_xacro):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    rep = tmp_path / "r.json"
    rc, _, err = _run(capsys, demo_xacro, "--samples", 300, "--geometry", "decomposed", "--json", rep)
    assert rc == 0, err
    data = json.loads(rep.read_text())
    assert data["geometry"] == "decomposed"
    # the concave wrist fork no longer touches the flange at the default state
    wrist = next(p for p in data["pairs"] if (p["link1"], p["link2"]) == ("wrist_1_link", "wrist_3_link"))
    assert wrist["reason"] == "Never"
    assert any((tmp_path / "xdg" / "setup_assist").rglob("*")), "decomposition cache not written"


def test_decomposed_from_a_decomposition_dir(capsys, tmp_path, demo_model, demo_xacro):
    from setup_assist.geometry import DecomposeOptions, decompose_robot, write_decomposition

    dec = decompose_robot(demo_model, DecomposeOptions(cache_dir=tmp_path / "cache", jobs=1, fidelity_samples=200))
    write_decomposition(dec, demo_model, tmp_path / "dec")
    rep = tmp_path / "r.json"
    rc, out, err = _run(
        capsys,
        demo_xacro,
        "--samples",
        300,
        "--geometry",
        "decomposed",
        "--decomposition-dir",
        tmp_path / "dec",
        "--json",
        rep,
    )
    assert rc == 0, err
    assert json.loads(rep.read_text())["geometry"] == "decomposed"
    rc, _, err = _run(capsys, demo_xacro, "--geometry", "decomposed", "--decomposition-dir", tmp_path / "nothing")
    assert rc != 0 and err.startswith("error: ")
