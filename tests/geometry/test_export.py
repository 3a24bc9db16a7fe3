"""Decomposition directory: collision URDF round trip (model layer and yourdfpy), manifest, load back."""

from __future__ import annotations

import json

import numpy as np
import pytest
from geom_helpers import box, l_shape

from setup_assist.geometry import (
    DecomposeOptions,
    DecompositionError,
    decompose_robot,
    load_decomposition,
    mesh_elements,
    write_decomposition,
)
from setup_assist.model import LoadOptions, load_robot


def _transform(T, v):
    return v @ T[:3, :3].T + T[:3, 3]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """(model, result, out dir, urdf path) for the demo arm."""
    from pathlib import Path

    xacro = Path(__file__).resolve().parents[2] / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"
    model = load_robot(xacro)
    tmp = tmp_path_factory.mktemp("demo")
    res = decompose_robot(model, DecomposeOptions(cache_dir=tmp / "cache"))
    out = tmp / "out"
    urdf = write_decomposition(res, model, out)
    return model, res, out, urdf


def test_layout_and_relative_paths(demo):
    model, res, out, urdf = demo
    assert urdf == out / "demo_arm_collision.urdf" and urdf.is_file()
    for (link, idx), pieces in res.pieces.items():
        for k in range(len(pieces)):
            assert list((out / "meshes" / link).glob(f"*_c{idx}_p{k}.stl")), (link, idx, k)
    text = urdf.read_text()
    assert str(out) not in text  # piece paths are relative
    assert 'filename="meshes/shoulder_link/shoulder_fork_c0_p0.stl"' in text
    m = json.loads((out / "decomposition.json").read_text())
    assert m["robot"] == "demo_arm" and m["urdf"] == urdf.name
    assert {(e["link"], e["index"]) for e in m["elements"]} == set(res.pieces)


def test_collision_urdf_loads_back_with_the_model_layer(demo):
    model, res, out, urdf = demo
    pkg = str(model.source_path).rsplit("/urdf/", 1)[0]
    back = load_robot(urdf, LoadOptions(package_paths=(pkg,)))
    assert back.link_names == model.link_names and [j.name for j in back.joints] == [j.name for j in model.joints]
    for link in model.links:
        orig = link.collisions
        new = back.link(link.name).collisions
        expect = sum(len(res.pieces[(link.name, c.index)]) if c.kind == "mesh" else 1 for c in orig)
        assert len(new) == expect, link.name
        k = 0
        for c in orig:
            if c.kind != "mesh":  # primitives untouched
                assert new[k].kind == c.kind and new[k].size == c.size and np.allclose(new[k].origin, c.origin)
                k += 1
                continue
            for p in res.pieces[(link.name, c.index)]:
                e = new[k]
                assert e.kind == "mesh" and e.scale == (1.0, 1.0, 1.0) and np.allclose(e.origin, c.origin)
                # the STL the URDF names holds exactly the piece (float32-exact)
                assert np.allclose(np.unique(e.mesh.vertices, axis=0), np.unique(p.vertices, axis=0), atol=0)
                k += 1
    # visuals untouched: the same visual mesh files resolve (the relative one is re-based)
    vis = lambda m: sorted((r.link, r.path) for r in m.resolved_meshes if r.kind == "visual")  # noqa: E731
    assert vis(back) == vis(model)
    assert [d for d in back.diagnostics if d.severity != "info" and d.code != "link-visual-only"] == []


def test_collision_urdf_loads_with_yourdfpy(demo):
    import yourdfpy

    model, res, out, urdf = demo
    u = yourdfpy.URDF.load(str(urdf), load_meshes=False, build_collision_scene_graph=True, load_collision_meshes=True)
    assert sum(len(ln.collisions) for ln in u.robot.links) == sum(
        len(res.pieces[(c.link, c.index)]) if c.kind == "mesh" else 1 for ln in model.links for c in ln.collisions
    )
    # yourdfpy concatenates each link's collision geometry: compare the shoulder's with our pieces
    scene = u.collision_scene
    node = next(
        n for n in scene.graph.nodes_geometry if scene.graph[n][1] is not None and "shoulder_fork" in scene.graph[n][1]
    )
    T, gname = scene.graph[node]
    geom = scene.geometry[gname]
    pieces = res.pieces[("shoulder_link", 0)]
    assert len(geom.vertices) == sum(len(p.vertices) for p in pieces)
    ours = np.concatenate([p.vertices for p in pieces])
    T_link = scene.graph["shoulder_link"][0]
    got = _transform(np.linalg.inv(T_link) @ T, np.asarray(geom.vertices))
    assert np.allclose(got.min(0), ours.min(0), atol=1e-6) and np.allclose(got.max(0), ours.max(0), atol=1e-6)


