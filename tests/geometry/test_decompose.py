"""decompose_robot: decomposition, convex shortcut, cache, determinism, time budget, bad meshes."""

from __future__ import annotations

import time

import numpy as np
import pytest
from geom_helpers import TWO_BOXES_VOLUME, box, flat_square, l_shape, two_overlapping_boxes, u_shape

from setup_assist.geometry import DecomposeOptions, DecompositionError, decompose_robot
from setup_assist.geometry import pool as pool_mod


def _same_pieces(a, b) -> bool:
    if a.keys() != b.keys():
        return False
    for k in a:
        if len(a[k]) != len(b[k]):
            return False
        for p, q in zip(a[k], b[k]):
            if not (np.array_equal(p.vertices, q.vertices) and np.array_equal(p.faces, q.faces)):
                return False
    return True


@pytest.fixture
def count_jobs(monkeypatch):
    """Count the jobs handed to worker processes (CoACD or hull)."""
    calls: list[int] = []
    real = pool_mod.run_jobs

    def counting(jobs, **kw):
        calls.append(len(jobs))
        return real(jobs, **kw)

    monkeypatch.setattr(pool_mod, "run_jobs", counting)
    return calls


def test_demo_robot_concave_meshes_decompose_close_to_their_volume(demo_model, tmp_path):
    progress = []
    res = decompose_robot(
        demo_model, DecomposeOptions(cache_dir=tmp_path), on_progress=lambda d, t: progress.append((d, t))
    )
    assert progress[0] == (0, 5) and progress[-1] == (5, 5)
    assert [d for d, _ in progress] == sorted(d for d, _ in progress)
    for link, hull_ratio in (("shoulder_link", 2.216), ("wrist_1_link", 1.570)):
        r = res.report(link, 0)
        assert r.method == "coacd" and r.pieces >= 2, r
        assert r.hull_ratio == pytest.approx(hull_ratio, abs=0.01)
        assert r.union_ratio == pytest.approx(1.0, abs=0.02)  # the union is much closer than the hull
        assert r.outward_max < 0.2 * r.hull_outward_max
        assert r.uncovered_max < 1e-3
        assert len(res.pieces[(link, 0)]) == r.pieces
    # convex meshes: their hull, without CoACD
    for link in ("upper_arm_link", "finger_left_link", "finger_right_link"):
        r = res.report(link, 0)
        assert r.method == "convex" and r.pieces == 1 and r.coacd_s == 0.0 and r.faces_decomposed is None
    # primitives are not decomposed
    assert ("base_link", 0) not in res.pieces and ("forearm_link", 0) not in res.pieces
    # pieces are in the element frame with scale applied: the mm-mesh upper arm is ~0.5 m long
    ua = res.pieces[("upper_arm_link", 0)][0]
    assert 0.45 < np.ptp(ua.vertices[:, 2]) < 0.55
    assert all(p.volume > 0 for ps in res.pieces.values() for p in ps)
    assert not any(p.vertices.flags.writeable or p.faces.flags.writeable for ps in res.pieces.values() for p in ps)
    assert res.diagnostics == ()


def test_second_run_comes_from_the_cache(demo_model, tmp_path, count_jobs):
    opts = DecomposeOptions(cache_dir=tmp_path / "cache")
    t0 = time.perf_counter()
    first = decompose_robot(demo_model, opts)
    t_first = time.perf_counter() - t0
    assert not any(r.cache_hit for r in first.reports) and count_jobs == [5]
    t0 = time.perf_counter()
    second = decompose_robot(demo_model, opts)
    t_second = time.perf_counter() - t0
    assert all(r.cache_hit for r in second.reports)
    assert count_jobs == [5]  # no new job: nothing decomposed
    assert _same_pieces(first.pieces, second.pieces)
    assert [r.to_dict(timing=False) for r in first.reports] == [r.to_dict(timing=False) for r in second.reports]
    assert t_second < 0.5 * t_first  # ~1.5 s of CoACD against a few ms of cache reads


