"""Pilz PTP / LIN / CIRC on panda (hand-made package) and on the bundled demo arm.

Every plan is checked independently from its sampled points: joint velocity and acceleration by
finite differences against joint_limits.yaml, TCP speed and acceleration by forward kinematics
against pilz_cartesian_limits.yaml.
"""

from __future__ import annotations

import numpy as np
import pytest
from motion_checks import assert_joint_limits, assert_tcp_limits, tcp_positions

from setup_assist.runtime.pilz import PilzRequest, plan_pilz, read_cartesian_limits
from setup_assist.runtime.pilz.limits import group_joint_limits
from setup_assist.runtime.pilz.profile import Trapezoid


@pytest.fixture(scope="module")
def demo_pm(demo_pkg):
    from setup_assist.runtime import load_planning_model

    return load_planning_model(demo_pkg)


@pytest.fixture(scope="module")
def demo_validity(demo_pm):
    from setup_assist.runtime import StateValidity

    return StateValidity(demo_pm)


def _tip_pose(pm, group, q):
    from setup_assist.runtime.ik import TipJacobian

    return TipJacobian(pm, group).pose_and_jacobian(np.asarray(q)[None])[0][0]


def _shifted(pm, group, q, dp):
    T = _tip_pose(pm, group, q).copy()
    T[:3, 3] += dp
    return T


CASES = {
    # robot: (group, start pose or joint values, joint goal pose, LIN/CIRC offset of the tip,
    #         CIRC interim offset, Cartesian scaling). The demo arm's "home" (all zero) is
    #         stretched out straight, a singularity: it starts from a bent configuration.
    "panda": ("arm", "ready", "left", (0.0, 0.2, -0.05), (0.0, 0.1, 0.03), 0.3),
    "demo": ("arm", (0.3, -0.4, 0.9, 0.2, 0.8, 0.1), None, (0.05, 0.05, -0.05), (0.04, 0.0, -0.02), 0.1),
}


def _setup(name, panda_pm, panda_validity, demo_pm, demo_validity):
    pm, val = (panda_pm, panda_validity) if name == "panda" else (demo_pm, demo_validity)
    group, start_name, goal_name, dp, via, sc = CASES[name]
    if isinstance(start_name, str):
        start = pm.named_state(group, start_name)
    else:
        start = pm.model.default_configuration()
        start[pm.group(group).indices] = start_name
    if goal_name is None:
        g = pm.group(group)
        goal = start.copy()
        goal[g.indices] += np.linspace(0.4, -0.3, len(g.indices))
        goal = np.clip(goal, pm.limits.position[:, 0], pm.limits.position[:, 1])
    else:
        goal = pm.named_state(group, goal_name)
    return pm, val, group, start, goal, np.array(dp), np.array(via), sc


@pytest.mark.parametrize("robot", ["panda", "demo"])
def test_ptp_within_joint_limits(robot, panda_pm, panda_validity, demo_pm, demo_validity):
    pm, val, group, start, goal, _, _, _ = _setup(robot, panda_pm, panda_validity, demo_pm, demo_validity)
    req = PilzRequest("PTP", goal_q=goal, velocity_scaling=0.5, acceleration_scaling=0.5)
    res = plan_pilz(pm, group, start, req, val)
    assert res.success, res.message
    tr = res.trajectory
    jl = group_joint_limits(pm, group)
    v, a, d = jl.most_strict()
    # PTP obeys the most strict limits x scaling, for every joint
    assert_joint_limits(tr, np.full(len(jl.names), 0.5 * v), np.full(len(jl.names), 0.5 * max(a, d)))
    g = pm.group(group)
    assert np.allclose(tr.positions[0], start[g.indices]) and np.allclose(tr.positions[-1], goal[g.indices])
    assert tr.velocities[-1].tolist() == [0.0] * len(jl.names)
    # sampled every 0.1 s (Pilz's sampling time), last sample at the end
    assert np.allclose(np.diff(tr.time_from_start)[:-1], 0.1)
    # the leading axis reaches exactly the most strict velocity (or accelerates the whole time):
    # the profile is time-optimal for it
    lead = int(np.argmax(np.abs(goal[g.indices] - start[g.indices])))
    prof = Trapezoid.fastest(start[g.indices][lead], goal[g.indices][lead], 0.5 * v, 0.5 * a, 0.5 * d)
    assert tr.duration == pytest.approx(prof.duration)
    # deterministic
    again = plan_pilz(pm, group, start, req, val).trajectory
    assert np.array_equal(again.positions, tr.positions) and np.array_equal(again.time_from_start, tr.time_from_start)


