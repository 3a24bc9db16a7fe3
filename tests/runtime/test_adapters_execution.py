"""The package's adapter chain (Humble and Jazzy styles) and execution through its controllers."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from pkgtools import JAZZY_OMPL_ADAPTERS, copy_package, edit

from setup_assist.cli import main
from setup_assist.runtime import PackageOptions, StateValidity, load_planning_model
from setup_assist.runtime.adapters import read_adapter_chain
from setup_assist.runtime.planner import PlanOptions
from setup_assist.runtime.request import PlanRequest, run_request

HUMBLE_OMPL_ADAPTERS = """request_adapters: >-
  default_planner_request_adapters/AddTimeOptimalParameterization
  default_planner_request_adapters/ResolveConstraintFrames
  default_planner_request_adapters/FixWorkspaceBounds
  default_planner_request_adapters/FixStartStateBounds
  default_planner_request_adapters/FixStartStateCollision
start_state_max_bounds_error: 0.1
jiggle_fraction: 0.05
"""


def _pkg(panda_pkg, tmp_path, adapters: str | None):
    pkg = copy_package(panda_pkg, tmp_path / "panda_moveit_config")
    if adapters is not None:
        ompl = pkg / "config" / "ompl_planning.yaml"
        text = ompl.read_text()
        head, _, rest = text.partition("planner_configs:\n")
        ompl.write_text("planning_plugins:\n  - ompl_interface/OMPLPlanner\n" + adapters + "planner_configs:\n" + rest)
        assert "request_adapters" not in head.replace("request_adapters", "", 1) or True
    return pkg


def _load(pkg, erd):
    return load_planning_model(pkg, PackageOptions(package_paths=erd.package_paths))


def _outside_start(pm, by: float):
    """``ready`` with panda_joint4 ``by`` beyond its upper bound."""
    q = pm.named_state("arm", "ready")
    i = pm.model.active_joint_names.index("panda_joint4")
    q[i] = pm.limits.position[i, 1] + by
    return q, i


def test_jazzy_chain(panda_pkg, panda_erd, tmp_path):
    pkg = _pkg(panda_pkg, tmp_path, JAZZY_OMPL_ADAPTERS)
    pm = _load(pkg, panda_erd)
    chain = read_adapter_chain(pm.layout, "ompl")
    assert chain.style == "jazzy" and not chain.diagnostics
    assert [a.short for a in chain.pre] == ["ResolveConstraintFrames", "ValidateWorkspaceBounds", "CheckStartStateBounds", "CheckStartStateCollision"]
    assert [a.short for a in chain.post] == ["AddTimeOptimalParameterization", "ValidateSolution", "DisplayMotionPath"]
    val = StateValidity(pm)
    opts = PlanOptions(seed=1, adapters=chain)
    res = run_request(pm, PlanRequest("arm", start="ready", goal="left"), val, opts)
    assert res.success and res.facts["time_parameterization"] == ["totg"] and res.adapters == chain.names
    # TOTG's resample_dt (0.1 s)
    assert np.allclose(np.diff(res.trajectory.time_from_start)[:-1], 0.1)
    # CheckStartStateBounds refuses a start slightly out of bounds (no fixing on Jazzy)
    from setup_assist.errors import PlanningError
    from setup_assist.runtime.planner import plan

    q, _ = _outside_start(pm, 0.02)
    with pytest.raises(PlanningError, match="CheckStartStateBounds"):
        plan(pm, "arm", q, pm.named_state("arm", "left"), val, opts)


def test_humble_chain(panda_pkg, panda_erd, tmp_path):
    pkg = _pkg(panda_pkg, tmp_path, HUMBLE_OMPL_ADAPTERS)
    pm = _load(pkg, panda_erd)
    chain = read_adapter_chain(pm.layout, "ompl")
    assert chain.style == "humble" and not chain.diagnostics
    assert [a.short for a in chain.pre] == ["ResolveConstraintFrames", "FixWorkspaceBounds", "FixStartStateBounds", "FixStartStateCollision"]
    assert [a.short for a in chain.post] == ["AddTimeOptimalParameterization"]
    assert chain.params["start_state_max_bounds_error"] == 0.1
    from setup_assist.runtime.planner import plan

    val = StateValidity(pm)
    opts = PlanOptions(seed=1, adapters=chain)
    # FixStartStateBounds: 0.02 beyond the bound (<= 0.1) is moved onto the bound, and planning works
    q, i = _outside_start(pm, 0.02)
    res = plan(pm, "arm", q, pm.named_state("arm", "left"), val, opts)
    assert res.success, res.message
    assert res.trajectory.positions[0][list(pm.group("arm").indices).index(i)] == pytest.approx(pm.limits.position[i, 1])
    assert any("FixStartStateBounds" in n for n in res.facts["notes"])
    # further out than start_state_max_bounds_error: not fixed, so the start is refused
    from setup_assist.errors import PlanningError

    q, _ = _outside_start(pm, 0.3)
    with pytest.raises(PlanningError, match="outside its bounds|invalid"):
        plan(pm, "arm", q, pm.named_state("arm", "left"), val, opts)


def test_humble_fix_start_state_collision(panda_pkg, panda_erd, tmp_path):
    from setup_assist.runtime.planner import plan

    pkg = _pkg(panda_pkg, tmp_path, HUMBLE_OMPL_ADAPTERS.replace("jiggle_fraction: 0.05", "jiggle_fraction: 0.1"))
    pm = _load(pkg, panda_erd)
    val = StateValidity(pm)
    g = pm.group("arm")
    # a start just inside a self-collision: bisect between a free and a colliding configuration
    rng = np.random.default_rng(0)
    lo, hi = pm.limits.position[g.indices, 0], pm.limits.position[g.indices, 1]
    free = pm.named_state("arm", "ready")
    hit = None
    for _ in range(500):
        c = free.copy()
        c[g.indices] = rng.uniform(lo, hi)
        if bool(val.in_collision(c[None])[0]):
            hit = c
            break
    assert hit is not None
    a, b = free, hit
    for _ in range(30):
        m = 0.5 * (a + b)
        if bool(val.in_collision(m[None])[0]):
            b = m
        else:
            a = m
    q = b  # colliding, within 1e-8 of a free state
    chain = read_adapter_chain(pm.layout, "ompl")
    res = plan(pm, "arm", q, pm.named_state("arm", "left"), val, PlanOptions(seed=3, adapters=chain))
    assert res.success, res.message
    assert np.allclose(res.path[0], q[g.indices])  # the original start stays first, as MoveIt prepends it
    assert any("FixStartStateCollision" in n for n in res.facts["notes"])
    # Jazzy's CheckStartStateCollision refuses the same start
    pkg2 = _pkg(panda_pkg, tmp_path / "j", JAZZY_OMPL_ADAPTERS)
    pm2 = _load(pkg2, panda_erd)
    from setup_assist.errors import PlanningError

    with pytest.raises(PlanningError, match="collision"):
        plan(pm2, "arm", q, pm2.named_state("arm", "left"), StateValidity(pm2), PlanOptions(adapters=read_adapter_chain(pm2.layout)))


def test_ruckig_adapter_in_chain(panda_pkg, panda_erd, tmp_path):
    pkg = _pkg(
        panda_pkg,
        tmp_path,
        JAZZY_OMPL_ADAPTERS.replace(
            "  - default_planning_response_adapters/ValidateSolution\n",
            "  - default_planning_response_adapters/AddRuckigTrajectorySmoothing\n  - default_planning_response_adapters/ValidateSolution\n",
        ),
    )
    pm = _load(pkg, panda_erd)
    chain = read_adapter_chain(pm.layout)
    res = run_request(pm, PlanRequest("arm", start="ready", goal="left"), StateValidity(pm), PlanOptions(seed=1, adapters=chain))
    assert res.success and res.facts["time_parameterization"] == ["totg", "ruckig"]
    assert any("1000 rad/s^3" in n for n in res.facts["notes"])


def test_unknown_adapter_is_a_finding(panda_pkg, panda_erd, tmp_path, capsys):
    from setup_assist.validate import ValidateOptions, validate_config

    pkg = _pkg(panda_pkg, tmp_path, JAZZY_OMPL_ADAPTERS.replace("CheckStartStateCollision", "CheckStartStateCollisions"))
    pm = _load(pkg, panda_erd)
    chain = read_adapter_chain(pm.layout)
    (d,) = [d for d in chain.diagnostics if d.code == "adapter-unknown"]
    assert "CheckStartStateCollisions" in d.message and "did you mean CheckStartStateCollision" in d.message
    assert d.path.endswith("ompl_planning.yaml") and d.line == 7
    # a response adapter under request_adapters cannot be loaded either
    pkg2 = _pkg(panda_pkg, tmp_path / "b", JAZZY_OMPL_ADAPTERS.replace(
        "  - default_planning_request_adapters/CheckStartStateCollision\n",
        "  - default_planning_request_adapters/CheckStartStateCollision\n  - default_planning_response_adapters/ValidateSolution\n"))
    (d2,) = read_adapter_chain(_load(pkg2, panda_erd).layout).diagnostics
    assert d2.code == "adapter-unknown" and "response adapter listed under request_adapters" in d2.message and d2.line == 8
    r = validate_config(pkg, ValidateOptions(package=PackageOptions(package_paths=panda_erd.package_paths), dynamic=False))
    assert any(f.code == "adapter-unknown" and f.line == 7 for f in r.findings)
    # plan refuses, naming the file and line (move_group would not start the pipeline)
    rc = main(["plan", str(pkg), "--package-path", str(panda_erd.share), "--group", "arm", "--start", "ready", "--goal", "left"])
    assert rc == 1
    assert "ompl_planning.yaml:7" in capsys.readouterr().err


def test_toppra_option_keeps_working(panda_pkg, panda_erd):
    pm = _load(panda_pkg, panda_erd)
    val = StateValidity(pm)
    a = run_request(pm, PlanRequest("arm", start="ready", goal="left"), val, PlanOptions(seed=1, adapters=read_adapter_chain(pm.layout)))
    b = run_request(
        pm, PlanRequest("arm", start="ready", goal="left"), val,
        PlanOptions(seed=1, adapters=read_adapter_chain(pm.layout), time_parameterization="toppra"),
    )
    assert a.facts["time_parameterization"] == ["totg"] and b.facts["time_parameterization"] == ["toppra"]
    assert np.array_equal(a.path, b.path)


# ---------------------------------------------------------------------------------------------
# execution


@pytest.fixture()
def demo_copy(demo_pkg, tmp_path):
    dst = tmp_path / "src"
    shutil.copytree(demo_pkg.parent, dst)
    return dst / demo_pkg.name


def _validate_ids(pkg):
    from setup_assist.validate import ValidateOptions, validate_config

    r = validate_config(pkg, ValidateOptions(dynamic=False))
    return {f.code: f for f in r.findings if f.severity == "error"}, r


def test_unmodified_demo_executes(demo_copy, capsys):
    errs, _ = _validate_ids(demo_copy)
    assert not [c for c in errs if c.startswith("execution-") or c.startswith("adapter-")], errs
    rc = main(["plan", str(demo_copy), "--group", "arm", "--goal-joints", "joint_1=1.0,joint_2=0.3", "--execute", "--json", "-"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    ex = d["execution"]
    assert ex["success"] and ex["status"] == "SUCCEEDED" and ex["controllers"] == ["arm_controller"]
    assert ex["finished_at_s"] <= ex["allowed_s"]
    assert 0 < max(ex["max_tracking_error"].values()) < 0.05


CONTROLLER_MUTATIONS = [
    # (file, old, new, expected id)
    ("moveit_controllers.yaml", "      - joint_6\n    action_ns: follow_joint_trajectory", "    action_ns: follow_joint_trajectory", "execution-joint-unowned"),
    ("moveit_controllers.yaml", "      - finger_left_joint\n", "      - finger_left_joint\n      - joint_1\n", "execution-joint-owned-twice"),
    ("moveit_controllers.yaml", "action_ns: follow_joint_trajectory", "action_ns: joint_trajectory", "execution-action-ns"),
    ("demo_arm.ros2_control.xacro", None, None, "execution-interface-missing"),
    (
        "moveit_controllers.yaml",
        "moveit_controller_manager:",
        "trajectory_execution:\n  allowed_execution_duration_scaling: 0.8\n\nmoveit_controller_manager:",
        "execution-duration-scaling",
    ),
]


@pytest.mark.parametrize("fname, old, new, code", CONTROLLER_MUTATIONS, ids=[m[3] for m in CONTROLLER_MUTATIONS])
def test_controller_mutations_fail_validate(demo_copy, fname, old, new, code):
    f = demo_copy / "config" / fname
    if code == "execution-interface-missing":
        text = f.read_text()
        i = text.index('<joint name="joint_2">')
        j = text.index("</joint>", i)
        block = text[i:j].replace('<state_interface name="velocity"/>', "")
        assert block != text[i:j]
        f.write_text(text[:i] + block + text[j:])
    else:
        edit(f, old, new)
    errs, r = _validate_ids(demo_copy)
    assert code in errs, [str(x) for x in r.findings]
    d = errs[code]
    assert d.path is not None and d.line is not None, d
    assert r.exit_code() == 1
    if code == "execution-interface-missing":
        # the location is the joint in the package's ros2_control xacro (as the controller manager
        # reads it through the description); the message names the controller's file and line
        assert "joint_2/velocity" in d.message and "ros2_controllers.yaml line" in d.message
        assert d.path.endswith("demo_arm.ros2_control.xacro")
        assert f.read_text().splitlines()[d.line - 1].strip() == '<joint name="joint_2">'
        assert len([x for x in r.findings if x.code == code]) == 1


def test_simulated_tracking_honours_tolerances(demo_copy):
    from setup_assist.runtime.adapters import time_path
    from setup_assist.runtime.execution import read_execution_config, simulate_execution

    pm = load_planning_model(demo_copy)
    g = pm.group("arm")
    a = pm.named_state("arm", "home")
    b = a.copy()
    b[g.indices] += 0.8
    traj, _, _ = time_path(read_adapter_chain(pm.layout), pm, "arm", np.stack([a[g.indices], b[g.indices]]))
    cfg = read_execution_config(pm.layout)
    ok = simulate_execution(cfg, traj)
    assert ok.success and ok.finished_at == pytest.approx(traj.duration, abs=0.011)
    lag = max(ok.max_tracking_error.values())
    assert lag > 0
    # a path tolerance tighter than the lag of a first-order joint aborts the execution
    ros2 = demo_copy / "config" / "ros2_controllers.yaml"
    edit(ros2, "    allow_nonzero_velocity_at_trajectory_end: true\n", f"    allow_nonzero_velocity_at_trajectory_end: true\n    constraints:\n      joint_1:\n        trajectory: {lag / 2:.6f}\n")
    pm2 = load_planning_model(demo_copy)
    bad = simulate_execution(read_execution_config(pm2.layout), traj)
    assert not bad.success and bad.status == "PATH_TOLERANCE_VIOLATED" and "joint_1" in bad.message
    # a goal tolerance and a goal_time: settling takes time, MoveIt's margin allows it
    edit(ros2, f"        trajectory: {lag / 2:.6f}\n", "        goal: 0.0001\n      goal_time: 0.5\n")
    pm3 = load_planning_model(demo_copy)
    cfg3 = read_execution_config(pm3.layout)
    settled = simulate_execution(cfg3, traj)
    assert settled.success and settled.finished_at > traj.duration and settled.final_error["joint_1"] <= 1e-4
    # a scaling below 1 (and no margin): MoveIt cancels it
    from dataclasses import replace

    late = simulate_execution(replace(cfg3, scaling=0.9, margin=0.0), traj)
    assert not late.success and late.status == "TIMED_OUT"
    # a start away from the current state by more than allowed_start_tolerance (0.01) is refused
    off = simulate_execution(cfg3, traj, current=traj.positions[0] + 0.02)
    assert not off.success and "allowed_start_tolerance" in off.message
    assert simulate_execution(cfg3, traj, current=traj.positions[0] + 0.005).success


def test_dynamic_validate_simulates_execution(demo_copy):
    from setup_assist.validate import ValidateOptions, validate_config
    from setup_assist.validate.dynamic import DynamicOptions

    ros2 = demo_copy / "config" / "ros2_controllers.yaml"
    edit(ros2, "    allow_nonzero_velocity_at_trajectory_end: true\n",
         "    allow_nonzero_velocity_at_trajectory_end: true\n    constraints:\n      joint_2:\n        trajectory: 0.0001\n")
    r = validate_config(demo_copy, ValidateOptions(dynamic_options=DynamicOptions(queries=1, time=1.0)))
    (f,) = [f for f in r.findings if f.code == "execution-simulation"]
    assert "group 'arm'" in f.message and "PATH_TOLERANCE_VIOLATED" in f.message and "joint_2" in f.message
    assert f.path.endswith("ros2_controllers.yaml")  # where the tolerance is


def test_cli_pilz(panda_pkg, panda_erd, tmp_path, capsys):
    args = ["plan", str(panda_pkg), "--package-path", str(panda_erd.share), "--group", "arm", "--start", "ready"]
    out = tmp_path / "ptp.json"
    assert main([*args, "--goal", "left", "--pipeline", "pilz", "--planner", "PTP", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["pipeline"] == "pilz" and d["planner"] == "PTP" and d["planner_type"] == "pilz::PTP"
    assert d["points"][-1]["velocities"] == [0.0] * 7
    # CIRC without an aux point is a usage error; an aux point without CIRC too
    assert main([*args, "--goal-pose", "0.3,0.2,0.5,1,0,0,0", "--pipeline", "pilz", "--planner", "CIRC"]) == 2
    assert main([*args, "--goal", "left", "--via-pose", "0.3,0.1,0.5"]) == 2
    capsys.readouterr()
    # a refusal: exit 1 with the reason
    assert main([*args, "--goal-pose", "1.5,0,0.5,1,0,0,0", "--pipeline", "pilz", "--planner", "LIN"]) == 1
    assert "planning failed (pilz-" in capsys.readouterr().out


@pytest.mark.parametrize("distro", ["humble", "jazzy"])
def test_generated_packages_run_their_own_chain(demo_pkg, tmp_path, distro, capsys):
    """The demo arm generated for Humble (one string) and for Jazzy (two lists): each chain runs."""
    src = tmp_path / "src"
    shutil.copytree(demo_pkg.parent / "demo_arm", src / "demo_arm")
    out = src / "demo_arm_moveit_config"
    assert main(["generate", str(src / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"), "-o", str(out), "--samples", "2000",
                 "--jobs", "1", "--ros-distro", distro, "-q"]) == 0
    pm = load_planning_model(out)
    chain = read_adapter_chain(pm.layout)
    assert chain.style == distro and not chain.diagnostics, chain.diagnostics
    expect_pre = {"humble": "FixStartStateBounds", "jazzy": "CheckStartStateBounds"}[distro]
    assert chain.has(expect_pre) and chain.has("AddTimeOptimalParameterization")
    rc = main(["plan", str(out), "--group", "arm", "--goal-joints", "joint_1=0.5,joint_2=0.3", "--json", "-"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert expect_pre in d["adapters"] and d["facts"]["time_parameterization"] == ["totg"]


def test_validate_finds_pilz_limits_that_refuse_every_lin(panda_pkg, panda_erd, tmp_path):
    from setup_assist.validate import ValidateOptions, validate_config
    from setup_assist.validate.dynamic import DynamicOptions

    opts = ValidateOptions(package=PackageOptions(package_paths=panda_erd.package_paths), dynamic_options=DynamicOptions(queries=1, time=1.0))
    ok = validate_config(panda_pkg, opts)
    assert "dynamic" in ok.stages and not [f for f in ok.findings if f.code == "pilz-lin-refused"]
    pkg = _pkg(panda_pkg, tmp_path, None)
    edit(pkg / "config" / "pilz_cartesian_limits.yaml", "max_trans_acc: 2.25", "max_trans_acc: 500.0")
    edit(pkg / "config" / "pilz_cartesian_limits.yaml", "max_trans_vel: 1.0", "max_trans_vel: 50.0")
    r = validate_config(pkg, opts)
    (f,) = [f for f in r.findings if f.code == "pilz-lin-refused"]
    assert "group 'arm'" in f.message and "limit of panda_joint" in f.message and f.path.endswith("pilz_cartesian_limits.yaml")
