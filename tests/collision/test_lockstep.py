"""Many pairs' searches in lockstep: bit for bit the outcomes of one pair at a time."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.collision.search import SearchOptions
from setup_assist.collision.search import lockstep as lockstep_mod
from setup_assist.collision.search.kinbatch import PathTable, forward, gradients
from setup_assist.collision.search.kinpath import distance_gradient, pair_path, path_forward
from setup_assist.collision.search.run import run_searches
from setup_assist.collision.search.searcher import make_searcher
from setup_assist.collision.search.types import Task


def _moving_pairs(model, n, seed):
    """``n`` link pairs with collision geometry and at least one joint between them (seeded choice)."""
    links = sorted(lk.name for lk in model.links if lk.collisions)
    cand = [(a, b) for i, a in enumerate(links) for b in links[i + 1 :] if pair_path(model, a, b).columns]
    pick = np.random.default_rng(seed).choice(len(cand), size=min(n, len(cand)), replace=False)
    return [cand[i] for i in sorted(pick)]


def _check_kinematics(model, n_pairs, seed):
    pairs = _moving_pairs(model, n_pairs, seed)
    paths = [pair_path(model, a, b) for a, b in pairs]
    table = PathTable(paths)
    rng = np.random.default_rng(seed)
    n = 400
    pid = rng.integers(0, len(paths), n)
    bounds = model.bounds
    X = np.zeros((n, table.K + 1))
    Q = []
    for i in range(n):
        cols = list(paths[pid[i]].columns)
        lo, hi = bounds[cols, 0], bounds[cols, 1]
        x = lo + (hi - lo) * rng.random(len(cols))
        if i % 7 == 0:
            x = np.where(rng.random(len(cols)) < 0.5, lo, hi)  # the bounds themselves
        X[i, : len(cols)] = x
        q = model.default_configuration().copy()
        q[cols] = x
        Q.append(q)
    T1, T2, Ax, Pt = forward(table, pid, X)
    poses = [path_forward(paths[pid[i]], Q[i]) for i in range(n)]
    for i, p in enumerate(poses):
        assert T1[i].tobytes() == p.T1.tobytes() and T2[i].tobytes() == p.T2.tobytes()
        assert path_forward(paths[pid[i]], Q[i], frames=False).T1.tobytes() == p.T1.tobytes()
    # closest points: consistent with the distance (a gradient), inconsistent or penetrating (None)
    P1 = rng.normal(size=(n, 3)) * 0.3
    P2 = P1 + rng.normal(size=(n, 3)) * 0.05
    d = np.sqrt(((P2 - P1) ** 2).sum(axis=1))
    d[::5] *= 1.5  # points that do not match the distance
    d[1::9] = -0.002  # penetrating
    d[2::11] = 0.0
    got = gradients(table, pid, Ax, Pt, d, P1, P2)
    nones = 0
    for i, p in enumerate(poses):
        ref = distance_gradient(paths[pid[i]], p, P1[i], P2[i], float(d[i]))
        if ref is None:
            assert got[i] is None
            nones += 1
        else:
            assert got[i] is not None and got[i].dtype == ref.dtype and got[i].tobytes() == ref.tobytes()
    assert 0 < nones < n


@pytest.mark.erd
def test_vectorised_kinematics_and_gradient_bit_identical_panda(erd_model):
    _check_kinematics(erd_model("panda"), 30, seed=1)


@pytest.mark.erd
def test_vectorised_kinematics_and_gradient_bit_identical_tiago(erd_model):
    """tiago: long paths on both sides, a prismatic torso joint, many path lengths in one table."""
    m = erd_model("tiago")
    _check_kinematics(m, 60, seed=2)
    assert any(s.kind == 2 for a, b in _moving_pairs(m, 60, 2) for s in pair_path(m, a, b).steps1)


def test_vectorised_kinematics_bit_identical_demo_arm(demo_model):
    _check_kinematics(demo_model, 20, seed=3)


def _tasks(pairs):
    return [Task(i, a, b, None, None) for i, (a, b) in enumerate(pairs)]


def _check_lockstep(model, pairs, options, monkeypatch):
    s = make_searcher(model, pairs, "hull", options)
    tasks = _tasks(pairs)
    one = [s.run(t, None) for t in tasks]
    assert sum(o.evaluations for o in one) > 0
    assert s.run_many(tasks) == one
    assert repr(s.run_many(tasks)) == repr(one)  # bit for bit (floats' reprs are exact)
    rev = s.run_many(tasks[::-1])[::-1]
    assert rev == one
    for size in (1, 7):
        got = []
        for i in range(0, len(tasks), size):
            got.extend(s.run_many(tasks[i : i + size]))
        assert got == one
    monkeypatch.setattr(lockstep_mod, "MIN_POINTS", 1)  # every step vectorised, however small
    assert s.run_many(tasks[::2]) == one[::2]
    monkeypatch.setattr(lockstep_mod, "CELLS", 40)  # steps cut into calls of a point or two
    monkeypatch.setattr(lockstep_mod, "TABLE_CELLS", 50)  # groups of a few pairs
    assert s.run_many(tasks) == one
    return one


@pytest.mark.erd
def test_lockstep_equals_one_pair_at_a_time_panda(erd_model, monkeypatch):
    m = erd_model("panda")
    pairs = _moving_pairs(m, 12, seed=4) + [("panda_hand", "panda_link2"), ("panda_link1", "panda_link6")]
    one = _check_lockstep(m, pairs, SearchOptions(restarts=6), monkeypatch)
    assert any(o.witness is not None or o.hull_witness is not None for o in one)  # hits and misses
    assert any(o.min_distance is not None and o.min_distance > 0 for o in one)


@pytest.mark.erd
def test_lockstep_equals_one_pair_at_a_time_tiago_with_cap(erd_model, monkeypatch):
    """A subset of tiago's pairs, with and without a per-pair evaluation cap (the cap binds on some)."""
    m = erd_model("tiago")
    pairs = _moving_pairs(m, 10, seed=5)
    _check_lockstep(m, pairs, SearchOptions(restarts=3), monkeypatch)
    capped = _check_lockstep(m, pairs, SearchOptions(restarts=3, max_evaluations=60), monkeypatch)
    assert any(o.exhausted for o in capped)


