"""TOTG (MoveIt's time-optimal parameterization) and Ruckig smoothing: limits at every sample, laws."""

from __future__ import annotations

import numpy as np
import pytest
from motion_checks import assert_joint_limits
from pkgtools import PANDA_ACC, PANDA_VEL, copy_package

from setup_assist.errors import PlanningError
from setup_assist.runtime.pilz.profile import Trapezoid
from setup_assist.runtime.timing import time_parameterize
from setup_assist.runtime.totg import BlendedPath, totg

NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
V = np.array([PANDA_VEL[n] for n in NAMES])
A = np.array([PANDA_ACC[n] for n in NAMES])


def _paths(n=20, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        m = int(rng.integers(2, 9))
        out.append(np.cumsum(rng.uniform(-0.5, 0.5, (m, 7)), axis=0))
    return out


@pytest.mark.parametrize("scale", [1.0, 0.3])
def test_totg_obeys_limits_at_every_sample(scale):
    for W in _paths(20, seed=1):
        tr = totg(W, NAMES, V, A, velocity_scaling=scale, acceleration_scaling=scale)
        assert np.all(np.abs(tr.velocities) <= V * scale * (1 + 1e-9))
        assert np.all(np.abs(tr.accelerations) <= A * scale * (1 + 1e-9))
        # finite differences of the positions agree (the reported derivatives are the curve's)
        assert_joint_limits(tr, V * scale, A * scale * 1.05, rtol=1e-6)
        assert np.allclose(tr.positions[0], W[0]) and np.allclose(tr.positions[-1], W[-1])
        assert np.all(tr.velocities[[0, -1]] == 0)
        # MoveIt's resampling: every resample_dt (0.1 s), the last interval shorter
        dt = np.diff(tr.time_from_start)
        assert np.allclose(dt[:-1], 0.1) and 0 < dt[-1] <= 0.1 + 1e-12


def test_totg_blend_stays_within_path_tolerance():
    for W in _paths(10, seed=2):
        p = BlendedPath(W, 0.1)
        q, _, _ = p.evaluate(np.linspace(0.0, p.length, 4000))
        # every waypoint is passed within the path tolerance
        for w in W[1:-1]:
            assert np.min(np.linalg.norm(q - w, axis=1)) <= 0.1 + 1e-5  # sampled curve
        # the tangent is continuous (C1 path)
        _, d1, _ = p.evaluate(np.linspace(0.0, p.length, 20000))
        assert np.max(np.linalg.norm(np.diff(d1, axis=0), axis=1)) < 0.05


def test_totg_straight_line_is_the_analytic_trapezoid():
    """Law: on one segment TOTG is the time-optimal trapezoid of the path parameter."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        a, b = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
        L = float(np.linalg.norm(b - a))
        d = np.abs(b - a) / L
        vs, as_ = float(np.min(V / d)), float(np.min(A / d))
        expect = Trapezoid.fastest(0.0, L, vs, as_, as_).duration
        tr = totg(np.stack([a, b]), NAMES, V, A)
        assert tr.duration == pytest.approx(expect, rel=2e-3)


def test_totg_duration_vs_toppra_on_20_paths():
    """Both are time-optimal for their own path: TOTG's blended polyline vs TOPP-RA's spline.

    TOTG follows the straight segments (which the planner collision-checked) and is never much
    slower than TOPP-RA on the same waypoints; on these paths it is faster on average.
    """
    ratios = []
    for W in _paths(20, seed=4):
        t1 = totg(W, NAMES, V, A).duration
        t2 = time_parameterize(W, NAMES, V, A, resample_dt=0.1).duration
        ratios.append(t1 / t2)
    ratios = np.array(ratios)
    assert np.all(ratios < 1.1), ratios
    assert np.mean(ratios) < 1.0, ratios


def test_totg_refusals_and_degenerate_input():
    W = np.array([[0.0] * 7, [0.5] * 7, [0.0] * 7])
    with pytest.raises(PlanningError, match="180 degrees"):
        totg(W, NAMES, V, A)
    with pytest.raises(PlanningError, match="acceleration limit for joint"):
        totg(W[:2], NAMES, V, np.where(np.arange(7) == 2, np.nan, A))
    # waypoints that move less than min_angle_change: one point, at rest
    tr = totg(np.array([[0.0] * 7, [0.0005] * 7]), NAMES, V, A)
    assert len(tr.time_from_start) == 1 and tr.duration == 0.0


def test_ruckig_obeys_jerk_limits():
    from setup_assist.runtime.ruckig_smooth import smooth

    jerk = np.full(7, 40.0)
    for W in _paths(5, seed=5):
        tr = totg(W, NAMES, V, A, velocity_scaling=0.5, acceleration_scaling=0.5)
        sm = smooth(tr, V, A, jerk, velocity_scaling=0.5, acceleration_scaling=0.5)
        t, q, v, a = sm.sample(1e-3)
        assert np.all(np.diff(t) > 0)
        j = np.diff(a, axis=0) / np.diff(t)[:, None]
        assert np.all(np.abs(j) <= jerk * (1 + 1e-6)), np.max(np.abs(j) / jerk)
        assert np.all(np.abs(v) <= 0.5 * V * (1 + 1e-6)) and np.all(np.abs(a) <= 0.5 * A * (1 + 1e-6))
        # the waypoints are kept and reached
        assert np.allclose(q[-1], W[-1], atol=1e-8)
        assert np.array_equal(sm.trajectory.positions, tr.positions)
        assert sm.trajectory.duration >= tr.duration - 1e-9


def test_ruckig_jerk_from_joint_limits(panda_pkg, panda_erd, tmp_path):
    import re

    from setup_assist.runtime import PackageOptions, load_planning_model
    from setup_assist.runtime.ruckig_smooth import DEFAULT_MAX_JERK, jerk_limits

    pkg = copy_package(panda_pkg, tmp_path / "p")
    jl = pkg / "config" / "joint_limits.yaml"
    jl.write_text(re.sub(r"(  panda_joint1:\n)", r"\1    has_jerk_limits: true\n    max_jerk: 30.0\n", jl.read_text()))
    pm = load_planning_model(pkg, PackageOptions(package_paths=panda_erd.package_paths))
    j, defaulted = jerk_limits(pm, pm.group("arm").indices)
    assert j[0] == 30.0 and np.all(j[1:] == DEFAULT_MAX_JERK)
    assert defaulted == [f"panda_joint{i}" for i in range(2, 8)]
