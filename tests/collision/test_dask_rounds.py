"""Dask sessions without a fixed cost per round: small maps run in the client, results come in
task order, the search's tasks are strided."""

from __future__ import annotations

import os

import pytest


@pytest.mark.slow
def test_a_small_map_runs_in_the_client_and_a_large_one_on_the_workers(dask_client):
    from types import SimpleNamespace

    from setup_assist.executors import DaskExecutor

    def _where(context, shared, task):  # a task: which process ran it, with its inputs (pickled by value)
        return os.getpid(), context.n, shared, task

    me = os.getpid()
    workers = set(dask_client.run(os.getpid).values())
    ex = DaskExecutor(dask_client)
    with ex.session(SimpleNamespace(n=7)) as s:
        small = list(s.map(_where, [1, 2], "sh", work=[0.1, 0.1]))  # nothing measured yet, <= 1 unit
        assert [r[0] for r in small] == [me, me]
        assert [r[1:] for r in small] == [(7, "sh", 1), (7, "sh", 2)]
        s.unit_s[_where] = 10.0  # a unit now costs far more than a round trip
        big = list(s.map(_where, list(range(12)), "sh", work=[1.0] * 12))
        assert {r[0] for r in big} <= workers and me not in {r[0] for r in big}
        assert [r[1:] for r in big] == [(7, "sh", t) for t in range(12)], "task order kept"
        s.unit_s[_where] = 1e-9  # and now far less
        assert {r[0] for r in s.map(_where, [5], None, work=[3.0])} == {me}
        # no work hint: always on the cluster
        assert {r[0] for r in s.map(_where, [1, 2, 3])} <= workers


def test_strided_groups_cover_every_task_once_and_spread_runs():
    from setup_assist.collision.search.lockstep import strided_groups

    g = strided_groups(10, 4)
    assert g == [[0, 4, 8], [1, 5, 9], [2, 6], [3, 7]]
    assert sorted(i for grp in strided_groups(387, 12) for i in grp) == list(range(387))
    assert strided_groups(3, 12) == [[0], [1], [2]] and strided_groups(0, 4) == []


@pytest.mark.slow
def test_remote_lockstep_groups_give_the_local_outcomes(demo_model, dask_client, monkeypatch):
    """From LOCKSTEP_MIN_TASKS pairs on the workers search their strided groups in lockstep."""
    from setup_assist.collision.search import remote
    from setup_assist.collision.search.falsify import falsify_pairs
    from setup_assist.executors import DaskExecutor

    pairs = sorted({(a, b) for a, b in remote_pairs(demo_model)})[:9]
    local = falsify_pairs(demo_model, pairs, jobs=1)
    monkeypatch.setattr(remote, "LOCKSTEP_MIN_TASKS", 2)
    from setup_assist import executors

    asked = []
    real = executors._DaskSession.map

    def spy(self, fn, tasks, shared=None, **kw):  # in this process: what the session is asked to run
        asked.append((fn.__name__, shared, len(tasks)))
        return real(self, fn, tasks, shared, **kw)

    monkeypatch.setattr(executors._DaskSession, "map", spy)
    assert falsify_pairs(demo_model, pairs, executor=DaskExecutor(dask_client)) == local
    assert asked == [("search_tasks", True, 2 * remote.GROUPS_PER_WORKER)], asked


def remote_pairs(model):
    """Link pairs of the demo arm's links with collision geometry."""
    from itertools import combinations

    return combinations(sorted(model.collision_links), 2)