@pytest.mark.erd
def test_run_searches_lockstep_equals_time_limited_path(erd_model, monkeypatch):
    """``run_searches`` without a time limit (lockstep) and with a limit that never binds (per pair)."""
    from setup_assist.collision.search import run as run_mod

    monkeypatch.setattr(run_mod, "LOCKSTEP_MIN_TASKS", 1)
    m = erd_model("panda")
    pairs = _moving_pairs(m, 9, seed=6)
    s = make_searcher(m, pairs, "hull", SearchOptions(restarts=4))
    calls = []
    plain_run_many = s.run_many
    s.run_many = lambda ts, deadline=None: calls.append(len(ts)) or plain_run_many(ts, deadline)
    tasks = _tasks(pairs)
    lock = run_searches(s, tasks)
    seen = []
    per_pair = run_searches(s, tasks, per_pair_s=1e9, on_progress=lambda d, t: seen.append((d, t)))
    assert lock == per_pair and calls  # the first run went through the lockstep groups
    assert seen[0] == (0, len(tasks)) and seen[-1] == (len(tasks), len(tasks))
    progress = []
    assert run_searches(s, tasks, on_progress=lambda d, t: progress.append(d)) == lock
    assert progress[0] == 0 and progress[-1] == len(tasks) and progress == sorted(progress)
    assert run_searches(s, tasks, jobs=2) == lock  # forked workers, round-robin groups


def test_groups_deal_round_robin_and_ungroup_restores_order(monkeypatch):
    from setup_assist.collision.search import run as run_mod

    tasks = [Task(i, f"a{i}", f"b{i}", None, None) for i in range(11)]
    for n in (1, 2, 4, 11, 30):
        groups = run_mod._groups(tasks, n)
        assert len(groups) == min(n, 11) and sorted(t.index for g in groups for t in g) == list(range(11))
        assert run_mod._ungroup([[t.index for t in g] for g in groups]) == list(range(11))
    monkeypatch.setattr(run_mod, "LOCKSTEP_GROUP", 3)
    assert max(len(g) for g in run_mod._groups(tasks, 1)) <= 3


@pytest.mark.erd
def test_collides_mesh_checks_one_pair_with_the_same_answer(erd_model):
    """``collides_mesh`` asks the mesh checker for its pair only: the same bit as checking all pairs."""
    m = erd_model("panda")
    pairs = _moving_pairs(m, 20, seed=7)
    s = make_searcher(m, pairs, "hull", SearchOptions())
    b = m.bounds
    Q = b[:, 0] + (b[:, 1] - b[:, 0]) * np.random.default_rng(8).random((40, len(b)))
    full = s.mesh.collide(Q)
    got = np.array([[s.collides_mesh(k, q) for k in range(len(pairs))] for q in Q])
    assert np.array_equal(got, full) and full.any() and not full.all()


def test_groups_bound_the_table():
    from setup_assist.collision.search.lockstep import groups

    assert groups([]) == []
    assert groups([3, 3, 3], cells=100) == [(0, 3)]
    assert groups([3, 3, 3], cells=12) == [(0, 2), (2, 3)]  # 2 pairs x 2 rows x 3 slots
    assert groups([1, 50, 1, 1], cells=100) == [(0, 1), (1, 2), (2, 4)]  # one long path alone
    assert groups([0, 0], cells=2) == [(0, 1), (1, 2)]  # a pair without joints still takes a slot
    for cells in (4, 10, 37, 1000):
        sl = [int(v) for v in np.random.default_rng(cells).integers(0, 9, 40)]
        runs = groups(sl, cells=cells)
        assert runs[0][0] == 0 and runs[-1][1] == 40 and all(a[1] == b[0] for a, b in zip(runs, runs[1:]))
        assert all(b - a == 1 or 2 * (b - a) * max(1, *sl[a:b]) <= cells for a, b in runs)