def test_other_options_or_no_cache_recompute(load_tiny, tmp_path, count_jobs):
    model = load_tiny({"b": (box(), None)})
    cache = tmp_path / "cache"
    assert not decompose_robot(model, DecomposeOptions(cache_dir=cache)).reports[0].cache_hit
    assert decompose_robot(model, DecomposeOptions(cache_dir=cache, jobs=1, time_budget_s=5.0)).reports[0].cache_hit
    assert count_jobs == [1]  # jobs and the budget do not change the result: same key
    assert not decompose_robot(model, DecomposeOptions(cache_dir=cache, threshold=0.2)).reports[0].cache_hit
    assert not decompose_robot(model, DecomposeOptions(cache_dir=cache, use_cache=False)).reports[0].cache_hit
    assert count_jobs == [1, 1, 1]


def test_corrupt_cache_entry_is_a_miss(load_tiny, tmp_path):
    from setup_assist.geometry.cache import DecompositionCache

    model = load_tiny({"l": (box(), None)})
    opts = DecomposeOptions(cache_dir=tmp_path / "c")
    r1 = decompose_robot(model, opts)
    path = DecompositionCache(tmp_path / "c").path(r1.reports[0].key)
    path.write_bytes(b"garbage")
    r2 = decompose_robot(model, opts)
    assert not r2.reports[0].cache_hit and _same_pieces(r1.pieces, r2.pieces)
    assert decompose_robot(model, opts).reports[0].cache_hit  # rewritten


def test_same_result_whatever_the_job_count(load_tiny):
    model = load_tiny({"l": (l_shape(), None), "u": (u_shape(), None)})
    one = decompose_robot(model, DecomposeOptions(use_cache=False, jobs=1, fidelity_samples=500))
    two = decompose_robot(model, DecomposeOptions(use_cache=False, jobs=2, fidelity_samples=500))
    assert _same_pieces(one.pieces, two.pieces)
    assert [r.to_dict(timing=False) for r in one.reports] == [r.to_dict(timing=False) for r in two.reports]
    assert all(r.method == "coacd" and r.pieces >= 2 for r in one.reports)


def test_identical_meshes_are_decomposed_once(load_tiny, count_jobs):
    model = load_tiny({"a": (l_shape(), None), "b": (l_shape(), None)})
    res = decompose_robot(model, DecomposeOptions(use_cache=False))
    assert count_jobs == [1]
    assert res.report("b", 0).same_as == "a[0]:mesh" and res.report("b", 0).time_s == 0.0
    assert _same_pieces({0: res.pieces[("a", 0)]}, {0: res.pieces[("b", 0)]})


def test_time_budget_falls_back_to_the_hull_in_bounded_time(load_tiny, tmp_path):
    model = load_tiny({"u": (u_shape(), None), "b": (box(), None)})
    opts = DecomposeOptions(cache_dir=tmp_path / "c", time_budget_s=0.01, jobs=1)
    t0 = time.perf_counter()
    res = decompose_robot(model, opts)
    assert time.perf_counter() - t0 < 15.0  # ~2 s alone: catches a hang, not a slow machine
    r = res.report("u", 0)
    assert r.method == "hull" and r.fallback_kind == "timeout" and "time budget of 0.01 s" in r.fallback
    assert r.pieces == 1 and r.union_volume == pytest.approx(r.hull_volume)
    assert [d.code for d in r.diagnostics] == ["decompose-timeout"]
    assert r.diagnostics[0].line is not None  # points at the URDF element
    assert res.report("b", 0).method == "convex"  # the worker was replaced after the kill
    # a cached timeout stands for the same (or a smaller) budget, not for a larger one
    assert decompose_robot(model, opts).report("u", 0).cache_hit
    bigger = decompose_robot(model, DecomposeOptions(cache_dir=tmp_path / "c", time_budget_s=60.0))
    assert not bigger.report("u", 0).cache_hit and bigger.report("u", 0).method == "coacd"


