"""``setup-assist plan`` end to end (in-process)."""

from __future__ import annotations

import json

import numpy as np

from setup_assist.cli import main


def _args(pkg, erd, *rest):
    return ["plan", str(pkg), "--package-path", str(erd.share), "--group", "arm", *rest]


def test_plan_json(panda_pkg, panda_erd, tmp_path, capsys):
    out = tmp_path / "plan.json"
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal", "left", "--seed", "2", "--json", str(out)))
    assert rc == 0
    assert "planned arm with RRTConnect" in capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["joint_names"] == [f"panda_joint{i}" for i in range(1, 8)]
    assert d["planner"] == "RRTConnect" and d["planner_type"] == "geometric::RRTConnect" and d["planning_time_s"] > 0
    pts = d["points"]
    assert pts[0]["time_from_start"] == 0.0 and all(len(p["positions"]) == 7 for p in pts)
    vmax = np.array([2.175] * 4 + [2.61] * 3) * 0.5
    assert np.all(np.abs([p["velocities"] for p in pts]) <= vmax + 1e-9)
    # same seed, same bytes
    out2 = tmp_path / "plan2.json"
    assert main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal", "left", "--seed", "2", "--json", str(out2), "-q")) == 0
    a, b = json.loads(out.read_text()), json.loads(out2.read_text())
    for k in ("planning_time_s", "timings_s"):
        a.pop(k), b.pop(k)
    assert a == b


def test_plan_joint_values_and_pose_goal(panda_pkg, panda_erd, capsys):
    rc = main(_args(panda_pkg, panda_erd, "--start-joints", "panda_joint1=0.5,panda_joint4=-2.0", "--goal-joints", "panda_joint1=-0.5,panda_joint4=-1.5"))
    assert rc == 0, capsys.readouterr()
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal-pose", "0.4,0.2,0.5,1,0,0,0"))
    assert rc == 0, capsys.readouterr()
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal-pose", "0.3,0.0,0.45,1,0,0,0", "--cartesian", "--eef-step", "0.01"))
    assert rc == 0 and "100.0% achieved" in capsys.readouterr().out


def test_plan_refusals(panda_pkg, panda_erd, tmp_path, capsys):
    rc = main(["plan", str(panda_pkg), "--package-path", str(panda_erd.share), "--group", "legs", "--goal", "ready"])
    assert rc == 1 and "unknown planning group 'legs'; groups: arm, arm_and_hand, hand" in capsys.readouterr().err
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal-pose", "0.3,0,0.45,1,0,0,0", "--cartesian", "--jump-threshold", "0"))
    assert rc == 1 and "jump_threshold 0 disables" in capsys.readouterr().err
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal-joints", "panda_joint9=1"))
    assert rc == 1 and "unknown joint 'panda_joint9'" in capsys.readouterr().err
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal", "left", "--planner", "SBL"))
    err = capsys.readouterr().err
    assert rc == 1 and "SBL" in err and "RRTConnect" in err
    rc = main(_args(panda_pkg, panda_erd, "--goal-joints", "bad"))
    assert rc == 2
    rc = main(["plan", str(tmp_path / "nope"), "--group", "arm", "--goal", "x"])
    assert rc == 2 and "not a directory" in capsys.readouterr().err
    # without --package-path the URDF's package is not found: say what to pass
    rc = main(["plan", str(panda_pkg), "--group", "arm", "--goal", "left"])
    assert rc == 2 and "--package-path example-robot-data=DIR" in capsys.readouterr().err


def test_plan_scene_start_inside_object(panda_pkg, panda_erd, panda_pm, tmp_path, capsys):
    q = panda_pm.named_state("arm", "ready")
    x, y, z = panda_pm.kin.forward(q)[panda_pm.model.link_index("panda_hand"), :3, 3]
    scene = tmp_path / "s.scene"
    scene.write_text(f"s\n* crate\n{x} {y} {z}\n0 0 0 1\n1\nbox\n0.3 0.3 0.3\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n.\n")
    rc = main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal", "left", "--scene", str(scene)))
    assert rc == 1 and "start state is inside world object(s) 'crate'" in capsys.readouterr().err
    far = tmp_path / "far.scene"
    far.write_text("s\n* wall\n2 0 0\n0 0 0 1\n1\nbox\n0.1 1 1\n0 0 0\n0 0 0 1\n0 0 0 0\n0\n.\n")
    assert main(_args(panda_pkg, panda_erd, "--start", "ready", "--goal", "left", "--scene", str(far), "--padding", "0.02", "-q")) == 0


def test_plan_generated_demo_arm_continuous_joint(demo_pkg, tmp_path, capsys):
    """The bundled robot's generated package plans; a continuous joint's value is wrapped."""
    out = tmp_path / "demo.json"
    rc = main(["plan", str(demo_pkg), "--group", "arm", "--start-joints", "joint_2=0.3,joint_6=4.0",
               "--goal-joints", "joint_1=1.0,joint_3=-0.5,joint_6=-3.0", "--json", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    d = json.loads(out.read_text())
    j6 = d["joint_names"].index("joint_6")
    assert abs(d["points"][0]["positions"][j6] - (4.0 - 2 * np.pi)) < 1e-9
    assert abs(d["points"][-1]["positions"][j6] + 3.0) < 1e-9
    rc = main(["plan", str(demo_pkg), "--group", "arm", "--goal-pose", "0.5,0.1,0.6,0,0.7071068,0,0.7071068", "-q"])
    assert rc == 0, capsys.readouterr().err