def test_load_decomposition_gives_back_the_same_pieces(demo):
    model, res, out, _ = demo
    back = load_decomposition(out, model)
    assert back.pieces.keys() == res.pieces.keys()
    for k, ps in res.pieces.items():
        for p, q in zip(ps, back.pieces[k], strict=True):
            assert np.array_equal(p.vertices, q.vertices) and np.array_equal(p.faces, q.faces)
    assert [r.to_dict(timing=False) for r in back.reports] == [r.to_dict(timing=False) for r in res.reports]
    assert all(r.cache_hit for r in back.reports) and back.source == str(out)
    assert back.options.result_fields() == res.options.result_fields()


def test_directory_output_is_deterministic(demo, tmp_path):
    model, res, out, _ = demo
    again = decompose_robot(model, DecomposeOptions(use_cache=False, jobs=1))
    write_decomposition(again, model, tmp_path / "o2")
    for f in sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file()):
        assert (tmp_path / "o2" / f).read_bytes() == (out / f).read_bytes(), f


def test_stale_and_tampered_directories_are_refused(tmp_path, load_tiny):
    model = load_tiny({"a": (l_shape(), None), "b": (box(), None)})
    res = decompose_robot(model, DecomposeOptions(cache_dir=tmp_path / "c"))
    out = tmp_path / "out"
    write_decomposition(res, model, out)
    assert load_decomposition(out, model).n_pieces == res.n_pieces

    other = load_tiny({"a": (l_shape(), "1 1 2"), "b": (box(), None)})  # a's scale changed
    with pytest.raises(DecompositionError, match=r"a\[0\]:mesh: the decomposition is stale"):
        load_decomposition(out, other)
    renamed = load_tiny({"a": (l_shape(), None), "b": (box(), None)}, name="other")
    with pytest.raises(DecompositionError, match="robot 'tiny', not 'other'"):
        load_decomposition(out, renamed)
    missing = load_tiny({"a": (l_shape(), None), "b": (box(), None), "c": (box(), None)})
    with pytest.raises(DecompositionError, match=r"c\[0\]:mesh is not in the decomposition"):
        load_decomposition(out, missing)

    piece = next((out / "meshes" / "b").glob("*.stl"))
    piece.write_bytes(piece.read_bytes()[:-4] + b"\0\0\0\0")
    with pytest.raises(DecompositionError, match="was modified"):
        load_decomposition(out, model)
    piece.unlink()
    with pytest.raises(DecompositionError, match="is missing"):
        load_decomposition(out, model)
    with pytest.raises(DecompositionError, match="no decomposition.json"):
        load_decomposition(tmp_path / "nowhere", model)


def test_rewriting_a_directory_removes_only_stale_piece_files(tmp_path, load_tiny):
    model = load_tiny({"a": (l_shape(), None)})
    out = tmp_path / "out"
    fine = decompose_robot(model, DecomposeOptions(use_cache=False))
    write_decomposition(fine, model, out)
    keep = out / "meshes" / "a" / "notes.txt"
    keep.write_text("mine")
    coarse = decompose_robot(model, DecomposeOptions(use_cache=False, max_pieces=1))
    write_decomposition(coarse, model, out)
    assert sorted(p.name for p in (out / "meshes" / "a").glob("*.stl")) == ["a_c0_p0.stl"]
    assert keep.read_text() == "mine"
    assert load_decomposition(out, model).n_pieces == 1


@pytest.mark.erd
def test_real_robot_round_trip(erd, erd_model, tmp_path):
    """panda (example-robot-data): package:// meshes, all convex; the collision URDF loads everywhere."""
    import yourdfpy

    r = erd("panda")
    model = erd_model("panda")
    res = decompose_robot(model, DecomposeOptions(cache_dir=tmp_path / "c", fidelity_samples=300))
    assert {x.method for x in res.reports} == {"convex"} and len(res.reports) == len(mesh_elements(model)) > 5
    urdf = write_decomposition(res, model, tmp_path / "out")
    back = load_robot(urdf, LoadOptions(package_paths=r.package_paths))
    assert back.collision_links == model.collision_links
    assert sorted(m.path for m in back.resolved_meshes if m.kind == "visual") == sorted(
        m.path for m in model.resolved_meshes if m.kind == "visual"
    )
    assert load_decomposition(tmp_path / "out", model).n_pieces == res.n_pieces
    u = yourdfpy.URDF.load(str(urdf), load_meshes=False, build_collision_scene_graph=True, load_collision_meshes=True)
    assert len(u.collision_scene.geometry) == len(model.collision_links)
