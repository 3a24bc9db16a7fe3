"""Long chains: the collision matrix evaluates a chunk of samples in slices, so its memory is
O(pairs), not O(pairs x samples per chunk), and the results are byte-identical to an unsliced
run; a robot that cannot fit is refused up front, with the figures."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hostile_helpers import chain_urdf
from hostile_write_helpers import assert_no_traceback, env

from setup_assist.cli import main
from setup_assist.collision import budget
from setup_assist.collision.backends import make_backend
from setup_assist.collision.engine import Engine, engine_for_links
from setup_assist.collision.sampling import uniform_samples
from setup_assist.collision.shapes import CollisionSetupError, robot_shapes


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k != "elapsed_s"}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


def _collisions(tmp_path, capsys, urdf, tag, *extra):
    srdf, js = tmp_path / f"{tag}.srdf", tmp_path / f"{tag}.json"
    argv = ["collisions", str(urdf), "--samples", "1200", "--jobs", "1", "-q", "-o", str(srdf), "--json", str(js)]
    rc = main(argv + list(extra))
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 0, err
    return srdf.read_bytes(), _strip(json.loads(js.read_text()))


@pytest.mark.parametrize("robot, extra", [("chain", ("--no-falsify",)), ("panda", ("--no-falsify",)), ("z1", ())])
def test_sliced_collision_matrix_is_byte_identical(tmp_path, capsys, monkeypatch, erd, robot, extra):
    if robot == "chain":
        urdf = tmp_path / "chain.urdf"
        urdf.write_text(chain_urdf(40, 3.0))
        pp = ()
    else:
        r = erd(robot)
        urdf, pp = r.urdf, tuple(x for p in r.package_paths for x in ("--package-path", p))
    whole_srdf, whole_json = _collisions(tmp_path, capsys, urdf, "whole", *extra, *pp)
    # tiny slices: one or a few samples per slice (pairs sliced too), a handful of cells per block
    monkeypatch.setattr(Engine, "SLICE_CELLS", 37)
    monkeypatch.setattr(Engine, "BLOCK_CELLS", 5)
    sliced_srdf, sliced_json = _collisions(tmp_path, capsys, urdf, "sliced", *extra, *pp)
    assert sliced_srdf == whole_srdf
    assert sliced_json == whole_json
    assert any(p["reason"] == "Never" for p in whole_json["pairs"])
    assert any(p["reason"] is None for p in whole_json["pairs"])  # some pairs stay enabled: real work


def _engine(model, learn=False):
    return engine_for_links(model, robot_shapes(model, "hull")[0], make_backend("coal"), learn=learn)[0]


def _run(model, q, active, slice_cells, block_cells, learn):
    eng = _engine(model, learn)
    eng.collect_axes = True
    if slice_cells:
        eng.SLICE_CELLS, eng.BLOCK_CELLS = slice_cells, block_cells
    out = []
    for _rep in range(2):  # the second call uses the axes the first one learnt (learn=True)
        hits, bounds = eng.evaluate(q, active, want_bounds=True)
        anyh, _ = eng.evaluate(q, any_only=True)
        st = eng.chunk_stats(q, active)
        axes = {g: (k.tolist(), u.tolist()) for g, (k, u) in st.axes.items()}
        out.append((hits.tolist(), bounds.tolist(), anyh.tolist(), st.collisions.tolist(), st.first.tolist(),
                    st.min_bound.tolist(), list(axes.items())))  # fmt: skip
    out.append(
        (
            eng.tier_counts.tolist(),
            eng.axis_counts.tolist(),
            sorted((g, k.tolist()) for g, (k, _) in eng.axes().items()),
        )
    )
    return out


@pytest.mark.parametrize(
    "name, slice_cells, block_cells",
    [("panda", 1, 1), ("panda", 7, 3), ("panda", 500, 64), ("talos", 97, 11), ("talos", 5000, 300)],
)
def test_engine_slices_equal_one_whole_batch(erd_model, name, slice_cells, block_cells):
    """Same hits, bounds, first hits, new axes (and their order) and tier counts for any slicing
    (one sample per slice and pairs sliced too, up to many samples per slice), with the cache
    learnt online (checkers) or fixed (the matrix)."""
    model = erd_model(name)
    q = uniform_samples(model.bounds, 60 if name == "talos" else 120, np.random.default_rng(3))
    n = _engine(model).n_pairs
    active = np.arange(0, n, 2)
    for learn in (False, True):
        assert _run(model, q, active, slice_cells, block_cells, learn) == _run(model, q, active, 0, 0, learn)


_PEAK = textwrap.dedent(
    """
    import json, sys
    from setup_assist.collision.engine import Engine, engine_for_links
    from setup_assist.collision.matrix import CollisionOptions, compute_collision_matrix
    from setup_assist.model import load_robot
    def hwm():  # this process's peak RSS [kB]; ru_maxrss would count the forking parent
        return int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM:")).split()[1])
    if sys.argv[2] == "unsliced":
        Engine.SLICE_CELLS = Engine.BLOCK_CELLS = 1 << 62
    m = load_robot(sys.argv[1])
    cm = compute_collision_matrix(m, CollisionOptions(samples=1000, jobs=1, falsify=False))
    print(json.dumps({"pairs": len(cm.pairs), "peak_kb": hwm()}))
    """
)


def _peak_mb(urdf, mode):
    p = subprocess.run(
        [sys.executable, "-c", _PEAK, str(urdf), mode], capture_output=True, text=True, env=env(), timeout=600
    )
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.splitlines()[-1])["peak_kb"] / 1024


def test_a_300_link_chain_runs_in_bounded_memory(tmp_path):
    """45,150 pairs on chunks of 1,000 samples: the unsliced evaluation held every (pair, sample)
    cell of a chunk at once (about 1 GB here); sliced, the peak stays within a few hundred MB."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(300, 3.0))
    sliced = _peak_mb(urdf, "sliced")
    unsliced = _peak_mb(urdf, "unsliced")
    assert sliced < 450, sliced
    assert unsliced > 1.8 * sliced, (sliced, unsliced)  # the test measures what slicing saves


