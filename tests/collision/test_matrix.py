"""The collision matrix: MoveIt's laws, statistics, determinism, small and edge cases."""

from __future__ import annotations

import json
from itertools import combinations

import numpy as np
import pytest
from collision_helpers import box_link, joint

from setup_assist.collision import CollisionOptions, CollisionSetupError, compute_collision_matrix, p_upper_95
from setup_assist.collision.checker import CheckerOptions, build_checker
from setup_assist.collision.matrix import ALWAYS_BATCH, CHUNK, NOTES
from setup_assist.collision.sampling import PHASE_MAIN, sample_batch
from setup_assist.fileio import dumps_json

N = 3000


@pytest.fixture(scope="module")
def demo_matrix(demo_model):
    return compute_collision_matrix(demo_model, CollisionOptions(samples=N, seed=3, jobs=1))


def _json_without_time(cm) -> str:
    d = cm.to_json()
    d.pop("elapsed_s")
    return dumps_json(d)


def test_matrix_laws(demo_model, demo_matrix):
    cm = demo_matrix
    links = sorted(demo_model.collision_links)
    assert cm.links == tuple(links)
    keys = [(p.link1, p.link2) for p in cm.pairs]
    assert keys == sorted(keys) == list(combinations(links, 2))  # every pair once, link1 < link2, sorted
    from setup_assist.collision import adjacent_pairs

    adj = adjacent_pairs(demo_model)
    for p in cm.pairs:
        if (p.link1, p.link2) in adj:
            assert p.reason == "Adjacent" and p.samples == 0
        if p.reason == "Never":
            assert p.collisions == 0 and p.witness is None
            assert p.samples == N + cm.always_samples
            assert p.p_upper_95 == pytest.approx(1 - 0.05 ** (1 / p.samples), rel=1e-5)
        elif p.reason is None and p.note is None:
            assert 0 < p.collisions < p.samples and p.witness is not None
        elif p.reason is None:  # kept enabled by the post-pass: a witness on the Never geometry
            assert p.note in NOTES and p.witness is not None
        if p.witness is not None:
            assert [j for j, _ in p.witness] == list(demo_model.active_joint_names)
    assert cm.disabled == tuple((p.link1, p.link2, p.reason) for p in cm.pairs if p.reason)
    counts = cm.counts()
    assert sum(counts.values()) == len(cm.pairs) and counts["Adjacent"] == len(adj)


def test_json_report_keys(demo_matrix):
    d = json.loads(dumps_json(demo_matrix.to_json()))
    for k in ("samples", "seed", "geometry", "backend", "elapsed_s", "pairs"):
        assert k in d
    assert d["samples"] == N and d["seed"] == 3 and d["geometry"] == "hull" and d["backend"] == "coal"
    for p in d["pairs"]:
        assert {"link1", "link2", "reason", "collisions", "samples"} <= set(p)
        assert ("p_upper_95" in p) == (p["reason"] == "Never")
        assert ("witness" in p) == (p["reason"] in (None, "Default", "Always"))


def test_witnesses_really_collide_with_the_other_backend(demo_model, demo_matrix):
    seen = [p for p in demo_matrix.pairs if p.witness is not None]
    assert seen
    chk = build_checker(
        demo_model, CheckerOptions(geometry="hull", backend="fcl"), pairs=[(p.link1, p.link2) for p in seen]
    )
    q = np.stack([demo_model.configuration_from_dict(dict(p.witness)) for p in seen])
    hits = chk.collide(q)
    index = {pair: k for k, pair in enumerate(chk.pairs)}
    for i, p in enumerate(seen):
        assert hits[i, index[(p.link1, p.link2)]], (p.link1, p.link2)


def test_never_pairs_never_collide_in_the_samples_other_backend(demo_model, demo_matrix):
    never = [(p.link1, p.link2) for p in demo_matrix.pairs if p.reason == "Never"]
    assert len(never) >= 10
    chk = build_checker(demo_model, CheckerOptions(geometry="hull", backend="fcl"), pairs=never)
    q = sample_batch(demo_model.bounds, CHUNK, demo_matrix.seed, PHASE_MAIN, 0)  # the first main chunk
    assert not chk.collide(q).any()


def test_same_seed_same_bytes_and_jobs_do_not_matter(demo_model, demo_matrix):
    # 2.5 chunks: several rounds, a partial chunk, and the pool
    again = compute_collision_matrix(demo_model, CollisionOptions(samples=N, seed=3, jobs=2))
    assert _json_without_time(again) == _json_without_time(demo_matrix)
    other = compute_collision_matrix(demo_model, CollisionOptions(samples=N, seed=4, jobs=1))
    assert _json_without_time(other) != _json_without_time(demo_matrix)


def test_jobs_1_equals_jobs_2_on_panda(erd_model):
    m = erd_model("panda")
    a = compute_collision_matrix(m, CollisionOptions(samples=5500, seed=11, jobs=1))
    b = compute_collision_matrix(m, CollisionOptions(samples=5500, seed=11, jobs=2))
    assert _json_without_time(a) == _json_without_time(b)


@pytest.mark.parametrize("samples", [0, 1, 10])
def test_tiny_sample_counts(demo_model, samples):
    cm = compute_collision_matrix(demo_model, CollisionOptions(samples=samples, jobs=2))
    assert cm.samples == samples and cm.always_samples >= ALWAYS_BATCH
    for p in cm.pairs:
        if p.reason == "Never":
            assert p.samples == samples + cm.always_samples
    assert any(d.code == "few-samples" for d in cm.diagnostics)


