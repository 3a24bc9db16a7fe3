"""IK (analytic Jacobian, restarts, bounds, collisions, timeout) and Cartesian paths."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.errors import PlanningError
from setup_assist.runtime import IKOptions, SceneObject, StateValidity, cartesian_path, solve_ik
from setup_assist.runtime.ik import TipJacobian, rotation_error
from setup_assist.runtime.scene import pose_matrix


def test_jacobian_matches_finite_differences(panda_pm):
    tj = TipJacobian(panda_pm, "arm")
    rng = np.random.default_rng(0)
    b = panda_pm.limits.position
    for _ in range(3):
        q = rng.uniform(b[:, 0], b[:, 1])
        T, J = tj.pose_and_jacobian(q[None])
        eps = 1e-6
        for c in range(7):
            q2 = q.copy()
            q2[c] += eps
            T2, _ = tj.pose_and_jacobian(q2[None])
            dp = (T2[0, :3, 3] - T[0, :3, 3]) / eps
            dw = rotation_error(T2[0, :3, :3], T[:, :3, :3])[0] / eps  # world-frame angular velocity
            assert np.allclose(dp, J[0, :3, c], atol=1e-5)
            assert np.allclose(dw, J[0, 3:, c], atol=1e-5)


def test_ik_reaches_reachable_poses_within_bounds(panda_pm, panda_validity):
    pm = panda_pm
    tj = TipJacobian(pm, "arm")
    rng = np.random.default_rng(2)
    from setup_assist.validate.dynamic import random_valid_configs

    targets = random_valid_configs(pm, "arm", panda_validity, 12, rng)
    seed = pm.named_state("arm", "ready")
    ok = 0
    for k, qt in enumerate(targets):
        T, _ = tj.pose_and_jacobian(qt[None])
        r = solve_ik(pm, "arm", T[0], seed, validity=panda_validity, options=IKOptions(timeout=0.1, seed=k))
        if not r.success:
            continue
        ok += 1
        lo, hi = pm.limits.position.T
        assert np.all(r.q >= lo - 1e-12) and np.all(r.q <= hi + 1e-12)
        Ts, _ = tj.pose_and_jacobian(r.q[None])
        assert np.linalg.norm(Ts[0, :3, 3] - T[0, :3, 3]) <= 1e-4
        assert np.linalg.norm(rotation_error(T[0, :3, :3], Ts[:, :3, :3])[0]) <= 1e-3
        assert panda_validity.valid(r.q[None])[0]
        assert r.q[7] == seed[7]  # joints outside the group keep the seed's values
    assert ok >= 10, ok


def test_ik_is_collision_aware(panda_pm):
    pm = panda_pm
    tj = TipJacobian(pm, "arm")
    q = pm.named_state("arm", "extended")
    T, _ = tj.pose_and_jacobian(q[None])
    # an obstacle where the elbow of the seed's branch would be: the solution must avoid it
    elbow = pm.kin.forward(q)[pm.model.link_index("panda_link4"), :3, 3]
    val = StateValidity(pm, [SceneObject("post", "sphere", (0.08,), pose_matrix(elbow, (0, 0, 0, 1)))])
    r = solve_ik(pm, "arm", T[0], q, validity=val, options=IKOptions(timeout=0.5, seed=1))
    if r.success:
        assert val.valid(r.q[None])[0]
        assert np.linalg.norm(pm.kin.forward(r.q)[pm.model.link_index("panda_link4"), :3, 3] - elbow) > 0.05
    else:
        assert r.rejected_in_collision > 0


def test_ik_unreachable_respects_timeout(panda_pm):
    pm = panda_pm
    far = pose_matrix((3.0, 0.0, 0.5), (0, 0, 0, 1))
    r = solve_ik(pm, "arm", far, pm.named_state("arm", "ready"), options=IKOptions(timeout=0.02, attempts=2))
    assert not r.success
    assert r.time_s < 0.04 + 0.05  # timeout x attempts, plus one iteration's slack
    assert r.position_error > 1.5


def test_cartesian_line(panda_pm, panda_validity):
    pm = panda_pm
    tj = TipJacobian(pm, "arm")
    q0 = pm.named_state("arm", "ready")
    T0, _ = tj.pose_and_jacobian(q0[None])
    goal = T0[0].copy()
    goal[:3, 3] += (0.0, 0.1, -0.05)
    res = cartesian_path(pm, "arm", q0, [goal], eef_step=0.01, jump_threshold=2.0, validity=panda_validity)
    assert res.fraction == 1.0, res.message
    assert len(res.path) >= 12  # ceil(0.112 m / 0.01 m) steps + start
    Q = np.repeat(q0[None], len(res.path), axis=0)
    Q[:, pm.group("arm").indices] = res.path
    T, _ = tj.pose_and_jacobian(Q)
    p0, p1 = T0[0, :3, 3], goal[:3, 3]
    d = p1 - p0
    for p in T[:, :3, 3]:  # every waypoint on the segment (IK tolerance)
        t = np.clip(np.dot(p - p0, d) / np.dot(d, d), 0, 1)
        assert np.linalg.norm(p0 + t * d - p) < 2e-4
    assert res.trajectory is not None and res.trajectory.duration > 0
    assert res.to_dict()["fraction"] == 1.0


def test_cartesian_jump_threshold_zero_refused(panda_pm):
    q0 = panda_pm.named_state("arm", "ready")
    with pytest.raises(PlanningError, match="jump_threshold 0 disables"):
        cartesian_path(panda_pm, "arm", q0, [np.eye(4)], jump_threshold=0.0)
    with pytest.raises(PlanningError, match="eef_step"):
        cartesian_path(panda_pm, "arm", q0, [np.eye(4)], eef_step=0.0)


def test_cartesian_stops_at_obstacle(panda_pm):
    pm = panda_pm
    tj = TipJacobian(pm, "arm")
    q0 = pm.named_state("arm", "ready")
    T0, _ = tj.pose_and_jacobian(q0[None])
    goal = T0[0].copy()
    goal[:3, 3] += (0.0, 0.0, -0.3)  # straight down ...
    box = SceneObject("table", "box", (0.2, 0.2, 0.02), pose_matrix(T0[0, :3, 3] + (0.05, 0, -0.2), (0, 0, 0, 1)))
    val = StateValidity(pm, [box])  # ... into a table
    res = cartesian_path(pm, "arm", q0, [goal], eef_step=0.01, validity=val)
    assert 0.0 < res.fraction < 1.0
    assert "table" in res.message or "IK" in res.message