@pytest.mark.parametrize("robot", ["panda", "demo"])
@pytest.mark.parametrize("planner", ["LIN", "CIRC"])
def test_lin_circ_within_joint_and_cartesian_limits(robot, planner, panda_pm, panda_validity, demo_pm, demo_validity):
    pm, val, group, start, _, dp, via, sc = _setup(robot, panda_pm, panda_validity, demo_pm, demo_validity)
    T0 = _tip_pose(pm, group, start)
    goal = _shifted(pm, group, start, dp)
    req = PilzRequest(
        planner, goal_pose=goal, aux_point=T0[:3, 3] + via if planner == "CIRC" else None,
        velocity_scaling=sc, acceleration_scaling=sc,
    )
    res = plan_pilz(pm, group, start, req, val)
    assert res.success, res.message
    tr = res.trajectory
    jl = group_joint_limits(pm, group)
    assert_joint_limits(tr, jl.velocity, np.maximum(jl.acceleration, jl.deceleration))
    cl = read_cartesian_limits(pm.layout)
    speed, _ = assert_tcp_limits(pm, group, tr, sc * cl.max_trans_vel, sc * cl.max_trans_acc)
    P = tcp_positions(pm, group, tr)
    assert np.linalg.norm(P[-1] - goal[:3, 3]) < 1e-3
    if planner == "LIN":
        # every sample on the segment start -> goal
        d = goal[:3, 3] - T0[:3, 3]
        u = (P - T0[:3, 3]) @ d / (d @ d)
        off = np.linalg.norm(P - (T0[:3, 3] + np.outer(u, d)), axis=1)
        assert off.max() < 1e-3 and np.all(np.diff(u) >= -1e-6)
    else:
        # every sample on the circle through start, interim and goal
        from setup_assist.runtime.pilz.generators import _circle

        c = _circle(T0[:3, 3], goal[:3, 3], T0[:3, 3] + via, "interim")
        r = np.linalg.norm(P - c.center, axis=1)
        assert np.abs(r - c.radius).max() < 1e-3
    assert speed <= sc * cl.max_trans_vel + 5e-3
    # deterministic: IK by a fixed number of iterations from the previous sample, no time budget
    again = plan_pilz(pm, group, start, req, val).trajectory
    assert np.array_equal(again.positions, tr.positions)


