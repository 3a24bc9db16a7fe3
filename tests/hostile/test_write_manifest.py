"""Manifests are untrusted: a ``.setup_assist_manifest.json`` or ``decomposition.json`` that
lists paths outside its directory (``../``, absolute, through a symlink) or has wrong types
never makes a run write or delete anything outside, and never crashes it."""

from __future__ import annotations

import json

import pytest
from hostile_write_helpers import assert_no_traceback, description_package, snapshot

from setup_assist.cli import main
from setup_assist.fileio import sha256_file


@pytest.fixture
def generated(tmp_path, capsys):
    """A generated package ``tmp_path/ws/pkg`` and a victim file ``tmp_path/outside/victim.txt``."""
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "ws" / "pkg"
    assert main(["generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    victim = tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text("precious\n")
    capsys.readouterr()

    def regenerate(*extra: str) -> tuple[int, str]:
        rc = main(["generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q", *extra])
        err = capsys.readouterr().err
        assert_no_traceback(err)
        return rc, err

    def validate() -> None:
        rc = main(["validate", str(pkg), "--no-dynamic", "-q", "--package-path", f"rdesc={tmp_path / 'src' / 'rdesc'}"])
        assert rc == 0, capsys.readouterr()

    return pkg, victim, regenerate, validate


def _edit_manifest(pkg, **sections):
    m = pkg / ".setup_assist_manifest.json"
    data = json.loads(m.read_text())
    data.update(sections)
    m.write_text(json.dumps(data))


@pytest.mark.parametrize("section", ["files", "pending_new"])
@pytest.mark.parametrize("form", ["../../outside/victim.txt", "ABS", "config/../../../outside/victim.txt"])
def test_manifest_paths_outside_are_never_deleted(generated, tmp_path, section, form):
    pkg, victim, regenerate, validate = generated
    rel = str(victim) if form == "ABS" else form
    _edit_manifest(pkg, **{section: {rel: sha256_file(victim)}})
    before = snapshot(tmp_path / "outside")
    rc, err = regenerate()
    assert rc == 0, err
    assert victim.read_text() == "precious\n" and snapshot(tmp_path / "outside") == before
    validate()


def test_manifest_path_through_a_symlink_out_is_never_deleted(generated, tmp_path):
    pkg, victim, regenerate, validate = generated
    (pkg / "docs").symlink_to(victim.parent)  # a link the user made inside the package
    _edit_manifest(pkg, files={"docs/victim.txt": sha256_file(victim)})
    rc, err = regenerate()
    assert rc == 0, err
    assert victim.read_text() == "precious\n"
    validate()


def test_manifest_does_not_delete_a_file_whose_hash_it_does_not_know(generated):
    pkg, _, regenerate, _ = generated
    mine = pkg / "config" / "notes.txt"
    mine.write_text("mine")
    _edit_manifest(pkg, files={"config/notes.txt": "0" * 64})
    assert regenerate()[0] == 0
    assert mine.read_text() == "mine"


@pytest.mark.parametrize(
    "sections",
    [
        {"files": ["config/kinematics.yaml"]},
        {"files": {"config/kinematics.yaml": 5}},
        {"pending_new": "x"},
        {"fingerprints": "abc"},
        {"fingerprints": {"acm": ["x"]}},
        {"srdf_generated": [1, 2]},
        {"srdf_generated": {"groups": 5, "group_states": ["x"], "end_effectors": {"a": 1}}},
        {"generated_timestamp": "yesterday"},
    ],
)
def test_manifest_with_wrong_types_is_ignored_not_a_crash(generated, sections):
    pkg, _, regenerate, validate = generated
    _edit_manifest(pkg, **sections)
    rc, err = regenerate()
    assert rc == 0, err
    validate()


@pytest.mark.parametrize("text", ["[1, 2]", "not json", "{" * 100_000, '"x"'])
def test_unreadable_manifest_is_ignored(generated, text):
    pkg, _, regenerate, validate = generated
    (pkg / ".setup_assist_manifest.json").write_text(text)
    rc, err = regenerate()
    assert rc == 0, err
    validate()


# ---- decomposition.json --------------------------------------------------------------------


@pytest.mark.parametrize(
    "bad",
    ["meshes/../../outside/victim.txt", "ABS", "../outside/victim.txt", "meshes/link/../../../outside/victim.txt"],
)
def test_decomposition_manifest_cannot_delete_outside(tmp_path, bad):
    from setup_assist.geometry.export import MANIFEST, _old_piece_files

    out = tmp_path / "dec"
    out.mkdir()
    victim = tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text("precious\n")
    rel = str(victim) if bad == "ABS" else bad
    good = out / "meshes" / "a" / "p.stl"
    good.parent.mkdir(parents=True)
    good.write_bytes(b"piece")
    (out / MANIFEST).write_text(
        json.dumps(
            {
                "elements": [
                    {"pieces": [{"file": rel, "sha256": sha256_file(victim)}]},
                    {"pieces": [{"file": "meshes/a/p.stl", "sha256": sha256_file(good)}, {"file": 5}]},
                    "junk",
                ]
            }
        )
    )
    old = _old_piece_files(out)
    assert old == {"meshes/a/p.stl": sha256_file(good)}  # the outside entry is dropped


def test_decompose_rewrite_keeps_outside_and_edited_pieces(tmp_path, capsys):
    """End to end through ``write_decomposition``: a hostile old manifest, then a real rewrite."""
    import trimesh

    from setup_assist.geometry.decompose import DecomposeOptions, decompose_robot
    from setup_assist.geometry.export import MANIFEST, write_decomposition
    from setup_assist.model import load_robot

    mesh_dir = tmp_path / "src"
    mesh_dir.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(mesh_dir / "box.stl")
    (mesh_dir / "r.urdf").write_text(
        '<robot name="r"><link name="a"><collision><geometry><mesh filename="box.stl"/></geometry></collision></link></robot>'
    )
    model = load_robot(mesh_dir / "r.urdf")
    res = decompose_robot(model, DecomposeOptions(use_cache=False))
    out = tmp_path / "dec"
    write_decomposition(res, model, out)
    victim = tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text("precious\n")
    edited = out / "meshes" / "a" / "mine.stl"
    edited.write_bytes(b"edited")
    m = json.loads((out / MANIFEST).read_text())
    m["elements"][0]["pieces"] += [
        {"file": "meshes/../../outside/victim.txt", "sha256": sha256_file(victim)},
        {"file": "meshes/a/mine.stl", "sha256": "0" * 64},  # not what we wrote
    ]
    (out / MANIFEST).write_text(json.dumps(m))
    write_decomposition(res, model, out)
    assert victim.read_text() == "precious\n"
    assert edited.read_bytes() == b"edited"
    # and the directory still loads
    from setup_assist.geometry import load_decomposition

    assert load_decomposition(out, model).n_pieces == res.n_pieces


def test_load_decomposition_refuses_piece_paths_outside(tmp_path):
    import trimesh

    from setup_assist.geometry import load_decomposition
    from setup_assist.geometry.decompose import DecomposeOptions, decompose_robot
    from setup_assist.geometry.errors import DecompositionError
    from setup_assist.geometry.export import MANIFEST, write_decomposition
    from setup_assist.model import load_robot

    src = tmp_path / "src"
    src.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(src / "box.stl")
    (src / "r.urdf").write_text(
        '<robot name="r"><link name="a"><collision><geometry><mesh filename="box.stl"/></geometry></collision></link></robot>'
    )
    model = load_robot(src / "r.urdf")
    out = tmp_path / "dec"
    write_decomposition(decompose_robot(model, DecomposeOptions(use_cache=False)), model, out)
    m = json.loads((out / MANIFEST).read_text())
    m["elements"][0]["pieces"][0]["file"] = "../src/box.stl"
    (out / MANIFEST).write_text(json.dumps(m))
    with pytest.raises(DecompositionError, match="not a path inside"):
        load_decomposition(out, model)
    m["elements"][0]["pieces"] = "junk"
    (out / MANIFEST).write_text(json.dumps(m))
    with pytest.raises(DecompositionError, match="malformed"):
        load_decomposition(out, model)


def test_a_manifest_symlinked_out_of_the_package_is_neither_trusted_nor_written(generated, tmp_path):
    pkg, victim, regenerate, _ = generated
    m = pkg / ".setup_assist_manifest.json"
    outside_manifest = tmp_path / "outside" / "manifest.json"
    data = json.loads(m.read_text())
    data["files"] = {"../outside/victim.txt": sha256_file(victim)}
    outside_manifest.write_text(json.dumps(data))
    m.unlink()
    m.symlink_to(outside_manifest)
    before = snapshot(tmp_path / "outside")
    config = snapshot(pkg / "config")
    rc, err = regenerate("--seed", "5")
    assert rc == 1 and "outside" in err, err
    assert snapshot(tmp_path / "outside") == before
    assert snapshot(pkg / "config") == config  # refused before writing anything


def test_decompose_of_a_file_named_with_double_dashes(tmp_path):
    """The collision URDF's comment names the source file: '--' must not break it (lxml refuses)."""
    import trimesh
    from lxml import etree

    from setup_assist.geometry.decompose import DecomposeOptions, decompose_robot
    from setup_assist.geometry.export import write_decomposition
    from setup_assist.model import load_robot

    src = tmp_path / "src"
    src.mkdir()
    trimesh.creation.box((0.05, 0.04, 0.03)).export(src / "box.stl")
    urdf = src / "arm--v2-.urdf"
    urdf.write_text(
        '<robot name="r"><link name="a"><collision><geometry><mesh filename="box.stl"/></geometry></collision></link></robot>'
    )
    model = load_robot(urdf)
    out = write_decomposition(decompose_robot(model, DecomposeOptions(use_cache=False)), model, tmp_path / "dec")
    assert etree.parse(str(out)).getroot().tag == "robot"