def _slider_robot(tiny_robot, gap: float):
    """``post`` (a long box) and ``slider`` (a box on a prismatic joint, q in [0, 1]) overlap for
    every q > gap, and are not adjacent (joined through ``mid``, which has geometry far away)."""
    body = (
        box_link("post", (2.0, 0.1, 0.1), xyz=(1.05 + gap, 0.0, 0.0))
        + box_link("mid", (0.05, 0.05, 0.05))
        + box_link("slider", (0.1, 0.1, 0.1))
        + joint("fix", "fixed", "post", "mid", xyz=(0.0, 0.0, 3.0))
        + joint("slide", "prismatic", "mid", "slider", xyz=(0.0, 0.0, -3.0), axis=(1, 0, 0), limits=(0.0, 1.0))
    )
    return tiny_robot("slider", body)


@pytest.mark.parametrize("fraction", [1.0, 0.95])
def test_always_with_fraction_one_means_all_200(tiny_robot, fraction):
    m = _slider_robot(tiny_robot, 1e-5)
    cm = compute_collision_matrix(m, CollisionOptions(samples=100, min_collision_fraction=fraction, jobs=1))
    p = cm.pair("post", "slider")
    assert p.reason == "Always"  # MoveIt with f = 1.0 can never reach "> 200"
    assert p.collisions == ALWAYS_BATCH == p.samples
    assert cm.pair("mid", "post").reason == "Adjacent"


def test_not_always_below_threshold_and_default_before_always(tiny_robot):
    # gap 0.5: collides for q > 0.5 only, about half of the samples: stays enabled
    m = _slider_robot(tiny_robot, 0.5)
    cm = compute_collision_matrix(m, CollisionOptions(samples=500, min_collision_fraction=0.95, jobs=1))
    p = cm.pair("post", "slider")
    assert p.reason is None and 0.3 < p.collisions / p.samples < 0.7
    # a negative gap: overlapping in the default state (q = 0) too, so Default wins
    m = _slider_robot(tiny_robot, -0.01)
    cm = compute_collision_matrix(m, CollisionOptions(samples=10, jobs=1))
    d = cm.pair("post", "slider")
    assert d.reason == "Default" and dict(d.witness) == {"slide": 0.0}


def test_p_upper_95():
    assert p_upper_95(0) == 1.0
    assert p_upper_95(100_000) == pytest.approx(2.9957e-5, rel=1e-4)
    assert p_upper_95(1) == pytest.approx(0.95)


def test_bad_options():
    with pytest.raises(CollisionSetupError, match="min-collision-fraction"):
        CollisionOptions(min_collision_fraction=0.0)
    with pytest.raises(CollisionSetupError, match="geometry"):
        CollisionOptions(geometry="spheres")
    with pytest.raises(CollisionSetupError, match="backend"):
        CollisionOptions(backend="bullet")
    with pytest.raises(CollisionSetupError, match="samples"):
        CollisionOptions(samples=-1)
    assert CollisionOptions(min_collision_fraction=1.0).always_limit == 199
    assert CollisionOptions(min_collision_fraction=0.95).always_limit == 190


def test_decomposed_needs_a_decomposition(demo_model):
    with pytest.raises(CollisionSetupError, match="decomposition"):
        compute_collision_matrix(demo_model, CollisionOptions(samples=10, geometry="decomposed"))


def test_geometry_modes_nest_on_the_demo_arm(demo_model, tmp_path):
    """hull contains the mesh and the decomposition: what collides in mesh/decomposed mode collides
    in hull mode too (on the same samples), so hull Never ⊆ mesh Never and decomposed Never."""
    from setup_assist.geometry import DecomposeOptions, decompose_robot

    dec = decompose_robot(demo_model, DecomposeOptions(cache_dir=tmp_path, jobs=1, fidelity_samples=200))
    res = {
        g: compute_collision_matrix(demo_model, CollisionOptions(samples=2000, geometry=g, decomposition=dec, jobs=1))
        for g in ("hull", "mesh", "decomposed")
    }
    never = {g: {(p.link1, p.link2) for p in cm.pairs if p.reason == "Never"} for g, cm in res.items()}
    assert never["hull"] <= never["mesh"]
    assert never["hull"] <= never["decomposed"]
    for g in ("mesh", "decomposed"):
        for p in res[g].pairs:
            h = res["hull"].pair(p.link1, p.link2)
            if p.reason is None:  # seen colliding in g: also in hull (or classified before sampling)
                assert h.reason in (None, "Default", "Always")


def test_robot_without_joints(tiny_robot):
    body = (
        box_link("a", (0.1, 0.1, 0.1))
        + box_link("m", (0.05, 0.05, 0.05), xyz=(0.0, 0.0, 2.0))
        + box_link("b", (0.1, 0.1, 0.1), xyz=(0.05, 0.0, 0.0))
        + joint("j1", "fixed", "a", "m")
        + joint("j2", "fixed", "m", "b")
    )
    cm = compute_collision_matrix(tiny_robot("rigid", body), CollisionOptions(samples=5, jobs=2))
    assert cm.disabled == (("a", "b", "Default"), ("a", "m", "Adjacent"), ("b", "m", "Adjacent"))
    assert cm.pair("a", "b").witness == ()
