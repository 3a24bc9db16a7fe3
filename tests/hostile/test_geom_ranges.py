"""Absurd sizes: joint ranges of ±1e5 rad, paths of millions of states, scenes of thousands of objects."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hostile_helpers import chain_urdf, run_limited
from hypothesis import given, settings
from hypothesis import strategies as st

from setup_assist.errors import PlanningError
from setup_assist.model import load_robot
from setup_assist.model.ranges import ABSURD_RANGE, WINDOW_HALF_WIDTH, planning_bounds, sampling_bounds
from setup_assist.runtime.timing import MAX_PATH_STATES, check_state_count, densify


@pytest.mark.parametrize(
    ("limit", "absurd"), [(3.14, False), (ABSURD_RANGE / 2 - 0.01, False), (1e5, True), (1e7, True)]
)
def test_absurd_range_is_a_model_warning(tmp_path, limit, absurd):
    p = tmp_path / "arm.urdf"
    p.write_text(chain_urdf(2, limit))
    codes = [d.code for d in load_robot(p).diagnostics]
    assert codes.count("absurd-joint-range") == (2 if absurd else 0)


_ranges = st.tuples(st.floats(-1e9, 1e9), st.floats(0, 2e9)).map(lambda t: (t[0], t[0] + t[1]))


@settings(max_examples=300, deadline=None)
@given(st.lists(_ranges, min_size=1, max_size=6), st.data())
def test_windows_stay_inside_the_limits_and_are_bounded(ranges, data):
    lo = np.array([a for a, _ in ranges])
    hi = np.array([b for _, b in ranges])
    slo, shi = sampling_bounds(lo, hi)
    assert np.all(slo >= lo) and np.all(shi <= hi) and np.all(slo <= shi)
    wide = hi - lo > ABSURD_RANGE
    assert np.all(shi[wide] - slo[wide] <= 2 * WINDOW_HALF_WIDTH + 1e-6)
    assert np.array_equal(slo[~wide], lo[~wide]) and np.array_equal(shi[~wide], hi[~wide])
    a = np.array([data.draw(st.floats(x, y)) for x, y in ranges])
    b = np.array([data.draw(st.floats(x, y)) for x, y in ranges])
    plo, phi = planning_bounds(lo, hi, a, b)
    assert np.all(plo >= lo) and np.all(phi <= hi)
    assert np.all(plo <= np.minimum(a, b)) and np.all(phi >= np.maximum(a, b))  # start and goal stay inside
    span = np.abs(a - b)
    assert np.all((phi - plo)[wide] <= span[wide] + 2 * WINDOW_HALF_WIDTH + 1e-6)


def test_path_state_cap_refuses_before_allocating():
    check_state_count(MAX_PATH_STATES, "path")
    for n in (MAX_PATH_STATES + 1, math.inf, math.nan):
        with pytest.raises(PlanningError, match="over the cap"):
            check_state_count(n, "path")
    w = np.array([[0.0, 0.0], [1e7, 0.0]])
    with pytest.raises(PlanningError, match="over the cap"):
        densify(w, 0.01)  # 1e9 states: refused from the count, nothing allocated
    assert len(densify(np.array([[0.0], [1.0]]), 0.01)) == 101


@pytest.mark.slow
def test_validate_dynamic_with_absurd_limits_is_bounded_and_reports_them(absurd_pkg):
    rc, out = run_limited(["validate", str(absurd_pkg)], memory=3 << 30, timeout=240)
    assert rc == 0, out
    assert "absurd-joint-range" in out and "10/10 plans succeeded" in out and "Traceback" not in out


def test_plan_across_an_absurd_range_is_refused_clearly(absurd_pkg):
    rc, out = run_limited(["plan", str(absurd_pkg), "-g", "arm", "--goal-joints", "j0=90000"], timeout=240)
    assert rc == 1 and "over the cap" in out and "Traceback" not in out


def test_plan_inside_an_absurd_range_works(absurd_pkg):
    rc, out = run_limited(["plan", str(absurd_pkg), "-g", "arm", "--goal-joints", "j0=2,j1=1.5"], timeout=240)
    assert rc == 0 and "planned arm" in out, out


@pytest.mark.slow
def test_plan_with_4000_scene_spheres_finishes(arm_pkg, tmp_path):
    rng = np.random.default_rng(0)
    lines = []
    for i in range(4000):
        p = rng.uniform(-3, 3, 3)
        while np.linalg.norm(p) < 0.6:
            p = rng.uniform(-3, 3, 3)
        lines.append(f"- {{name: s{i}, type: sphere, size: [0.02], pose: [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}]}}")
    scene = tmp_path / "spheres.yaml"
    scene.write_text("\n".join(lines) + "\n")
    # pinocchio's fast path took minutes to build for this many objects; the engine takes seconds
    rc, out = run_limited(
        ["plan", str(arm_pkg), "-g", "arm", "--goal-joints", "j0=2,j1=1.5,j2=-1.5", "--scene", str(scene)], timeout=90
    )
    assert rc == 0 and "planned arm" in out, out


def test_engine_path_and_pinocchio_path_agree(tmp_path, monkeypatch):
    """Large problems skip pinocchio; the engine must give the same answers."""
    from setup_assist.collision import checker as C

    p = tmp_path / "arm.urdf"
    p.write_text(chain_urdf(4, 3.14))
    model = load_robot(p)
    rng = np.random.default_rng(1)
    world = [
        C.WorldObject(
            f"s{i}",
            "sphere",
            (0.05,),
            np.block([[np.eye(3), rng.uniform(-0.3, 0.3, (3, 1)) + [[0], [0], [0.2]]], [0, 0, 0, 1]]),
        )
        for i in range(8)
    ]
    q = rng.uniform(-3.14, 3.14, size=(60, len(model.active_joint_names)))
    fast = C.build_checker(model, pairs=[], world=world)  # world pairs only
    a = np.concatenate([fast.any_collision(q[i : i + 1]) for i in range(len(q))])
    assert fast._pin is not None  # the pinocchio path answered
    monkeypatch.setattr(C, "PIN_MAX_GEOMETRIES", 10)
    slow = C.build_checker(model, pairs=[], world=world)
    b = np.concatenate([slow.any_collision(q[i : i + 1]) for i in range(len(q))])
    assert slow._pin is None and slow._pin_failed
    assert np.array_equal(a, b) and 0 < a.sum() < len(a)


_TEMPLATE = """<robot name="r"><link name="base"><collision><origin xyz="{o}"/><geometry>{g}</geometry></collision></link>
<link name="l1"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="{jo}"/><axis xyz="{ax}"/>
<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"g": '<box size="1e200 1 1"/>'}, "beyond 100000 m"),
        ({"g": '<cylinder radius="1" length="1e300"/>'}, "beyond 100000 m"),
        ({"g": '<sphere radius="1e154"/>'}, "beyond 100000 m"),
        ({"o": "1e300 0 0"}, "beyond 100000 m"),
        ({"jo": "0 -1e308 0"}, "beyond 100000 m"),
        ({"lo": "-1e308", "hi": "1e308"}, "too wide to sample"),
    ],
)
def test_absurd_lengths_are_errors_with_the_line(tmp_path, change, needle):
    from setup_assist.errors import ModelLoadError

    d = {
        "o": "0 0 0",
        "g": '<box size="0.1 0.1 0.1"/>',
        "jo": "0 0 0.3",
        "ax": "0 0 1",
        "lo": "-1",
        "hi": "1",
        **change,
    }
    p = tmp_path / "r.urdf"
    p.write_text(_TEMPLATE.format(**d))
    with pytest.raises(ModelLoadError, match=needle) as ei:
        load_robot(p)
    assert ei.value.path == str(p) and ei.value.line in (1, 3, 4)


