"""The targeted search's batched narrow phase: bit for bit the one-query-at-a-time distances.

``PairChecker.distances_link_poses`` (the lockstep search's narrow phase) sends all of a step's
shape pairs to the backend in one call (``CoalBackend.distances_posed``); the reference is
``PairChecker.distance_link_poses`` (one ``Backend.distance`` per shape pair, the first strict
minimum, a ``PairDistance``). The collisions JSON records each pair's evaluation count,
closest distance and witness, so every distance, label and point must be the same bits.
"""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.collision.search.checking import make_checker


def _links(model):
    return sorted(lk.name for lk in model.links if lk.collisions)


def _check(model, geometry, backend, n_conf, seed, max_pairs=None):
    links = _links(model)
    pairs = [(a, b) for i, a in enumerate(links) for b in links[i + 1 :]]
    rng = np.random.default_rng(seed)
    if max_pairs is not None and len(pairs) > max_pairs:
        pairs = [pairs[i] for i in sorted(rng.choice(len(pairs), max_pairs, replace=False))]
    chk = make_checker(model, geometry, backend, pairs)
    idx = chk._link_index
    lo, hi = model.bounds[:, 0], model.bounds[:, 1]
    multi = 0
    checked = 0
    penetrating = 0
    for c in range(n_conf):
        q = lo + (hi - lo) * rng.random(len(lo))
        if c % 5 == 0:
            q = np.where(rng.random(len(lo)) < 0.5, lo, hi)  # joint limits: many contacts
        T = chk._kin.forward(q)
        queries = []
        for k, (a, b) in enumerate(pairs):
            queries.append((T[idx[a]], T[idx[b]], k, None))
            elems = chk.element_pairs(k)
            if len(elems) > 1:
                multi += 1
                queries.extend((T[idx[a]], T[idx[b]], k, e) for e in elems)
        got = chk.distances_link_poses(queries)
        assert len(got) == len(queries)
        for (T1, T2, k, e), (d, p1, p2) in zip(queries, got):
            ref = chk.distance_link_poses(T1, T2, k) if e is None else chk.distance_link_poses(T1, T2, k, e)
            assert type(d) is float
            assert np.float64(d).tobytes() == np.float64(ref.distance).tobytes(), (pairs[k], e, d, ref.distance)
            assert np.asarray(p1).tobytes() == ref.point1.tobytes() and np.asarray(p2).tobytes() == ref.point2.tobytes()
            checked += 1
            penetrating += d < 0
    return checked, multi, penetrating


@pytest.mark.parametrize("name", ["tiago", "talos"])
def test_batched_narrow_phase_bit_identical_all_pairs(erd_model, name):
    """Every pair of tiago / talos (hulls), random and joint-limit configurations, penetrations included."""
    checked, multi, penetrating = _check(erd_model(name), "hull", "coal", 12, seed=7)
    assert checked > 10_000 and penetrating > 0
    if name == "tiago":  # links with several collision shapes: the first strict minimum is chosen
        assert multi > 0


def test_batched_narrow_phase_bit_identical_meshes_and_fcl(erd_model):
    """Triangle meshes (coal BVH distance) and the fcl backend (no batch method: one query per shape pair)."""
    m = erd_model("panda")
    assert _check(m, "mesh", "coal", 6, seed=3)[0] > 300
    assert _check(m, "hull", "fcl", 4, seed=5)[0] > 200


def test_batched_narrow_phase_keeps_the_first_strict_minimum(erd_model):
    """Of equal distances the first shape pair's answer is kept (as one query at a time)."""
    m = erd_model("tiago")
    links = _links(m)
    chk = make_checker(m, "hull", "coal", [(a, b) for i, a in enumerate(links) for b in links[i + 1 :]])
    k = next(k for k in range(len(chk.pairs)) if len(chk.element_pairs(k)) > 1)
    dist = chk._dist
    calls = []

    class Ties:
        def distances_posed(self, ga, Ta, gb, Tb):
            calls.append(len(ga))
            return [(0.25, np.full(3, float(i)), np.zeros(3)) for i in range(len(ga))]

    real = dist.backend
    dist.backend = Ties()
    try:
        ((d, p1, _),) = chk.distances_link_poses([(np.eye(4), np.eye(4), k, None)])
    finally:
        dist.backend = real
    assert calls == [len(chk.element_pairs(k))] and d == 0.25 and p1.tolist() == [0.0, 0.0, 0.0]


def test_tiny_step_test_equals_numpy_abs_max():
    """SPG's end-of-run test ``_tiny`` is ``np.abs(d).max() < 1e-9`` on every input, specials included."""
    from setup_assist.collision.search.minimize import _tiny

    rng = np.random.default_rng(11)
    edge = np.array([1e-9, -1e-9, np.nextafter(1e-9, 0), -np.nextafter(1e-9, 0), np.nextafter(1e-9, 1)])
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, 1e-10, -3e-10])
    pool = np.concatenate([edge, special, rng.normal(size=50) * 1e-9, rng.normal(size=50)])
    agree = {True: 0, False: 0}
    for _ in range(20_000):
        k = int(rng.integers(1, 21))
        d = (
            pool[rng.integers(0, len(pool), k)]
            if rng.random() < 0.7
            else rng.normal(size=k) * 10.0 ** rng.integers(-12, 0)
        )
        want = float(np.abs(d).max()) < 1e-9
        assert _tiny(d.tolist()) is want, d
        agree[want] += 1
    assert min(agree.values()) > 1000  # both answers were exercised