def test_bad_meshes_decompose_or_fall_back_with_a_diagnostic(load_tiny):
    v, f = u_shape()
    model = load_tiny(
        {
            "flat": (flat_square(), None),
            "open": ((v, f[1:]), None),
            "mirrored": (l_shape(), "1 -1 1"),
            "inside_out": ((l_shape()[0], l_shape()[1][:, ::-1]), None),
            "tiny": (l_shape(), "0.001 0.001 0.001"),
            "huge": (l_shape(), "1000 1000 1000"),
        }
    )
    res = decompose_robot(model, DecomposeOptions(use_cache=False, fidelity_samples=1000))
    codes = {r.link: [d.code for d in r.diagnostics] for r in res.reports}

    flat = res.report("flat", 0)
    assert flat.method == "hull" and flat.fallback_kind == "flat" and "mesh-flat" in codes["flat"]
    # its hull is the thin box of geometry.hull.slab_hull (a solid containing it, 1e-4 of its size thick)
    assert 0.0 < flat.hull_volume < 1e-6

    op = res.report("open", 0)  # one triangle missing: the hole is closed, then decomposed
    assert op.watertight and "mesh-repaired" in codes["open"] and op.faces == len(f)
    assert op.method == "coacd" and op.pieces >= 2 and op.union_ratio == pytest.approx(1.0, abs=0.03)

    ref = 2 * 0.1 * 0.03 * 0.03 - 0.03**3
    mir = res.report("mirrored", 0)
    assert mir.method == "coacd" and mir.original_volume == pytest.approx(ref, rel=1e-5)
    assert mir.union_ratio == pytest.approx(1.0, abs=0.03)
    mp = res.pieces[("mirrored", 0)]
    assert all(p.volume > 0 for p in mp)
    assert max(p.vertices[:, 1].max() for p in mp) <= 1e-6 and min(p.vertices[:, 1].min() for p in mp) < -0.029

    io = res.report("inside_out", 0)
    assert "mesh-inside-out" in codes["inside_out"] and io.original_volume == pytest.approx(ref, rel=1e-5)
    assert io.method == "coacd" and io.union_ratio == pytest.approx(1.0, abs=0.03)

    tiny, huge = res.report("tiny", 0), res.report("huge", 0)
    assert "mesh-tiny" in codes["tiny"] and "mesh-huge" in codes["huge"]
    for r in (tiny, huge):  # CoACD sees a normalised mesh: the result does not depend on the size
        assert r.method == "coacd" and r.union_ratio == pytest.approx(1.0, abs=0.03)
        assert r.pieces == mir.pieces


def test_open_mesh_that_cannot_be_repaired_is_handled_within_the_budget(load_tiny):
    v, f = u_shape()
    t = v[f]
    back = np.all(np.abs(t[:, :, 1]) < 1e-9, axis=1)  # remove the whole y = 0 side of the U
    model = load_tiny({"shell": ((v, f[~back]), None)})
    t0 = time.perf_counter()
    res = decompose_robot(model, DecomposeOptions(use_cache=False, time_budget_s=3.0, fidelity_samples=300))
    assert time.perf_counter() - t0 < 20.0  # ~4 s alone (the 3 s budget): catches a hang
    r = res.report("shell", 0)
    codes = [d.code for d in r.diagnostics]
    assert not r.watertight and r.original_volume is None and r.hull_ratio is None and "mesh-not-watertight" in codes
    if r.method == "hull":  # CoACD remeshes open meshes first, which can take longer than 3 s
        assert r.fallback_kind == "timeout" and "decompose-timeout" in codes
    else:
        assert r.method == "coacd" and r.pieces >= 2


def test_mesh_of_convex_shells_gets_one_hull_per_shell(load_tiny, count_jobs):
    model = load_tiny({"boxes": (two_overlapping_boxes(), None)})
    r = decompose_robot(model, DecomposeOptions(use_cache=False)).report("boxes", 0)
    assert r.method == "convex-parts" and r.pieces == 2 and r.coacd_s == 0.0
    assert r.original_volume == pytest.approx(TWO_BOXES_VOLUME, rel=1e-5)
    assert r.union_ratio == pytest.approx(1.0, abs=1e-4) and r.hull_ratio > 1.4
    assert r.outward_max < 1e-5 and r.uncovered_max < 1e-5


def test_huge_face_count_is_simplified_first(load_tiny):
    import trimesh

    v, f = u_shape()
    t = trimesh.Trimesh(v, f, process=False)
    for _ in range(4):
        t = t.subdivide()
    model = load_tiny({"dense": ((np.asarray(t.vertices), np.asarray(t.faces)), None)})
    res = decompose_robot(model, DecomposeOptions(use_cache=False, face_cap=500, fidelity_samples=300))
    r = res.report("dense", 0)
    assert r.faces > 5000 and r.faces_decomposed <= 550
    assert "mesh-simplified" in [d.code for d in r.diagnostics]
    assert r.method == "coacd" and r.union_ratio == pytest.approx(1.0, abs=0.05)  # measured on the full mesh


