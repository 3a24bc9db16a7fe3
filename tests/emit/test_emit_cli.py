"""``setup-assist generate`` in-process: output, JSON report, errors, named-pose collision checks."""

from __future__ import annotations

import json

import pytest
from emit_helpers import REPO, generate

from setup_assist.cli import main
from setup_assist.emit import PoseCollisionError, parse_spec

FOLDED = "named_poses:\n  folded:\n    group: arm\n    joints: {joint_2: -1.5, joint_3: 1.4}\n"


def test_cli_writes_reports_and_regenerates(tmp_path, demo_xacro, capsys):
    out = tmp_path / "pkg"
    rc = main(["generate", str(demo_xacro), "-o", str(out), "--samples", "500", "--json", str(tmp_path / "r.json")])
    assert rc == 0
    text = capsys.readouterr().out
    assert "package demo_arm_moveit_config (jazzy)" in text
    assert "ACM: computed from 500 samples (seed 0, geometry hull for Never, mesh for Default/Always)" in text
    assert "Targeted search (32 restarts per Never candidate" in text  # the collisions policy, at defaults
    assert "wrote config/demo_arm.srdf" in text and "wrote launch/demo.launch.py" in text
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["acm"]["source"] == "computed" and rep["package_name"] == "demo_arm_moveit_config"
    assert {f["path"] for f in rep["files"]} >= {"config/demo_arm.srdf", "config/kinematics.yaml", ".setup_assistant"}
    assert rep["groups"]["arm"]["joints"] == ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]

    (out / "config/joint_limits.yaml").write_text((out / "config/joint_limits.yaml").read_text() + "# my note\n")
    rc = main(["generate", str(demo_xacro), "-o", str(out), "--samples", "500", "--ros-distro", "humble"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "ACM: reused from the existing SRDF" in text
    assert "kept config/joint_limits.yaml: you edited it; the new version is in config/joint_limits.yaml.new" in text
    assert "updated config/ompl_planning.yaml" in text  # humble schema


def test_cli_json_to_stdout_only(tmp_path, demo_xacro, capsys):
    rc = main(["generate", str(demo_xacro), "-o", str(tmp_path / "p"), "--samples", "200", "--json", "-"])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["package_dir"] == str(tmp_path / "p")


def test_cli_spec_error_is_located(tmp_path, demo_xacro, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text("groups:\n  arm:\n    chain: {base: base_link, tip: tool9}\n")
    rc = main(["generate", str(demo_xacro), "-o", str(tmp_path / "p"), "--samples", "200", "--spec", str(spec)])
    assert rc == 1
    err = capsys.readouterr().err
    assert err.startswith(f"error: {spec}:2: groups.arm: unknown link 'tool9' (did you mean 'tool0'?)")
    assert not (tmp_path / "p" / "config").exists() or not any((tmp_path / "p" / "config").iterdir())


def test_cli_pose_in_collision(tmp_path, demo_xacro, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text(FOLDED)
    rc = main(["generate", str(demo_xacro), "-o", str(tmp_path / "p"), "--samples", "200", "--spec", str(spec)])
    assert rc == 1
    err = capsys.readouterr().err
    assert f"error: {spec}:2: named pose 'folded' of group 'arm' is in collision (upper_arm_link/wrist_1_link" in err


def test_pose_in_collision_allowed_by_a_user_entry(tmp_path, demo_model):
    out = tmp_path / "p"
    with pytest.raises(PoseCollisionError) as ei:
        generate(demo_model, out, spec=parse_spec(FOLDED, path="s.yaml"), samples=200)
    assert ("upper_arm_link", "wrist_1_link") in ei.value.pairs and ei.value.line == 2
    assert not (out / ".setup_assist_manifest.json").exists()  # nothing written on error
    generate(demo_model, out, samples=200)
    srdf = out / "config/demo_arm.srdf"
    user = "".join(
        f'    <disable_collisions link1="{a}" link2="{b}" reason="User"/>\n' for a, b in sorted(ei.value.pairs)
    )
    srdf.write_text(srdf.read_text().replace("</robot>", user + "</robot>"))
    res = generate(demo_model, out, spec=parse_spec(FOLDED), samples=200)  # the contact is now intended
    assert ("arm", "folded") in {(s.group, s.name) for s in res.semantics.srdf.group_states}


def test_unknown_distro_and_bad_numbers(tmp_path, demo_xacro, capsys):
    with pytest.raises(SystemExit) as e:
        main(["generate", str(demo_xacro), "-o", str(tmp_path / "p"), "--ros-distro", "rolling"])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        main(["generate", str(demo_xacro), "-o", str(tmp_path / "p"), "--samples", "-5"])
    assert e.value.code == 2



def test_dev_demo_command_default_samples(tmp_path, capsys):
    """What ``./dev demo`` runs (default 100000 samples), timed."""
    import time

    t0 = time.perf_counter()
    rc = main(
        [
            "generate",
            str(REPO / "robots/demo_arm/urdf/demo_arm.urdf.xacro"),
            "-o",
            str(tmp_path / "demo_arm_moveit_config"),
        ]
    )
    dt = time.perf_counter() - t0
    assert rc == 0
    assert "ACM: computed from 100000 samples" in capsys.readouterr().out
    # ~1 s alone on 2 cores: the bound holds beside the other tests of a parallel run (./dev test)
    assert dt < 30, f"./dev demo took {dt:.1f} s"
