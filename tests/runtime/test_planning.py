"""OMPL planning, time parameterization within limits, dense re-check, world obstacles."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.errors import PlanningError
from setup_assist.runtime import PlanOptions, SceneObject, StateValidity, plan, select_planner, time_parameterize
from setup_assist.runtime.ompl_planners import available_types, check_config, make_planner
from setup_assist.runtime.scene import pose_matrix
from setup_assist.runtime.timing import densify


def _assert_within_limits(pm, group, traj, vs, as_):
    g = pm.group(group)
    vmax = pm.limits.velocity[g.indices] * vs
    amax = pm.limits.acceleration[g.indices] * as_
    assert np.all(np.diff(traj.time_from_start) > 0)
    assert np.all(np.abs(traj.velocities) <= vmax + 1e-9), np.max(np.abs(traj.velocities) / vmax)
    assert np.all(np.abs(traj.accelerations) <= amax + 1e-9), np.max(np.abs(traj.accelerations) / amax)
    lo, hi = pm.limits.position[g.indices].T
    assert np.all(traj.positions >= lo - 1e-9) and np.all(traj.positions <= hi + 1e-9)


def _path_collision_free(validity, start, idx, positions):
    Q = np.repeat(start[None], len(positions), axis=0)
    Q[:, idx] = positions
    return bool(np.all(validity.valid(Q)))


def test_plan_between_named_poses_within_limits(panda_pm, panda_validity):
    pm = panda_pm
    s, g = pm.named_state("arm", "ready"), pm.named_state("arm", "left")
    r = plan(pm, "arm", s, g, panda_validity, PlanOptions(seed=3))
    assert r.success, r.message
    assert r.planner == "RRTConnect" and r.planner_type == "RRTConnect"  # the group's default_planner_config
    t = r.trajectory
    idx = pm.group("arm").indices
    assert np.allclose(t.positions[0], s[idx]) and np.allclose(t.positions[-1], g[idx])
    assert np.all(t.velocities[0] == 0) and np.all(t.velocities[-1] == 0)
    _assert_within_limits(pm, "arm", t, 0.5, 0.5)  # joint_limits.yaml's scaling factors
    assert _path_collision_free(panda_validity, s, idx, t.positions)
    assert r.dense_states > len(t.positions)
    d = r.to_dict()
    assert d["joint_names"] == list(pm.group("arm").variables)
    assert {"time_from_start", "positions", "velocities", "accelerations"} == set(d["points"][0])
    assert d["planner"] == "RRTConnect" and d["planning_time_s"] > 0


def test_plan_random_queries_all_planners(panda_pm, panda_validity):
    from setup_assist.validate.dynamic import random_valid_configs

    pm = panda_pm
    Q = random_valid_configs(pm, "arm", panda_validity, 8, np.random.default_rng(1))
    assert len(Q) == 8
    for k, name in enumerate(("RRTConnect", "RRT", "KPIECE", "PRM")):
        r = plan(pm, "arm", Q[2 * k], Q[2 * k + 1], panda_validity, PlanOptions(planner=name, seed=k, time=2.0, velocity_scaling=1.0, acceleration_scaling=1.0))
        assert r.success, (name, r.message)
        assert r.planner == name
        _assert_within_limits(pm, "arm", r.trajectory, 1.0, 1.0)


def test_same_seed_same_path(panda_pm, panda_validity):
    pm = panda_pm
    box = SceneObject("wall", "box", (0.05, 1.2, 0.6), pose_matrix((0.45, 0.0, 0.45), (0, 0, 0, 1)))
    val = StateValidity(pm, [box])
    s = pm.named_state("arm", "ready")
    s[0] = 1.2
    g = s.copy()
    g[0] = -1.2
    r1 = plan(pm, "arm", s, g, val, PlanOptions(seed=7, parameterize=False))
    r2 = plan(pm, "arm", s, g, val, PlanOptions(seed=7, parameterize=False))
    assert r1.success and r2.success
    assert np.array_equal(r1.path, r2.path)


def _wall_query(pm, thickness):
    s = pm.named_state("arm", "ready")
    s[0] = 1.0
    g = s.copy()
    g[0] = -1.0  # the arm sweeps through the y = 0 plane
    wall = SceneObject("wall", "box", (0.5, thickness, 0.5), pose_matrix((0.55, 0.0, 0.45), (0, 0, 0, 1)))
    return s, g, wall


def test_world_obstacle_avoided_and_start_inside_refused(panda_pm):
    pm = panda_pm
    s, g, wall = _wall_query(pm, 0.04)
    val = StateValidity(pm, [wall])
    idx = pm.group("arm").indices
    straight = densify(np.stack([s[idx], g[idx]]), 0.01)
    assert not _path_collision_free(val, s, idx, straight), "the wall must block the straight line"
    r = plan(pm, "arm", s, g, val, PlanOptions(seed=1, time=5.0))
    assert r.success, r.message
    assert len(r.path) > 2
    assert _path_collision_free(val, s, idx, r.trajectory.positions)
    # a ball around the hand at the goal: the goal is refused, naming the object
    T = pm.kin.forward(g)[pm.model.link_index("panda_hand")]
    blob = SceneObject("blob", "sphere", (0.15,), T)
    with pytest.raises(PlanningError, match="goal state is inside world object.*'blob'"):
        plan(pm, "arm", s, g, StateValidity(pm, [blob]), PlanOptions())
    with pytest.raises(PlanningError, match="start state is inside world object.*'blob'"):
        plan(pm, "arm", g, s, StateValidity(pm, [blob]), PlanOptions())


def test_dense_recheck_fails_corner_cutting_plans(panda_pm):
    """With OMPL's motion checks made coarse, only the dense re-check sees the wall."""
    from dataclasses import replace

    pm = panda_pm
    coarse = replace(pm, planner_configs={**pm.planner_configs, "Coarse": {"type": "geometric::RRTConnect", "longest_valid_segment_fraction": 0.99}})
    coarse = replace(coarse, group_planners={**pm.group_planners, "arm": replace(pm.group_planners["arm"], planner_configs=("Coarse",))})
    s, g, wall = _wall_query(pm, 0.02)
    val = StateValidity(pm, [wall])
    r = plan(coarse, "arm", s, g, val, PlanOptions(planner="Coarse", seed=0))
    assert not r.success and r.status == "dense-check"
    assert "world object 'wall'" in r.message
    r_ok = plan(pm, "arm", s, g, val, PlanOptions(seed=0))  # MoveIt's 0.005 resolution sees it
    assert r_ok.success, r_ok.message