def test_pieces_that_do_not_cover_the_mesh_are_rejected(demo_model):
    res = decompose_robot(demo_model, DecomposeOptions(use_cache=False, max_uncovered=0.0, fidelity_samples=1000))
    r = res.report("shoulder_link", 0)  # its pieces miss ~0.01 mm of the fork: over a zero limit
    assert r.method == "hull" and r.fallback_kind == "uncovered" and "uncovered by up to" in r.fallback
    assert r.coacd_s > 0.0 and r.pieces == 1 and r.union_volume == pytest.approx(r.hull_volume)
    assert "decompose-uncovered" in [d.code for d in r.diagnostics]
    assert res.report("upper_arm_link", 0).method == "convex"  # the hull always covers


_CRASHING_WORKER = """
import os, pickle, signal, struct, sys
from setup_assist.geometry.job import process_mesh
from setup_assist.geometry.pool import send_message
out = os.fdopen(os.dup(1), "wb", buffering=0)
send_message(out, ("ready", os.getpid()))
while True:
    head = sys.stdin.buffer.read(8)
    if len(head) < 8:
        break
    job = pickle.loads(sys.stdin.buffer.read(struct.unpack("<Q", head)[0]))
    if job.forced_fallback is None:
        os.kill(os.getpid(), signal.SIGSEGV)  # what a crashing C++ library does
    send_message(out, ("done", process_mesh(job)))
"""


def test_a_crashing_worker_falls_back_to_the_hull(load_tiny, monkeypatch):
    monkeypatch.setattr(pool_mod, "WORKER_ARGS", ("-c", _CRASHING_WORKER))
    model = load_tiny({"l": (l_shape(), None)})
    r = decompose_robot(model, DecomposeOptions(use_cache=False, fidelity_samples=200)).report("l", 0)
    assert r.method == "hull" and r.fallback_kind == "coacd-error"
    assert "killed by signal 11" in r.fallback and "decompose-failed" in [d.code for d in r.diagnostics]


def test_a_worker_that_cannot_start_is_a_clear_error(load_tiny, monkeypatch):
    monkeypatch.setattr(pool_mod, "WORKER_ARGS", ("-c", "import sys; sys.exit(7)"))
    model = load_tiny({"l": (l_shape(), None)})
    with pytest.raises(DecompositionError, match=r"failed to start \(exit code 7\)"):
        decompose_robot(model, DecomposeOptions(use_cache=False))


def test_unusable_mesh_fails_with_a_clear_message(load_tiny):
    v = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float)
    model = load_tiny({"tri": ((v, np.array([[0, 1, 2]])), None)})
    with pytest.raises(DecompositionError, match=r"tri\[0\]:mesh.*only 3 distinct vertices") as ei:
        decompose_robot(model, DecomposeOptions(use_cache=False))
    assert ei.value.element == "tri[0]:mesh" and ei.value.line is not None


def test_model_without_meshes_is_refused(demo_xacro):
    from setup_assist.model import LoadOptions, load_robot

    model = load_robot(demo_xacro, LoadOptions(load_meshes=False))
    with pytest.raises(DecompositionError, match="load_meshes=True"):
        decompose_robot(model)


@pytest.mark.parametrize(
    "kw",
    [
        {"threshold": 0.0},
        {"threshold": 1.5},
        {"max_pieces": 0},
        {"max_vertices_per_piece": 3},
        {"face_cap": 10},
        {"time_budget_s": 0.0},
        {"jobs": 0},
        {"convex_tolerance": -1.0},
    ],
)
def test_invalid_options_are_refused(kw):
    with pytest.raises(ValueError):
        DecomposeOptions(**kw)


def test_default_cache_dir_follows_xdg(monkeypatch, tmp_path):
    from setup_assist.geometry.cache import default_cache_dir

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "setup_assist"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir().parts[-2:] == (".cache", "setup_assist")
