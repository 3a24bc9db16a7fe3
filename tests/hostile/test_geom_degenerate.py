"""Degenerate collision geometry: a documented fallback (a thin box) or a clear error, never a signal."""

from __future__ import annotations

import numpy as np
import pytest
from hostile_helpers import run_in_children
from hostile_mutate import DEGENERATE_MESHES, cube_stl
from hypothesis import given, settings
from hypothesis import strategies as st

from setup_assist.geometry.hull import SLAB_RATIO, convex_hull, degeneracy

ROBOT = """<?xml version="1.0"?>
<robot name="r">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry></collision></link>
  <link name="l2"><collision><geometry><mesh filename="cube.stl" scale="0.1 0.1 0.1"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""

#: (mesh, scale, expected exit code, text the output must hold)
CASES = [
    ("quad.stl", "1 1 1", 0, "degenerate-collision-mesh"),
    ("tri.stl", "1 1 1", 0, "degenerate-collision-mesh"),
    ("colinear.stl", "1 1 1", 0, "degenerate-collision-mesh"),
    ("point.stl", "1 1 1", 0, "degenerate-collision-mesh"),
    ("cube.stl", "1e-9 1 1", 0, "degenerate-collision-mesh"),
    ("cube.stl", "1e-320 1 1", 0, "degenerate-collision-mesh"),
    ("cube.stl", "1e-9 1e-9 1e-9", 0, ""),
    ("cube.stl", "1e154 1e154 1e154", 1, "beyond the 100000 m limit"),
    ("cube.stl", "1e200 1e200 1e200", 1, "beyond the 100000 m limit"),
    ("cube.stl", "1 1 1e308", 1, "beyond the 100000 m limit"),
    ("nan.stl", "1 1 1", 1, "NaN or inf"),
    ("garbage.stl", "1 1 1", 1, "cannot read mesh"),
]


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    rank=st.sampled_from([0, 1, 2]),
    n=st.integers(1, 40),
    log_scale=st.floats(-300, 30),
)
def test_hull_of_a_degenerate_set_is_a_thin_box_containing_it(seed, rank, n, log_scale):
    rng = np.random.default_rng(seed)
    local = np.zeros((n, 3))
    local[:, :rank] = rng.normal(size=(n, rank))
    pts = (local @ _rotation(rng).T + rng.normal(size=3)) * 10.0**log_scale
    assert degeneracy(pts) is not None
    p = convex_hull(pts)
    assert p.vertices.shape == (8, 3) and p.faces.shape == (12, 3) and np.all(np.isfinite(p.vertices))
    tri = p.vertices[p.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    size = float(np.ptp(p.vertices, axis=0).max())
    # every point is inside (on the inner side of each outward face, up to rounding)
    side = np.einsum("fj,pfj->pf", normal, pts[:, None, :] - tri[None, :, 0])
    assert (side <= 1e-9 * np.linalg.norm(normal, axis=1) * size).all()
    assert p.volume > 0  # a solid, which every geometry library handles


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 60))
def test_proper_hulls_are_unchanged(seed, n):
    pts = np.random.default_rng(seed).normal(size=(n, 3))
    assert degeneracy(pts) is None
    from scipy.spatial import ConvexHull

    assert convex_hull(pts).volume == pytest.approx(ConvexHull(pts).volume, rel=1e-9)


def test_slab_thickness_is_a_fraction_of_the_size():
    pts = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [2, 1, 0]], dtype=float)
    p = convex_hull(pts)
    assert np.ptp(p.vertices[:, 2]) == pytest.approx(2 * SLAB_RATIO * 1.0)  # half extent 1 m → ±1e-4 m


def test_non_finite_points_are_refused():
    with pytest.raises(ValueError, match="NaN or inf"):
        convex_hull(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan]]))


def test_degenerate_meshes_never_crash_a_command(tmp_path):
    """Run in child processes, so that a segfault in coal/qhull shows as a failed case."""
    cases = []
    (tmp_path / "cube.stl").write_bytes(cube_stl())
    for name, data in DEGENERATE_MESHES.items():
        (tmp_path / name).write_bytes(data)
    for k, (mesh, scale, _, _) in enumerate(CASES):
        urdf = tmp_path / f"r{k}.urdf"
        urdf.write_text(ROBOT.format(mesh=mesh, scale=scale))
        out = tmp_path / f"out{k}"
        out.mkdir()
        for geometry in ("hull", "mesh"):
            argv = ["collisions", str(urdf), "--geometry", geometry, "--samples", "200", "-o", str(out / "r.srdf")]
            cases.append({"id": f"{k}:{geometry}", "dir": str(out), "out": str(out), "argv": argv, "timeout": 60})
        argv = ["inspect", str(urdf)]
        cases.append({"id": f"{k}:inspect", "dir": str(out), "out": str(out), "argv": argv, "timeout": 60})
    results = {r["id"]: r for r in run_in_children(cases, tmp_path, workers=1)}
    for k, (mesh, scale, rc, needle) in enumerate(CASES):
        for what in ("hull", "mesh", "inspect"):
            r = results[f"{k}:{what}"]
            assert r["rc"] == rc and not r["traceback"], (mesh, scale, what, r)
            if what != "inspect":  # collisions prints warnings to stderr; inspect to stdout
                assert needle in r["stderr"], (mesh, scale, what, r["stderr"])
