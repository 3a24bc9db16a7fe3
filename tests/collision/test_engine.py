"""The engine's prefilter tiers never change an answer: equal to a brute-force narrow phase."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.collision.backends import CONTACT_TOLERANCE, make_backend
from setup_assist.collision.engine import Engine, engine_for_links, merge_axis_tables
from setup_assist.collision.fk import SoaKinematics
from setup_assist.collision.sampling import uniform_samples
from setup_assist.collision.shapes import robot_shapes, support
from setup_assist.model import Kinematics


def _engine(model, geometry, learn):
    shapes, _ = robot_shapes(model, geometry)
    eng, _pairs = engine_for_links(model, shapes, make_backend("coal"), learn=learn)
    return eng, shapes, eng.kin


def _brute(eng, shapes, kin, q):
    """Every shape pair of every body pair through coal, poses from the AoS batch FK."""
    be = make_backend("coal")
    geoms = [be.make(s) for s in shapes]
    T = kin.forward(q)
    out = np.zeros((len(q), eng.n_pairs), bool)
    for p in range(eng.n_pairs):
        for g in eng.shape_pairs_of(np.array([p])).tolist():
            a, b = int(eng._spa[g]), int(eng._spb[g])
            Ta = T[:, eng.shape_body[a]] @ shapes[a].origin
            Tb = T[:, eng.shape_body[b]] @ shapes[b].origin
            for i in range(len(q)):
                if out[i, p]:
                    continue
                rel = np.linalg.inv(Ta[i]) @ Tb[i]
                out[i, p] = be.collide_rel(
                    geoms[a], geoms[b], rel[:3, :3].copy(), rel[:3, 3].copy(), CONTACT_TOLERANCE
                )[0]
    return out


@pytest.mark.parametrize("name, geometry", [("demo", "hull"), ("demo", "mesh"), ("panda", "hull"), ("a1", "hull")])
def test_tiers_equal_brute_force(name, geometry, demo_model, erd_model):
    model = demo_model if name == "demo" else erd_model(name)
    eng, shapes, kin = _engine(model, geometry, learn=True)
    rng = np.random.default_rng(4)
    eng.evaluate(uniform_samples(model.bounds, 1500, rng))  # warm the axis cache
    assert eng._axes, "the axis tier is exercised"
    q = uniform_samples(model.bounds, 250, rng)
    before = eng.tier_counts.copy()
    hits, _ = eng.evaluate(q)
    assert (hits == _brute(eng, shapes, kin, q)).all()
    assert hits.any()
    any_hits, _ = eng.evaluate(q, any_only=True)
    assert (any_hits == hits.any(axis=1)).all()
    c = eng.tier_counts - before
    assert c[3] < c[1] < c[0]  # the prefilter did clear most cells


def test_soa_fk_equals_batch_fk(erd_model):
    for name in ("panda", "talos"):
        m = erd_model(name)
        kin = Kinematics.from_model(m)
        q = uniform_samples(m.bounds, 50, np.random.default_rng(0))
        T = kin.forward(q)
        R, t = SoaKinematics.from_model(m, kin).forward(q)
        assert np.abs(R.transpose(3, 2, 0, 1) - T[:, :, :3, :3]).max() < 1e-12
        assert np.abs(t.transpose(2, 1, 0) - T[:, :, :3, 3]).max() < 1e-12


def test_support_functions_bound_every_point(demo_model):
    shapes, _ = robot_shapes(demo_model, "hull")
    d = np.random.default_rng(1).normal(size=(64, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    kinds = set()
    for s in shapes:
        h = support(s, d)
        pts = s.support if s.kind in ("convex", "box") else None
        if pts is not None:
            assert np.allclose(h, (d @ pts.T).max(axis=1))
        assert np.all(h <= s.sphere_radius + np.linalg.norm(s.sphere_center) + 1e-12)
        kinds.add(s.kind)
    assert {"box", "cylinder", "sphere", "convex"} <= kinds


def test_axis_table_keeps_first_entries():
    K = np.zeros((3, 12))
    U = np.eye(3)
    t = merge_axis_tables({}, {5: (K, U)}, cap=4)
    t = merge_axis_tables(t, {5: (K + 1, U * 2)}, cap=4)
    assert len(t[5][0]) == 4 and (t[5][1][:3] == U).all() and (t[5][1][3] == U[0] * 2).all()


def _random_robot(tmp_path, seed: int):
    """A chain of 4 links with random primitives and offsets, random axes, one prismatic joint."""
    rng = np.random.default_rng(seed)
    kinds = ["box", "cylinder", "sphere", "mesh"]
    links, joints = [], []
    mesh = tmp_path / f"blob{seed}.stl"
    import trimesh

    trimesh.creation.icosphere(1, 0.05).apply_scale(rng.uniform(0.5, 1.5, 3)).export(mesh)
    for i in range(4):
        k = kinds[rng.integers(len(kinds))]
        xyz = " ".join(f"{v:.4f}" for v in rng.uniform(-0.05, 0.05, 3))
        rpy = " ".join(f"{v:.4f}" for v in rng.uniform(-1, 1, 3))
        if k == "box":
            g = '<box size="{:.3f} {:.3f} {:.3f}"/>'.format(*rng.uniform(0.02, 0.15, 3))
        elif k == "cylinder":
            g = '<cylinder radius="{:.3f}" length="{:.3f}"/>'.format(*rng.uniform(0.01, 0.1, 2))
        elif k == "sphere":
            g = f'<sphere radius="{rng.uniform(0.01, 0.08):.3f}"/>'
        else:
            g = f'<mesh filename="{mesh}"/>'
        links.append(
            f'<link name="l{i}"><collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{g}</geometry></collision></link>'
        )
        if i:
            ax = rng.normal(size=3)
            ax /= np.linalg.norm(ax)
            kind = "prismatic" if i == 2 else "revolute"
            lim = (
                '<limit lower="-0.1" upper="0.1" effort="1" velocity="1"/>'
                if kind == "prismatic"
                else '<limit lower="-3" upper="3" effort="1" velocity="1"/>'
            )
            off = " ".join(f"{v:.4f}" for v in rng.uniform(-0.08, 0.08, 3))
            joints.append(
                f'<joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
                f'<origin xyz="{off}"/><axis xyz="{ax[0]:.4f} {ax[1]:.4f} {ax[2]:.4f}"/>{lim}</joint>'
            )
    p = tmp_path / f"rand{seed}.urdf"
    p.write_text('<robot name="rand">' + "".join(links + joints) + "</robot>")
    from setup_assist.model import load_robot

    return load_robot(p)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("geometry", ["hull", "mesh"])
def test_tiers_equal_brute_force_on_random_robots(tmp_path, seed, geometry):
    model = _random_robot(tmp_path, seed)
    eng, shapes, kin = _engine(model, geometry, learn=True)
    rng = np.random.default_rng(seed)
    eng.evaluate(uniform_samples(model.bounds, 400, rng))
    q = uniform_samples(model.bounds, 150, rng)
    hits, _ = eng.evaluate(q)
    assert (hits == _brute(eng, shapes, kin, q)).all()


# ---------------------------------------------------------------------------------------------
# executors: the result never depends on what runs the chunks


def _report(cm) -> str:
    import json

    d = cm.to_json()
    d.pop("elapsed_s")
    return json.dumps(d, sort_keys=True)


def test_chunks_fold_the_same_whatever_the_grouping(erd_model):
    """Seeded chunks evaluated one by one or grouped into tasks of any size fold to the same tally."""
    from setup_assist.collision.sampling import PHASE_MAIN, RoundData, SamplingContext, run_chunks

    model = erd_model("ur5")
    eng, _, _ = _engine(model, "hull", learn=False)
    ctx = SamplingContext(eng, model.bounds, 3)
    rnd = RoundData(PHASE_MAIN, np.arange(eng.n_pairs), {}, 0, True)
    chunks = [(c, 300, 0, 300) for c in range(7)]
    whole = run_chunks(ctx, rnd, tuple(chunks))
    for groups in ([chunks[:1], chunks[1:]], [chunks[:3], chunks[3:5], chunks[5:]], [[c] for c in chunks]):
        acc = None
        for g in groups:
            t = run_chunks(ctx, rnd, tuple(g))
            acc = t if acc is None else acc.fold(t, Engine.AXES_PER_PAIR)
        assert acc.samples == whole.samples == 2100
        np.testing.assert_array_equal(acc.collisions, whole.collisions)
        np.testing.assert_array_equal(acc.hit, whole.hit)
        np.testing.assert_array_equal(acc.rows, whole.rows)
        np.testing.assert_array_equal(acc.min_bound, whole.min_bound)
        assert acc.axes.keys() == whole.axes.keys()
        for g in whole.axes:
            np.testing.assert_array_equal(acc.axes[g][0], whole.axes[g][0])
    assert whole.collisions.sum() > 0 and len(whole.hit) > 0  # the ur5 does hit itself: the fold is exercised


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_jobs_do_not_change_the_matrix(erd_model, robot):
    """--jobs 1, 2 and 3 give the identical report (chunking depends on the sample count only)."""
    from setup_assist.collision import CollisionOptions, compute_collision_matrix

    model = erd_model(robot)
    reports = {
        j: _report(compute_collision_matrix(model, CollisionOptions(samples=5500, seed=4, jobs=j))) for j in (1, 2, 3)
    }
    assert reports[1] == reports[2] == reports[3]


def test_engine_pickles_as_its_inputs(erd_model):
    """What Dask ships to a worker: the engine rebuilt from shapes and kinematics answers alike."""
    import pickle

    model = erd_model("panda")
    eng, _, _ = _engine(model, "hull", learn=False)
    q = uniform_samples(model.bounds, 300, np.random.default_rng(0))
    copy = pickle.loads(pickle.dumps(eng))
    a, ga = eng.evaluate(q, want_bounds=True)
    b, gb = copy.evaluate(q, want_bounds=True)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ga, gb)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_dask_matrix_is_byte_identical_to_local(erd_model, dask_client, robot):
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.executors import DaskExecutor

    model = erd_model(robot)
    local = compute_collision_matrix(model, CollisionOptions(samples=12_000, seed=2, jobs=2))
    dask = compute_collision_matrix(model, CollisionOptions(samples=12_000, seed=2, executor=DaskExecutor(dask_client)))
    assert _report(dask) == _report(local)
    assert local.counts()["Never"] > 0


@pytest.mark.slow
def test_dask_worker_killed_mid_run_gives_the_identical_matrix(erd_model, dask_client):
    """SIGKILL one worker process while rounds are in flight: Dask re-runs its tasks, same result."""
    import os
    import signal

    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.executors import DaskExecutor

    model = erd_model("panda")
    opts = dict(samples=60_000, seed=5)
    local = compute_collision_matrix(model, CollisionOptions(jobs=1, **opts))
    pids = dask_client.run(os.getpid)
    victim = sorted(pids.values())[0]
    seen: list[int] = []
    killed: list[int] = []

    def progress(done: int, total: int) -> None:
        seen.append(done)
        if not killed and done >= 20_000:  # mid-run: a round of 16 chunks (16 tasks) is in flight
            os.kill(victim, signal.SIGKILL)
            killed.append(done)

    dask = compute_collision_matrix(
        model, CollisionOptions(executor=DaskExecutor(dask_client), **opts), on_progress=progress
    )
    assert killed and killed[0] < opts["samples"]  # the kill happened before the end
    assert max(seen) >= opts["samples"]
    assert _report(dask) == _report(local)
    dask_client.wait_for_workers(2, timeout=60)  # the nanny restarted it: the cluster is whole again
    assert victim not in dask_client.run(os.getpid).values()


@pytest.mark.slow
def test_cli_collisions_on_dask_writes_the_same_files(erd, dask_client, tmp_path):
    """``collisions --executor dask --scheduler ADDRESS``: SRDF and JSON byte-identical to local."""
    import json

    from setup_assist.cli import main

    r = erd("ur5")
    base = ["collisions", str(r.urdf), "--package-path", str(r.share), "--samples", "6000", "--seed", "3", "-q"]
    assert main([*base, "-o", str(tmp_path / "l.srdf"), "--json", str(tmp_path / "l.json"), "--jobs", "2"]) == 0
    addr = dask_client.scheduler.address
    args = [
        "--executor",
        "dask",
        "--scheduler",
        addr,
        "-o",
        str(tmp_path / "d.srdf"),
        "--json",
        str(tmp_path / "d.json"),
    ]
    assert main([*base, *args]) == 0
    assert (tmp_path / "l.srdf").read_bytes() == (tmp_path / "d.srdf").read_bytes()

    def report(p):
        d = json.loads(p.read_text())
        d.pop("elapsed_s")
        return d

    assert report(tmp_path / "l.json") == report(tmp_path / "d.json")


def test_unreachable_scheduler_is_a_usage_error():
    pytest.importorskip("distributed")
    from setup_assist.errors import UsageError
    from setup_assist.executors import DaskExecutor

    with pytest.raises(UsageError, match="cannot reach the Dask scheduler"):
        DaskExecutor("tcp://127.0.0.1:9", timeout=1).client()


def _shape_pairs_by_loops(shape_body, pairs):
    """The shape-pair table as the obvious loops build it (the reference)."""
    by_body: dict[int, list[int]] = {}
    for i, b in enumerate(shape_body.tolist()):
        by_body.setdefault(b, []).append(i)
    sa, sb, owner, start = [], [], [], [0]
    for p, (i, j) in enumerate(pairs.tolist()):
        for x in by_body.get(i, []):
            for y in by_body.get(j, []):
                sa.append(x)
                sb.append(y)
                owner.append(p)
        start.append(len(sa))
    return sa, sb, owner, start


@pytest.mark.parametrize("seed", range(6))
def test_shape_pair_table_equals_the_loops(seed):
    from setup_assist.collision.engine import _shape_pair_table

    rng = np.random.default_rng(seed)
    n_bodies = int(rng.integers(1, 12))
    shape_body = rng.integers(0, n_bodies, int(rng.integers(0, 30)))  # some bodies without shapes
    pairs = rng.integers(0, n_bodies + 2, (int(rng.integers(0, 40)), 2))  # and pairs naming none
    got = _shape_pair_table(shape_body, pairs)
    for g, w in zip(got, _shape_pairs_by_loops(shape_body, pairs)):
        assert g.dtype == np.int64 and g.tolist() == w


def test_merge_axes_equals_setting_the_merged_table(erd_model):
    """The incremental merge gives the cache (entries, their order, precomputed bounds) that
    ``set_axes`` of the merged table gives."""
    model = erd_model("panda")
    eng, _, _ = _engine(model, "hull", learn=True)
    ref, _, _ = _engine(model, "hull", learn=False)
    rng = np.random.default_rng(8)
    for _ in range(4):
        q = uniform_samples(model.bounds, 150, rng)
        before = ref.axes()
        eng.evaluate(q)
        ref.set_axes(merge_axis_tables(before, eng.last_new_axes, Engine.AXES_PER_PAIR))
        assert list(eng._axes) == list(ref._axes)
        for g, e in eng._axes.items():
            for x, y in zip(e, ref._axes[g]):
                assert np.array_equal(x, y)
    assert len(eng._axes) > 0
