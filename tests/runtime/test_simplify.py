"""Path simplification bounded by work: same seed, same bytes, whatever the clock or the load."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from setup_assist.runtime import PlanOptions, SceneObject, StateValidity, plan
from setup_assist.runtime import planner as planner_mod
from setup_assist.runtime import simplify as simplify_mod
from setup_assist.runtime.scene import pose_matrix
from setup_assist.runtime.simplify import MAX_ROUNDS, simplify_path


def _wall_query(pm):
    s = pm.named_state("arm", "ready")
    s[0] = 1.0
    g = s.copy()
    g[0] = -1.0  # the arm sweeps through the wall's plane: the straight line is blocked
    wall = SceneObject("wall", "box", (0.5, 0.04, 0.5), pose_matrix((0.55, 0.0, 0.45), (0, 0, 0, 1)))
    return s, g, StateValidity(pm, [wall])


def _bytes(res) -> str:
    d = res.to_dict()
    d.pop("planning_time_s")
    d.pop("timings_s")
    return json.dumps(d, sort_keys=True)


def test_plan_same_seed_same_bytes_under_cpu_load(panda_pm, monkeypatch):
    pm = panda_pm
    s, g, val = _wall_query(pm)
    calls = []
    real = simplify_mod.simplify_path

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out)
        return out

    monkeypatch.setattr(planner_mod, "simplify_path", spy)
    runs = [plan(pm, "arm", s, g, val, PlanOptions(seed=4, time=1.0))]
    burn = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:  # the second run with two more processes taking the CPU
        runs.append(plan(pm, "arm", s, g, val, PlanOptions(seed=4, time=1.0)))
    finally:
        for p in burn:
            p.kill()
            p.wait()
    assert all(r.success for r in runs), [r.message for r in runs]
    assert len(calls) == 2 and not any(c.capped for c in calls)  # the simplifier ran, the cap was not hit
    assert len(runs[0].path) > 2 and "notes" not in runs[0].facts
    assert _bytes(runs[0]) == _bytes(runs[1])


def test_plan_reports_the_safety_cap(panda_pm, monkeypatch):
    pm = panda_pm
    s, g, val = _wall_query(pm)
    ref = plan(pm, "arm", s, g, val, PlanOptions(seed=4))
    monkeypatch.setattr(planner_mod, "simplify_cap", lambda t: 0.0)
    r = plan(pm, "arm", s, g, val, PlanOptions(seed=4))
    assert r.success, r.message  # still a checked, valid plan, but less simplified ...
    note = [n for n in r.facts.get("notes", []) if "safety cap" in n]
    assert note and "may differ between runs with the same seed" in note[0]  # ... and it says so
    assert "notes" not in ref.facts and len(r.path) > len(ref.path)


def test_clock_bound_planner_is_reported(panda_pm):
    from setup_assist.runtime.ompl_planners import clock_note

    s, g, val = _wall_query(panda_pm)
    r = plan(panda_pm, "arm", s, g, val, PlanOptions(planner="PRMstar", seed=1, time=0.3, parameterize=False))
    assert r.success, r.message
    assert any("geometric::PRMstar optimizes for the whole planning time (0.3 s)" in n for n in r.facts["notes"])
    for ptype in ("RRTstar", "PRM"):
        assert "same seed may give another path" in clock_note(ptype, 5.0)
    assert clock_note("RRTConnect", 5.0) is None and clock_note("KPIECE", 5.0) is None


def _maze(seed: int):
    """A 2-D zig-zag corridor and an RRT path through it (many vertices to simplify)."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    n = 4

    def valid(st):
        x, y = st[0], st[1]
        k = round(x)
        if 1 <= k < n and abs(x - k) < 0.05:
            return y > 0.8 if k % 2 else y < 0.2
        return True

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed)
    space = ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2)
    b.setLow(0, 0.0)
    b.setHigh(0, float(n))
    b.setLow(1, 0.0)
    b.setHigh(1, 1.0)
    space.setBounds(b)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.002)
    p = og.RRT(si)
    p.setRange(0.05)
    ss.setPlanner(p)
    a, z = space.allocState(), space.allocState()
    a[0], a[1], z[0], z[1] = 0.5, 0.5, n - 0.5, 0.5
    ss.setStartAndGoalStates(a, z)
    assert ss.solve(10.0) and ss.haveExactSolutionPath()
    return ss, si, ss.getSolutionPath(), valid


def _xy(path) -> np.ndarray:
    return np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])


def test_simplify_path_is_ompl_simplify_without_the_clock():
    import ompl.geometric as og

    _, si, path, _ = _maze(3)
    n0 = path.getStateCount()
    og.PathSimplifier(si).simplify(path, 30.0, True)  # OMPL's own loop, time enough to finish
    ompl_xy = _xy(path)
    ticks = iter(range(10**9))
    for clock, cap in ((lambda: 0.0, 1.0), (lambda: 0.25 * next(ticks), 1e6)):  # a still / a slow clock
        _, si2, p2, valid = _maze(3)
        out = simplify_path(si2, p2, cap, clock=clock)
        assert not out.capped and out.converged and out.valid and 1 <= out.rounds <= MAX_ROUNDS
        assert np.array_equal(_xy(p2), ompl_xy), "the same steps, the same seed: OMPL's result"
    assert n0 > 5 * len(ompl_xy)  # the simplifier did real work
    # a clock past the cap: stopped early, reported, the path still valid
    _, si3, p3, _ = _maze(3)
    t = iter([0.0, 0.0, 0.0, 5.0])
    out = simplify_path(si3, p3, 1.0, clock=lambda: next(t, 5.0))
    assert out.capped and not out.converged and out.note() and "1 s safety cap" in out.note()
    assert p3.check()
