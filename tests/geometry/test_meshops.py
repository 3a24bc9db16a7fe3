"""Mesh analysis, STL round trip and canonical pieces (no CoACD, fast)."""

from __future__ import annotations

import numpy as np
import pytest
from geom_helpers import TWO_BOXES_VOLUME, box, flat_square, l_shape, two_overlapping_boxes, u_shape

from setup_assist.geometry.export import read_stl_piece, stl_bytes
from setup_assist.geometry.fidelity import measure_fidelity, union_mesh
from setup_assist.geometry.hull import convex_hull
from setup_assist.geometry.meshops import (
    UnusableMeshError,
    analyze_mesh,
    canonical_piece,
    check_usable,
    index_triangles,
    sample_surface,
    simplify_to_cap,
)


def test_concave_shapes_have_the_expected_concavity():
    a = analyze_mesh(*l_shape())
    assert a.watertight and not a.inside_out and not a.flat
    # L of two 0.1 x 0.03 x 0.03 bars: volume 2 * 0.1*0.03*0.03 - 0.03^3
    assert a.volume == pytest.approx(2 * 0.1 * 0.03 * 0.03 - 0.03**3, rel=1e-6)
    assert a.concavity > 1.4
    assert not a.is_convex(0.02)
    u = analyze_mesh(*u_shape())
    assert u.concavity > 1.4 and not u.is_convex(0.02)


def test_overlapping_shells_count_their_union_volume_once():
    a = analyze_mesh(*two_overlapping_boxes())
    assert a.watertight and len(a.parts) == 2
    assert a.volume == pytest.approx(TWO_BOXES_VOLUME, rel=1e-5)  # not the sum of both boxes
    assert not a.is_convex(0.02) and a.convex_parts(0.02)
    assert a.concavity == pytest.approx(a.hull_volume / TWO_BOXES_VOLUME, rel=1e-5)


def test_box_is_convex():
    a = analyze_mesh(*box())
    assert a.concavity == pytest.approx(1.0, abs=1e-9)
    assert a.is_convex(0.0)


def test_inside_out_mesh_is_detected_and_flipped():
    v, f = l_shape()
    a = analyze_mesh(v, f[:, ::-1])
    assert a.inside_out
    assert a.volume == pytest.approx(analyze_mesh(v, f).volume)


def test_flat_mesh_is_flat_and_convex():
    a = analyze_mesh(*flat_square())
    assert a.flat and a.is_convex(0.0)
    assert 0.0 < a.hull_volume < 1e-6  # the thin slab box that stands in for a flat hull


def test_a_small_hole_is_closed():
    v, f = u_shape()
    a = analyze_mesh(v, f[1:])  # one triangle missing
    assert a.watertight and a.filled_faces == 1
    assert a.volume == pytest.approx(analyze_mesh(v, f).volume, rel=1e-9)


def test_open_mesh_uses_the_surface_depth_test():
    v, f = u_shape()
    back = np.all(np.abs(v[f][:, :, 1]) < 1e-9, axis=1)
    a = analyze_mesh(v, f[~back])  # the whole y = 0 side removed: a U-shaped opening
    assert not a.watertight and a.filled_faces == 0 and a.volume is None and a.concavity is None
    # every vertex of an extruded U lies on its hull; the inner faces do not
    assert a.max_depth > 0.1
    assert not a.is_convex(0.02)
    vb, fb = box()
    tb = vb[fb]
    top = np.all(np.abs(tb[:, :, 2] - tb[:, :, 2].max()) < 1e-9, axis=1)
    side = np.all(np.abs(tb[:, :, 0] - tb[:, :, 0].max()) < 1e-9, axis=1)
    b = analyze_mesh(vb, fb[~(top | side)])  # a box open on two sides is still convex
    assert not b.watertight and b.max_depth == pytest.approx(0.0, abs=1e-9) and b.is_convex(0.02)


@pytest.mark.parametrize(
    "points, why",
    [
        (np.zeros((3, 3)), "distinct"),
        (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]]), "line"),
    ],
)
def test_unusable_meshes_are_refused(points, why):
    with pytest.raises(UnusableMeshError, match=why):
        check_usable(points)


def test_simplify_to_cap_reduces_faces():
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=4, radius=0.1)  # 5120 faces
    v, f = simplify_to_cap(np.asarray(s.vertices), np.asarray(s.faces), 500)
    assert len(f) <= 550 and len(f) > 100
    v2, f2 = simplify_to_cap(np.asarray(s.vertices), np.asarray(s.faces), 10000)
    assert len(f2) == len(s.faces)


def test_simplify_to_cap_accepts_read_only_model_arrays():
    import trimesh

    from setup_assist.model.types import frozen_array

    s = trimesh.creation.icosphere(subdivisions=4, radius=0.1)
    for faces in (frozen_array(s.faces, np.int64), frozen_array(s.faces, np.int32)):
        v, f = simplify_to_cap(frozen_array(s.vertices), faces, 500)
        assert 100 < len(f) <= 550


def test_canonical_piece_survives_stl_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    p = canonical_piece(convex_hull(rng.normal(size=(200, 3)) * 0.1))
    path = tmp_path / "p.stl"
    path.write_bytes(stl_bytes(p))
    q = read_stl_piece(path)
    assert np.array_equal(p.vertices, q.vertices) and np.array_equal(p.faces, q.faces)
    assert p.volume > 0  # outward faces
    import trimesh

    t = trimesh.load(path, process=True)  # other readers see the same closed convex solid
    assert t.is_watertight and t.volume == pytest.approx(p.volume, rel=1e-6)


def test_index_triangles_numbers_by_first_appearance():
    tris = np.array([[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 0, 1], [0, 1, 0], [2, 2, 2]]], dtype=float)
    v, f = index_triangles(tris)
    assert f.tolist() == [[0, 1, 2], [2, 1, 3]]
    assert v[3].tolist() == [2, 2, 2]


def test_union_volume_counts_overlap_once():
    a = convex_hull(np.array([[x, y, z] for x in (0, 2) for y in (0, 1) for z in (0, 1)], dtype=float))
    b = convex_hull(np.array([[x, y, z] for x in (1, 3) for y in (0, 1) for z in (0, 1)], dtype=float))
    _, _, vol = union_mesh([a, b])
    assert a.volume + b.volume == pytest.approx(4.0)
    assert vol == pytest.approx(3.0, rel=1e-9)


def test_fidelity_of_the_hull_of_an_l():
    v, f = l_shape()
    a = analyze_mesh(v, f)
    hull = canonical_piece(a.hull)
    fid = measure_fidelity(a.vertices, a.faces, a.volume, hull, [hull], samples=500, rng=np.random.default_rng(0))
    assert fid.union_volume == pytest.approx(fid.hull_volume)
    # the hull's diagonal face is far from the L's inner corner (0.03, 0.03): about 0.035 m away
    assert 0.01 < fid.hull_outward_max < 0.06
    assert fid.outward_max == fid.hull_outward_max and fid.uncovered_max == 0.0


def test_sampling_is_seeded():
    v, f = l_shape()
    a = sample_surface(v, f, 100, np.random.default_rng(5))
    b = sample_surface(v, f, 100, np.random.default_rng(5))
    assert np.array_equal(a, b)