def test_estimate_follows_pairs_not_pairs_times_chunk():
    small, big = budget.estimate_bytes(100_000, 1000, 1, n_dof=500), budget.estimate_bytes(100_000, 100, 1, n_dof=500)
    assert small == big  # samples per chunk no longer multiply the pairs
    two = budget.estimate_bytes(200_000, 1000, 1, n_dof=500) - budget.BASE_BYTES
    one = budget.estimate_bytes(100_000, 1000, 1, n_dof=500) - budget.BASE_BYTES
    assert 1.8 < two / one < 2.2
    assert budget.estimate_bytes(125_250, 1000, 1, n_dof=500) < 1 << 30  # a 500-link chain: under 1 GiB


def test_a_robot_that_cannot_fit_is_refused_with_the_figures():
    with pytest.raises(CollisionSetupError) as e:
        budget.check_pair_budget(2_001_000, 1000, 2, n_dof=2000, available=4 << 30)
    msg = str(e.value)
    assert "2,001,000 link pairs" in msg and "GiB" in msg and "4.0 GiB is available" in msg and "--jobs 1" in msg
    budget.check_pair_budget(125_250, 1000, 1, n_dof=500, available=4 << 30)  # a 500-link chain fits


def test_collisions_on_a_chain_too_big_for_the_memory_limit_exits_1_up_front(tmp_path):
    """Under a 1.5 GB address-space limit a 2,000-link chain is refused before sampling."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(2000, 3.0))
    limit = 3 << 29

    def lim():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    p = subprocess.run(
        [sys.executable, "-m", "setup_assist", "collisions", str(urdf), "--jobs", "1", "-q", "-o", str(tmp_path / "o.srdf")],
        capture_output=True, text=True, env=env(OPENBLAS_NUM_THREADS="1"), timeout=600, preexec_fn=lim,
    )  # fmt: skip
    assert_no_traceback(p.stderr)
    assert p.returncode == 1, p.stderr
    assert "link pairs would need about" in p.stderr and "refusing before memory runs out" in p.stderr
    assert not (tmp_path / "o.srdf").exists()
