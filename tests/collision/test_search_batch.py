"""Batched evaluation of the targeted search: the same values and the same decisions as one at a time."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from setup_assist.collision.search import SearchOptions
from setup_assist.collision.search.falsify import falsify_pairs
from setup_assist.collision.search.minimize import minimize_signed_distance
from setup_assist.collision.search.searcher import make_searcher, pair_rng


def _pairs(model, n, seed=0):
    """``n`` link pairs with collision geometry, neither adjacent nor rigidly attached (seeded choice)."""
    links = sorted(lk.name for lk in model.links if lk.collisions)
    from setup_assist.collision.search.kinpath import pair_path

    cand = [(a, b) for i, a in enumerate(links) for b in links[i + 1 :] if len(pair_path(model, a, b).columns) >= 2]
    pick = np.random.default_rng(seed).choice(len(cand), size=min(n, len(cand)), replace=False)
    return [cand[i] for i in sorted(pick)]


def _searcher(model, pairs):
    return make_searcher(model, pairs, "hull", SearchOptions())


def _same_result(a, b):
    for f in fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
            assert va is not None and vb is not None and np.array_equal(va, vb), f.name
            assert va.tobytes() == vb.tobytes(), f.name  # bit for bit (signs of zeros too)
        else:
            assert va == vb, f.name


def _check_values(model, n_pairs, seed):
    pairs = _pairs(model, n_pairs, seed)
    s = _searcher(model, pairs)
    rng = np.random.default_rng(seed)
    for k in range(len(pairs)):
        f, cols = s._objective(s.search, k)
        objs = [f] + [s._objective(s.search, k, e)[0] for e in s.search.element_pairs(k)[:2]]
        b = s.bounds[cols]
        X = b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((13, len(cols)))
        X[0] = b[:, 0]  # the bounds themselves
        X[1] = b[:, 1]
        for g in objs:
            one = [g.value_only(x) for x in X]
            assert g.values(X) == one  # exactly, not approximately
            assert g.values(X[:1]) == one[:1] and g.values(X[:0]) == []
            assert [g(x)[0] for x in X] == one  # the value with gradient is the same number
            assert all(type(v) is float for v in g.values(X))


@pytest.mark.erd
def test_batched_values_equal_single_values_panda(erd_model):
    _check_values(erd_model("panda"), 6, seed=1)


def test_batched_values_equal_single_values_demo_arm(demo_model):
    _check_values(demo_model, 6, seed=2)


def _run(s, k, batch, **kw):
    f, cols = s._objective(s.search, k)
    a, b = s.search.pairs[k]
    return minimize_signed_distance(f, s.bounds[cols], pair_rng(0, a, b), probe_batch=batch, hit_below=s.tol, **kw)


def _without_values(f):
    """``f`` with ``value_only`` but no ``values``: the tracker's one-call-per-row path."""

    def g(x):
        return f(x)

    g.value_only = f.value_only
    return g


@pytest.mark.erd
@pytest.mark.parametrize("kw", [{}, {"max_evaluations": 37}, {"min_depth": 0.0}])
def test_search_independent_of_batch_grouping_panda(erd_model, kw):
    """Per pair: the same x, value, evaluations, first hit, exhaustion for every probe grouping."""
    m = erd_model("panda")
    pairs = [("panda_link1", "panda_link6"), ("panda_hand", "panda_link2"), ("panda_link0", "panda_link5")]
    pairs += _pairs(m, 3, seed=3)
    s = _searcher(m, pairs)
    hits = 0
    for k in range(len(pairs)):
        ref = _run(s, k, 1, restarts=6, **kw)
        for batch in (None, 3, 8, 100):
            _same_result(_run(s, k, batch, restarts=6, **kw), ref)
        f, cols = s._objective(s.search, k)
        a, b = pairs[k]
        plain = minimize_signed_distance(
            _without_values(f), s.bounds[cols], pair_rng(0, a, b), hit_below=s.tol, restarts=6, **kw
        )
        _same_result(plain, ref)
        hits += ref.hit
        if "max_evaluations" in kw:
            assert ref.evaluations <= kw["max_evaluations"]
    assert hits >= 1  # the grouping was also checked on a search that stops inside a batch (the hit)


def test_stop_inside_a_batch_counts_like_one_at_a_time():
    """A depth stop at the 3rd of 8 probes counts 3 evaluations, batched or not (analytic function)."""
    target = np.array([0.3, -0.2])

    def f(x):
        return float(np.linalg.norm(x - target)) - 0.25, None

    f.value_only = lambda x: f(x)[0]
    f.values = lambda X: [f(x)[0] for x in X]
    for kw in ({"min_depth": 0.0}, {"max_evaluations": 5}, {"min_depth": 0.0, "max_evaluations": 2}):
        res = [
            minimize_signed_distance(
                g, np.array([[-1.0, 1.0]] * 2), np.random.default_rng(4), restarts=3, probe_batch=pb, **kw
            )
            for g, pb in ((f, None), (f, 3), (_without_values(f), None))
        ]
        for r in res[1:]:
            _same_result(r, res[0])