def test_invalid_requests_refused(panda_pm, panda_validity):
    pm = panda_pm
    s = pm.named_state("arm", "ready")
    bad = s.copy()
    bad[3] = 0.5  # joint4 upper bound is -0.0698
    with pytest.raises(PlanningError, match=r"goal state is invalid: joint panda_joint4 = 0.5 is outside"):
        plan(pm, "arm", s, bad, panda_validity)
    folded = s.copy()
    folded[1], folded[3] = 1.7, -3.0  # upper arm folded into the base
    if not panda_validity.valid(folded[None])[0]:
        with pytest.raises(PlanningError, match="start state is invalid: links .* collide"):
            plan(pm, "arm", folded, s, panda_validity)
    with pytest.raises(PlanningError, match="not in the group's planner_configs of group 'arm'; available: RRTConnect, RRT, KPIECE, PRM"):
        plan(pm, "arm", s, s, panda_validity, PlanOptions(planner="Nope"))


def test_planner_table_refuses_what_it_cannot_apply():
    assert {"RRTConnect", "RRT", "RRTstar", "KPIECE", "BKPIECE", "LBKPIECE", "PRM", "PRMstar", "FMT", "BFMT"} <= set(available_types())
    assert check_config("x", {"type": "geometric::RRTConnect", "range": 0.0}) == []
    p = check_config("x", {"type": "geometric::SBL", "range": 0.0})
    assert p and "not in this OMPL build" in p[0] and "geometric::RRTConnect" in p[0]
    p = check_config("x", {"type": "geometric::RRTConnect", "rnage": 0.1})
    assert p and "unknown parameter 'rnage'" in p[0] and "range" in p[0]
    p = check_config("x", {"type": "geometric::FooBar"})
    assert p and "unknown type" in p[0]
    assert check_config("b", {"type": "geometric::BFMT", "balanced": 0, "optimality": 1}) == []  # OMPL defaults
    assert "cannot be set" in check_config("b", {"type": "geometric::BFMT", "balanced": 1})[0]
    assert "expected a boolean" in check_config("r", {"type": "geometric::RRTstar", "delay_collision_checking": "maybe"})[0]


