"""The targeted search on a Dask cluster gives what the local processes give (and runs there)."""

from __future__ import annotations

import pytest

PAIRS = [
    ("forearm_link", "wrist_2_link"),
    ("gripper_base", "wrist_2_link"),
    ("base_link", "forearm_link"),
    ("finger_left_link", "wrist_1_link"),
    ("finger_right_link", "forearm_link"),
]


@pytest.mark.slow
def test_falsification_on_dask_equals_local_and_runs_on_the_workers(demo_model, dask_client, monkeypatch):
    from setup_assist.collision.search import run
    from setup_assist.collision.search.falsify import falsify_pairs
    from setup_assist.executors import DaskExecutor

    local = falsify_pairs(demo_model, PAIRS, jobs=2)

    def no_local_search(*a, **k):
        raise AssertionError("the search ran in this process, not on the cluster")

    monkeypatch.setattr(run, "_run_tasks", no_local_search)
    remote = falsify_pairs(demo_model, PAIRS, executor=DaskExecutor(dask_client))
    assert remote == local
    assert sum(f.evaluations for f in remote) > 0


@pytest.mark.slow
def test_audit_with_a_time_budget_keeps_its_search_local(demo_model, dask_client, monkeypatch):
    """Deadlines are this process's clock: with ``budget_s`` the search does not go remote."""
    from setup_assist.collision.search import PairSearcher, SearchOptions, Task, make_checker, remote, run_searches
    from setup_assist.executors import DaskExecutor

    def no_remote(*a, **k):
        raise AssertionError("a time-limited search went to the cluster")

    monkeypatch.setattr(remote, "run_on_executor", no_remote)
    chk = make_checker(demo_model, "hull", "coal", PAIRS)
    searcher = PairSearcher(demo_model, PAIRS, chk, chk, SearchOptions(), "hull")
    tasks = [Task(i, a, b, None, None) for i, (a, b) in enumerate(PAIRS)]
    out = run_searches(searcher, tasks, jobs=1, deadline=1e18, executor=DaskExecutor(dask_client))
    assert len(out) == len(PAIRS)