def test_circ_center_and_refusals(panda_pm, panda_validity):
    pm, val = panda_pm, panda_validity
    start = pm.named_state("arm", "ready")
    T0 = _tip_pose(pm, "arm", start)
    p0 = T0[:3, 3]
    center = p0 + np.array([0.0, 0.1, 0.0])
    goal = T0.copy()
    goal[:3, 3] = center + np.array([0.1, 0.0, 0.0])  # quarter circle of radius 0.1 around the center
    res = plan_pilz(pm, "arm", start, PilzRequest("CIRC", goal_pose=goal, aux_point=center, aux_kind="center"), val)
    assert res.success, res.message
    P = tcp_positions(pm, "arm", res.trajectory)
    assert np.abs(np.linalg.norm(P - center, axis=1) - 0.1).max() < 1e-3
    # center at different radii: refused as Pilz refuses it
    bad = goal.copy()
    bad[:3, 3] = center + np.array([0.15, 0.0, 0.0])
    r = plan_pilz(pm, "arm", start, PilzRequest("CIRC", goal_pose=bad, aux_point=center, aux_kind="center"), val)
    assert not r.success and r.status == "pilz-invalid" and "different distances" in r.message
    # collinear interim: no plane
    line = T0.copy()
    line[:3, 3] = p0 + np.array([0.0, 0.2, 0.0])
    r = plan_pilz(pm, "arm", start, PilzRequest("CIRC", goal_pose=line, aux_point=p0 + np.array([0.0, 0.1, 0.0])), val)
    assert not r.success and r.status == "pilz-invalid" and "collinear" in r.message
    # unreachable waypoint
    far = T0.copy()
    far[:3, 3] = p0 + np.array([1.5, 0.0, 0.0])
    r = plan_pilz(pm, "arm", start, PilzRequest("LIN", goal_pose=far, velocity_scaling=0.2, acceleration_scaling=0.2), val)
    assert not r.success and r.status in ("pilz-unreachable", "pilz-singularity", "pilz-limit"), r.message
    # a limit: full scaling makes the joints exceed their acceleration limits
    r = plan_pilz(pm, "arm", start, PilzRequest("LIN", goal_pose=_shifted(pm, "arm", start, (0, 0.2, 0)), velocity_scaling=1, acceleration_scaling=1), val)
    assert not r.success and r.status == "pilz-limit" and "limit of panda_joint" in r.message


def test_lin_through_singularity_is_refused(demo_pm, demo_validity):
    # the demo arm's default state is stretched straight up: a singular configuration
    pm = demo_pm
    start = pm.model.default_configuration()
    goal = start.copy()
    goal[pm.group("arm").indices[:2]] = (0.3, 0.3)
    r = plan_pilz(pm, "arm", start, PilzRequest("LIN", goal_q=goal), demo_validity)
    assert not r.success and r.status == "pilz-singularity" and "singular value" in r.message


def test_pilz_refuses_missing_limits(panda_pkg, panda_erd, tmp_path):
    from pkgtools import copy_package, edit

    from setup_assist.errors import PlanningError
    from setup_assist.runtime import PackageOptions, load_planning_model

    pkg = copy_package(panda_pkg, tmp_path / "p")
    edit(pkg / "config" / "pilz_cartesian_limits.yaml", "max_rot_vel: 1.57", "max_rot_vel: fast")
    pm = load_planning_model(pkg, PackageOptions(package_paths=panda_erd.package_paths))
    start = pm.named_state("arm", "ready")
    with pytest.raises(PlanningError, match="max_rot_vel") as e:
        plan_pilz(pm, "arm", start, PilzRequest("LIN", goal_pose=_shifted(pm, "arm", start, (0, 0.1, 0))))
    assert e.value.path.endswith("pilz_cartesian_limits.yaml") and e.value.line is not None


def test_deceleration_limit_from_joint_limits(panda_pkg, panda_erd, tmp_path):
    """has_deceleration_limits (Pilz writes it negative) shortens nothing but the braking phase."""
    import re

    from pkgtools import copy_package

    from setup_assist.runtime import PackageOptions, load_planning_model

    pkg = copy_package(panda_pkg, tmp_path / "p")
    jl = pkg / "config" / "joint_limits.yaml"
    text = jl.read_text()
    jl.write_text(re.sub(r"(  panda_joint\d:\n)", r"\1    has_deceleration_limits: true\n    max_deceleration: -0.5\n", text))
    pm = load_planning_model(pkg, PackageOptions(package_paths=panda_erd.package_paths))
    assert np.allclose(pm.limits.deceleration[pm.group("arm").indices], 0.5)
    start, goal = pm.named_state("arm", "ready"), pm.named_state("arm", "left")
    tr = plan_pilz(pm, "arm", start, PilzRequest("PTP", goal_q=goal, velocity_scaling=1.0, acceleration_scaling=1.0)).trajectory
    acc = tr.accelerations
    lead = int(np.argmax(np.abs(goal - start)[pm.group("arm").indices]))
    assert np.min(acc[:, lead] * np.sign(goal - start)[pm.group("arm").indices][lead]) == pytest.approx(-0.5)
