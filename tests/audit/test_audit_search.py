"""The targeted search on analytic distance functions (no robot, no collision library)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from setup_assist.collision.search.minimize import minimize_signed_distance

TARGET, RADIUS = np.array([1.2, 0.9]), 0.03
BOUNDS = np.array([[-np.pi, np.pi]] * 3)


def _tip(x):
    a, b, c = x[..., 0], x[..., 1], x[..., 2]
    px = np.cos(a) + 0.8 * np.cos(a + b) + 0.3 * np.cos(a + b + c)
    py = np.sin(a) + 0.8 * np.sin(a + b) + 0.3 * np.sin(a + b + c)
    return np.stack([px, py], axis=-1)


def planar_arm(x):
    """Signed distance of a 3-link planar arm's tip to a small disc; no gradient."""
    return float(np.linalg.norm(_tip(x) - TARGET) - RADIUS), None


def test_the_disc_is_rare_under_uniform_sampling():
    rng = np.random.default_rng(0)
    x = BOUNDS[:, 0] + (BOUNDS[:, 1] - BOUNDS[:, 0]) * rng.random((100_000, 3))
    rate = np.mean(np.linalg.norm(_tip(x) - TARGET, axis=1) < RADIUS)
    assert 5e-5 < rate < 5e-4


@pytest.mark.parametrize("method", ["spg", "lbfgsb"])
@pytest.mark.parametrize("seed", range(5))
def test_finds_a_rare_hit_in_few_evaluations(seed, method):
    res = minimize_signed_distance(planar_arm, BOUNDS, np.random.default_rng(seed), min_depth=0.01, method=method)
    assert res.hit and res.value <= -0.01
    assert res.evaluations < 300  # uniform sampling needs ~1/rate > 2000
    assert res.first_hit_evaluation is not None and res.first_hit_evaluation <= res.evaluations
    assert np.all(res.x >= BOUNDS[:, 0]) and np.all(res.x <= BOUNDS[:, 1])
    assert planar_arm(res.x)[0] == pytest.approx(res.value)


def test_analytic_gradient_is_used():
    calls = []

    def f(x):
        calls.append(1)
        d = x - 0.7
        return float(d @ d - 0.01), 2 * d

    res = minimize_signed_distance(f, np.array([[-1.0, 1.0]] * 4), np.random.default_rng(0), probes=1, min_depth=0.005)
    assert res.hit and len(calls) == res.evaluations < 30


def test_unreachable_target_returns_the_closest_point():
    def f(x):  # minimum 0.5 at x = (1, 1), the corner of the box
        return float(np.linalg.norm(x - 2.0) - np.sqrt(2) + 0.5), None

    res = minimize_signed_distance(f, np.array([[-1.0, 1.0]] * 2), np.random.default_rng(1))
    assert not res.hit and res.first_hit_evaluation is None
    assert res.value == pytest.approx(0.5, abs=1e-6) and res.x == pytest.approx([1.0, 1.0], abs=1e-5)


def test_patience_stops_restarts_on_a_repeated_minimum():
    def f(x):
        return float((x**2).sum() + 1.0), 2 * x

    res = minimize_signed_distance(f, np.array([[-1.0, 1.0]]), np.random.default_rng(0), restarts=50, patience=3)
    assert res.restarts == 4  # the first finds the minimum, 3 more do not improve it
    res = minimize_signed_distance(f, np.array([[-1.0, 1.0]]), np.random.default_rng(0), restarts=7, patience=None)
    assert res.restarts == 7


def test_same_generator_same_result():
    a = minimize_signed_distance(planar_arm, BOUNDS, np.random.default_rng(42))
    b = minimize_signed_distance(planar_arm, BOUNDS, np.random.default_rng(42))
    assert a.evaluations == b.evaluations and np.array_equal(a.x, b.x) and a.value == b.value


def test_deadline_and_evaluation_cap():
    def slow(x):
        time.sleep(0.002)
        return float(x @ x + 1.0), None

    res = minimize_signed_distance(
        slow, np.array([[-1.0, 1.0]] * 3), np.random.default_rng(0), deadline=time.monotonic() + 0.05
    )
    assert res.exhausted and res.evaluations < 40
    res = minimize_signed_distance(planar_arm, BOUNDS, np.random.default_rng(0), max_evaluations=5)
    assert res.exhausted and res.evaluations == 5


def test_no_free_variable_is_one_evaluation():
    res = minimize_signed_distance(lambda x: (-0.01, None), np.zeros((0, 2)), np.random.default_rng(0))
    assert res.hit and res.evaluations == 1 and res.x.shape == (0,)


def test_no_variables_with_a_start_point():
    """A pair no joint moves (k = 0) can still get a start point (the mesh refinement passes one)."""
    from setup_assist.collision.search.minimize import minimize_signed_distance

    res = minimize_signed_distance(lambda x: (0.5, None), np.zeros((0, 2)), np.random.default_rng(0), starts=np.zeros((1, 0)))
    assert not res.hit and res.value == 0.5 and res.evaluations >= 1


def _kinked(x):
    """A local minimum of 0.2 at a kink (x = 0.3): the projected gradient zig-zags on it for ever."""
    return float(0.2 + np.abs(x - 0.3).sum()), np.sign(x - 0.3)


def test_stall_ends_restarts_that_sit_in_a_minimum():
    kw = dict(restarts=6, patience=None, max_iter=200)
    full = minimize_signed_distance(_kinked, np.array([[-1.0, 1.0]] * 3), np.random.default_rng(0), stall=None, **kw)
    cut = minimize_signed_distance(_kinked, np.array([[-1.0, 1.0]] * 3), np.random.default_rng(0), **kw)
    assert cut.restarts == full.restarts == 6
    assert cut.evaluations < 0.7 * full.evaluations
    assert cut.value == pytest.approx(full.value, abs=2e-4) and full.value == pytest.approx(0.2, abs=2e-4)


def test_stall_never_ends_a_descent_that_keeps_gaining():
    """A long valley with a rare hit at its end: every step gains more than ``stall_tol``, so even
    ``stall=1`` follows it (with ``stall_tol`` above the gains it stops short in 2 of 5 seeds)."""

    def valley(x):  # distance falls 1 cm per 0.1 of x[0]; the hit needs x[0] > 0.95
        d = 0.0095 - 0.1 * x[0] + 10 * (x[1] - 0.2) ** 2
        return float(d), np.array([-0.1, 20 * (x[1] - 0.2)])

    for seed in range(5):
        res = minimize_signed_distance(valley, np.array([[-1.0, 1.0]] * 2), np.random.default_rng(seed), restarts=1, stall=1)
        assert res.hit, seed
