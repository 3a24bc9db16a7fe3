"""The numpy STL reader gives exactly trimesh's arrays; the scipy hull exactly trimesh's hull."""

from __future__ import annotations

import glob
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from setup_assist.geometry.hull import convex_hull
from setup_assist.model.meshes import read_stl

REPO = Path(__file__).resolve().parents[2]


def _stl_files(erd_share) -> list[str]:
    files = sorted(glob.glob(str(REPO / "robots/demo_arm/meshes/**/*.stl"), recursive=True))
    files += sorted(glob.glob(str(erd_share / "example-robot-data/robots/*/meshes/**/*.[sS][tT][lL]"), recursive=True))[
        ::8
    ]
    return files


def test_read_stl_equals_trimesh(erd_share):
    files = _stl_files(erd_share)
    assert len(files) > 40
    for f in files:
        v, faces = read_stl(Path(f).read_bytes())
        t = trimesh.load(f, file_type="stl", force="mesh", process=True)
        np.testing.assert_array_equal(v, t.vertices, err_msg=f)
        np.testing.assert_array_equal(faces, t.faces, err_msg=f)


def test_convex_hull_equals_trimesh(erd_share):
    for f in _stl_files(erd_share):
        v, _ = read_stl(Path(f).read_bytes())
        p = convex_hull(v)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = trimesh.convex.convex_hull(v, qhull_options="QbB Pp Qt")
        np.testing.assert_array_equal(p.vertices, t.vertices, err_msg=f)
        np.testing.assert_array_equal(p.faces, t.faces, err_msg=f)
        assert p.volume > 0


def test_ascii_stl():
    box = trimesh.creation.box((1, 2, 3))
    ascii_data = trimesh.exchange.stl.export_stl_ascii(box).encode()
    v, f = read_stl(ascii_data)
    assert f.shape == (12, 3) and v.shape == (8, 3)
    np.testing.assert_allclose(trimesh.Trimesh(v, f).volume, 6.0)
    with pytest.raises(ValueError):
        read_stl(b"solid x\n vertex 1 2 3\nendsolid\n")
    with pytest.raises(ValueError):
        read_stl(b"\x01" * 90)


def test_flat_points_get_a_thin_slab_containing_them():
    pts = np.c_[np.random.default_rng(0).normal(size=(50, 2)), np.zeros(50)]
    p = convex_hull(pts)
    assert len(p.vertices) == 8 and len(p.faces) == 12  # a box, not a zero-thickness hull
    size = np.ptp(pts, axis=0).max()
    thickness = p.volume / (np.ptp(p.vertices[:, 0]) * np.ptp(p.vertices[:, 1]))
    assert 0 < thickness < 1e-3 * size  # thin (2 * SLAB_RATIO of the size), yet a solid
    # every point lies inside the slab: check against each outward face plane
    tri = p.vertices[p.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (np.einsum("fj,pfj->pf", n, pts[:, None, :] - tri[None, :, 0]) <= 1e-12).all()
