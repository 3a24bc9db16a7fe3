"""Warm Dask workers: a second run of the same computation on the same cluster ships and builds nothing."""

from __future__ import annotations

from dataclasses import replace

import pytest


@pytest.mark.slow
def test_a_second_run_on_the_same_cluster_ships_no_context_and_gives_the_same_matrix(demo_model, dask_client, monkeypatch):
    from setup_assist import executors
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.collision.sampling import SamplingContext
    from setup_assist.collision.search.remote import SearchContext

    opts = CollisionOptions(samples=3000, seed=3, executor=executors.DaskExecutor(dask_client))
    first = compute_collision_matrix(demo_model, opts).to_json()
    assert first["falsify"] and first["counts"]["Never"] > 0, "both the sampling and the search ran on the cluster"
    warm = dask_client.run(executors._has_warm, SamplingContext(None, None, 0).fingerprint)  # a key never used
    assert not any(warm.values())
    shipped = []
    real = dask_client.scatter

    def spy(data, *a, **k):
        if isinstance(data, (SamplingContext, SearchContext)):
            shipped.append(type(data).__name__)
        return real(data, *a, **k)

    monkeypatch.setattr(dask_client, "scatter", spy)
    second = compute_collision_matrix(demo_model, opts).to_json()
    monkeypatch.undo()
    local = compute_collision_matrix(demo_model, replace(opts, executor=None, jobs=1)).to_json()
    for d in (first, second, local):
        d.pop("elapsed_s")
    assert second == first == local
    assert shipped == [], "the contexts were warm on every worker"
    kept = dask_client.run(lambda: len(executors._WARM))
    assert all(1 <= n <= executors.WARM_CONTEXTS for n in kept.values()), kept


def test_warm_contexts_are_bounded_least_recently_used_first(monkeypatch):
    from collections import OrderedDict

    from setup_assist import executors

    monkeypatch.setattr(executors, "_WARM", OrderedDict())
    for k in ("a", "b", "a", "c"):  # "a" used again: "b" is the oldest when "c" comes
        if executors._has_warm(k):
            executors._dask_call(None, k, None, lambda c, s, t: c, None)
        else:
            executors._keep_warm(k, object())
    assert list(executors._WARM) == ["a", "c"][-executors.WARM_CONTEXTS :]
    with pytest.raises(RuntimeError, match="no longer warm"):
        executors._dask_call(None, "b", None, lambda c, s, t: c, None)


def test_a_pinned_context_outlives_newer_ones(monkeypatch):
    """A session using a warm context pins it: other clients' contexts cannot evict it mid-session."""
    from collections import OrderedDict

    from setup_assist import executors

    monkeypatch.setattr(executors, "_WARM", OrderedDict())
    monkeypatch.setattr(executors, "_PINS", {})
    executors._keep_warm("a", object())
    assert executors._pin_if_warm("a") and not executors._pin_if_warm("zz")
    for k in ("b", "c", "d"):
        executors._keep_warm(k, object())
    assert "a" in executors._WARM and len(executors._WARM) == executors.WARM_CONTEXTS
    executors._unpin("a")
    executors._keep_warm("e", object())
    assert "a" not in executors._WARM