@pytest.mark.erd
def test_falsification_per_pair_independent_of_grouping(erd_model):
    """Each pair's result is the same searched alone, with all pairs, or in reverse order."""
    m = erd_model("panda")
    pairs = _pairs(m, 5, seed=5)
    together = falsify_pairs(m, pairs, restarts=4)
    reverse = falsify_pairs(m, pairs[::-1], restarts=4)[::-1]
    alone = [falsify_pairs(m, [p], restarts=4)[0] for p in pairs[:2]]
    assert together == reverse
    assert together[:2] == alone
    assert sum(r.evaluations for r in together) > 0


@pytest.mark.erd
def test_evaluation_cap_is_deterministic_and_bounds_each_pair(erd_model):
    """``SearchOptions.max_evaluations``: a count, not a clock; a cap that does not bind changes nothing."""
    from setup_assist.collision.search.types import Task

    m = erd_model("panda")
    pairs = _pairs(m, 4, seed=6)
    tasks = [Task(i, a, b, None, None) for i, (a, b) in enumerate(pairs)]

    def run(cap):
        s = make_searcher(m, pairs, "hull", SearchOptions(restarts=6, max_evaluations=cap))
        return [s.run(t, None) for t in tasks]

    free, capped = run(None), run(40)
    assert capped == run(40)  # same cap, same outcomes
    assert run(10**9) == free
    for o, f in zip(capped, free):
        assert o.evaluations <= 41  # + one final evaluation of the whole pair after single shape pairs
        if f.evaluations <= 40:
            assert o == f  # the cap did not bind on this pair
        else:
            assert o.exhausted
    assert any(o.exhausted for o in capped) and not any(o.exhausted for o in free)


def test_audit_evaluation_cap_reproducible(demo_model, tmp_path):
    """The audit with ``max_evaluations`` and no time cap: the same report twice, the cap in the JSON."""
    from setup_assist.audit import AuditOptions, audit_srdf
    from setup_assist.audit.output import report_to_dict
    from setup_assist.srdf import parse_srdf

    srdf_path = tmp_path / "demo.srdf"
    srdf_path.write_text(
        '<?xml version="1.0"?>\n<robot name="demo_arm">\n'
        '  <disable_collisions link1="upper_arm_link" link2="wrist_1_link" reason="Never"/>\n'
        '  <disable_collisions link1="base_link" link2="forearm_link" reason="Never"/>\n</robot>\n'
    )
    srdf = parse_srdf(srdf_path)
    opts = AuditOptions(samples=0, seed=1, jobs=1, budget_s=None, max_evaluations=25)
    a, b = (report_to_dict(audit_srdf(demo_model, srdf, opts), timing=False) for _ in range(2))
    assert a == b and a["max_evaluations"] == 25
    searched = [e for e in a["entries"] if e.get("searched")]
    assert searched and all(e["search_evaluations"] <= 26 for e in searched)
    assert any(e["budget_exhausted"] for e in searched)  # the cap did cut a search short
    plain = report_to_dict(audit_srdf(demo_model, srdf, AuditOptions(samples=0, seed=1, jobs=1)), timing=False)
    assert "max_evaluations" not in plain  # reports without the cap keep their bytes
    with pytest.raises(ValueError):
        AuditOptions(max_evaluations=0)


def test_coal_distance_with_refilled_transforms_equals_fresh_ones():
    """The backend refills two coal transforms per query: the same bits as new transforms, no carry-over."""
    coal = pytest.importorskip("coal")
    from setup_assist.collision.backends import make_backend

    be = make_backend("coal")
    rng = np.random.default_rng(7)
    pts = coal.StdVec_Vec3s()
    for v in rng.normal(size=(30, 3)) * [0.1, 0.05, 0.2]:
        pts.append(v)
    geoms = [coal.Box(0.2, 0.1, 0.3), coal.Capsule(0.05, 0.2), coal.Convex.convexHull(pts, False, None)]
    req = coal.DistanceRequest()
    req.enable_signed_distance = True

    def pose():
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = q, rng.normal(size=3) * 0.15
        return T

    n_pen = 0
    for i in range(300):
        ga, gb = geoms[i % 3], geoms[(i + 1 + i // 3) % 3]
        Ta, Tb = pose(), pose()
        if i % 2:  # a collision query in between refills the same transforms
            be.collide_rel(ga, gb, Ta[:3, :3], Ta[:3, 3], 0.0)
        d, p1, p2 = be.distance(ga, Ta, gb, Tb)  # strided views of the poses
        res = coal.DistanceResult()
        tfa = coal.Transform3s(np.ascontiguousarray(Ta[:3, :3]), Ta[:3, 3].copy())
        tfb = coal.Transform3s(np.ascontiguousarray(Tb[:3, :3]), Tb[:3, 3].copy())
        coal.distance(ga, tfa, gb, tfb, req, res)
        assert d == res.min_distance  # bit for bit
        assert p1.tobytes() == np.asarray(res.getNearestPoint1()).tobytes()
        assert p2.tobytes() == np.asarray(res.getNearestPoint2()).tobytes()
        n_pen += d < 0
    assert 0 < n_pen < 300  # penetrating and separated poses both checked