def test_huge_axis_is_normalised_not_zeroed(tmp_path):
    d = {"o": "0 0 0", "g": '<box size="0.1 0.1 0.1"/>', "jo": "0 0 0.3", "ax": "1e300 1e300 0", "lo": "-1", "hi": "1"}
    p = tmp_path / "r.urdf"
    p.write_text(_TEMPLATE.format(**d))
    axis = load_robot(p).joint("j1").axis
    np.testing.assert_allclose(axis, [2**-0.5, 2**-0.5, 0.0])


def test_pair_budget_refuses_what_cannot_fit():
    from setup_assist.collision.budget import GiB, check_pair_budget, estimate_bytes
    from setup_assist.collision.shapes import CollisionSetupError

    assert estimate_bytes(2 * 1000, 1000, 1) < estimate_bytes(2 * 1000, 1000, 2) < estimate_bytes(4 * 1000, 1000, 2)
    check_pair_budget(20_000, 1000, 1, available=2 * GiB)
    with pytest.raises(CollisionSetupError, match="refusing before memory runs out"):
        check_pair_budget(2_001_000, 1000, 1, available=8 * GiB, n_dof=2000)  # a 2,000-link chain


@pytest.mark.slow
def test_collisions_on_a_500_link_chain_runs_under_a_memory_limit(tmp_path):
    """125,250 pairs: 2.7 GB before the engine sliced its chunks; now it runs in a 3 GB address space."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(500, 3.14))
    out_srdf = tmp_path / "o.srdf"
    argv = ["collisions", str(urdf), "--samples", "1000", "--no-falsify", "--jobs", "1", "-q", "-o", str(out_srdf)]
    rc, out = run_limited(argv, memory=3 << 30, timeout=400)
    assert rc == 0, out
    assert out_srdf.read_text().count("<disable_collisions") > 80_000