def test_make_planner_applies_parameters():
    import ompl.base as ob

    sp = ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2)
    b.setLow(-1)
    b.setHigh(1)
    sp.setBounds(b)
    si = ob.SpaceInformation(sp)
    p = make_planner(si, "R", {"type": "geometric::RRT", "range": 0.25, "goal_bias": 0.2})
    assert abs(p.getRange() - 0.25) < 1e-12 and abs(p.getGoalBias() - 0.2) < 1e-12
    with pytest.raises(PlanningError, match="unknown parameter"):
        make_planner(si, "R", {"type": "geometric::RRT", "bias": 0.2})


def test_select_planner_moveit_rules(panda_pm):
    assert select_planner(panda_pm, "arm", None)[0] == "RRTConnect"
    assert select_planner(panda_pm, "arm", "KPIECEkConfigDefault")[0] == "KPIECE"  # old naming accepted
    name, cfg = select_planner(panda_pm, "arm", "geometric::RRTstar")  # a bare MoveIt type
    assert name == "RRTstar" and cfg["type"] == "geometric::RRTstar"


def test_time_parameterization_limits_and_refusals():
    rng = np.random.default_rng(0)
    W = np.cumsum(rng.uniform(-0.6, 0.6, size=(6, 4)), axis=0)
    vmax, amax = np.array([1.0, 2.0, 0.5, 1.5]), np.array([2.0, 1.0, 3.0, 0.7])
    t = time_parameterize(W, ("a", "b", "c", "d"), vmax, amax, velocity_scaling=0.5, acceleration_scaling=0.3)
    assert np.all(np.abs(t.velocities) <= 0.5 * vmax + 1e-9)
    assert np.all(np.abs(t.accelerations) <= 0.3 * amax + 1e-9)
    assert np.allclose(t.positions[0], W[0]) and np.allclose(t.positions[-1], W[-1])
    # the timed curve stays close to the polyline that was collision-checked
    curve = t.curve(np.linspace(0, 1, 3000))
    poly = densify(W, 0.002)
    dev = max(np.min(np.max(np.abs(poly - c), axis=1)) for c in curve)
    assert dev < 0.01, dev
    with pytest.raises(PlanningError, match="no acceleration limit for joint.* b"):
        time_parameterize(W, ("a", "b", "c", "d"), vmax, np.array([1.0, np.nan, 1.0, 1.0]))
    with pytest.raises(PlanningError, match="velocity limit of joint.* c is not positive"):
        time_parameterize(W, ("a", "b", "c", "d"), np.array([1.0, 1.0, -1.0, 1.0]), amax)
    one = time_parameterize(W[:1], ("a", "b", "c", "d"), vmax, amax)
    assert one.duration == 0.0 and len(one.positions) == 1


def test_missing_acceleration_limits_fail_time_parameterization(panda_pm, panda_validity):
    from dataclasses import replace

    pm = panda_pm
    acc = pm.limits.acceleration.copy()
    acc[2] = np.nan
    pm2 = replace(pm, limits=replace(pm.limits, acceleration=acc))
    r = plan(pm2, "arm", pm.named_state("arm", "ready"), pm.named_state("arm", "extended"), panda_validity)
    assert not r.success and r.status == "time-parameterization"
    assert "panda_joint3" in r.message and "joint_limits.yaml" in r.message
