"""generate applies the collisions command's ACM safety policy, and its start state is collision-free.

* At defaults the ACM is falsified, Default/Always are decided on the meshes and a Default pair
  that collides often elsewhere stays enabled (``--default-hide-limit 0.01``), as ``collisions``.
* When that leaves MoveIt's default state in collision (panda, z1), the inferred ``home`` pose
  and initial_positions.yaml move to a nearby collision-free state, and the package validates.
* The ACM fingerprint covers every ACM option: a changed one recomputes, unchanged reuses.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from emit_helpers import TIMESTAMP, generate, read_tree

from setup_assist.cli import main
from setup_assist.collision import CheckerOptions, CollisionOptions, build_checker
from setup_assist.emit import MANIFEST_NAME, GenerateOptions
from setup_assist.emit.acm import PoseCollisionError
from setup_assist.emit.generate import _acm_settings
from setup_assist.emit.poses import MARGIN, place_start_state
from setup_assist.model import load_robot
from setup_assist.srdf import parse_srdf

#: Default pairs of these robots that collide in several % of random configurations: kept enabled.
KEPT = {
    "panda": {("panda_hand", "panda_link5"), ("panda_link5", "panda_link7")},
    "z1": {("link02", "link06")},
}


def _srdf(pkg: Path):
    return parse_srdf(next((pkg / "config").glob("*.srdf")))


def _state(model, srdf, name="home", base=None) -> np.ndarray:
    """Full configuration of the poses called ``name`` (others: ``base``, else the default state)."""
    values = {}
    for s in srdf.group_states:
        if s.name == name:
            values.update(s.as_dict())
    return model.configuration_from_dict(values, base)


def _fcl(model, srdf):
    """``colliding(q) -> [(link1, link2)]``: enabled pairs in collision, by python-fcl on the meshes
    (independent of the coal checker generate uses)."""
    off = {d.key for d in srdf.disabled}
    links = model.collision_links
    pairs = [(a, b) if a < b else (b, a) for i, a in enumerate(links) for b in links[i + 1 :]]
    chk = build_checker(model, CheckerOptions(geometry="mesh", backend="fcl"), pairs=[p for p in pairs if p not in off])
    return chk.colliding


@pytest.mark.parametrize("name", ["panda", "z1"])
def test_erd_robot_generates_at_defaults_with_a_free_home(tmp_path, erd, erd_model, name, capsys):
    """At the CLI's defaults (100000 samples, falsify, hide limit 0.01): exit 0, the Default pairs
    that collide elsewhere stay enabled, home is off the collision, the package validates."""
    r = erd(name)
    pkg = tmp_path / f"{name}_moveit_config"
    rep = tmp_path / "r.json"
    rc = main(["generate", str(r.urdf), "--package-path", str(r.share), "-o", str(pkg), "-q", "--json", str(rep)])
    assert rc == 0, capsys.readouterr().err
    model = erd_model(name)
    srdf = _srdf(pkg)
    disabled = {d.key for d in srdf.disabled}
    assert not KEPT[name] & disabled, "a Default pair that collides elsewhere was disabled"
    # MoveIt's default state collides under this ACM (that is why home moved) ...
    colliding = _fcl(model, srdf)
    q0 = model.default_configuration()
    assert set(KEPT[name]) & set(colliding(q0))
    # ... the written home and initial positions do not, on an independent checker
    q_home = _state(model, srdf)
    assert colliding(q_home) == []
    assert not np.allclose(q_home, q0)
    init = yaml.safe_load((pkg / "config" / "initial_positions.yaml").read_text())["initial_positions"]
    q_init = model.configuration_from_dict({j: v for j, v in init.items() if j in model.active_joint_names})
    assert np.allclose(q_init, q_home) and colliding(q_init) == []
    report = json.loads(rep.read_text())
    moved = [d for d in report["diagnostics"] if d["code"] == "home-pose-moved"]
    assert len(moved) == 1 and moved[0]["severity"] == "info" and "->" in moved[0]["message"]
    st = report["start_state"]
    assert st["found"] and set(map(tuple, st["default_state_colliding"])) >= KEPT[name] and st["moved"]
    names = model.active_joint_names
    assert all(q_home[names.index(j)] == new for j, (_, new) in st["moved"].items())
    capsys.readouterr()
    assert main(["validate", str(pkg), "--package-path", str(r.share), "--no-dynamic", "-q"]) == 0


def _folding_arm(tmp_path: Path) -> Path:
    """A two-joint arm whose default state (both joints 0) folds link2 down into the base.

    The base and link2 are not adjacent; they collide in a few % of random configurations
    (link2 folded down), so the policy keeps the pair enabled, and the default state collides.
    """
    box = '<collision><origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry></collision>'
    urdf = f"""<?xml version="1.0"?>
<robot name="folder">
  <link name="base">{box.format(xyz="0 0 0", size="0.3 0.3 0.2")}</link>
  <link name="link1">{box.format(xyz="0 0 0.25", size="0.05 0.05 0.5")}</link>
  <link name="link2">{box.format(xyz="0.08 0 -0.3", size="0.05 0.05 0.6")}</link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="10" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="link2"/><child link="tool"/><origin xyz="0 0 -0.6"/></joint>
</robot>
"""
    p = tmp_path / "folder.urdf"
    p.write_text(urdf)
    return p


@pytest.fixture
def folder(tmp_path):
    return load_robot(_folding_arm(tmp_path))


def test_small_robot_whose_default_state_collides_gets_a_moved_home(tmp_path, folder):
    res = generate(folder, tmp_path / "pkg", samples=4000)
    pairs = {p.link1 + "/" + p.link2: p for p in res.acm.matrix.pairs}
    assert pairs["base/link2"].reason is None and pairs["base/link2"].note == "default_hides_collisions"
    srdf = _srdf(tmp_path / "pkg")
    colliding = _fcl(folder, srdf)
    q0 = folder.default_configuration()
    q = _state(folder, srdf)
    assert colliding(q0) == [("base", "link2")]
    assert colliding(q) == []
    # close to the default state: one joint moved, by less than half its range, and with a margin
    span = folder.bounds[:, 1] - folder.bounds[:, 0]
    moved = np.flatnonzero(q != q0)
    assert len(moved) == 1 and abs(q - q0)[moved[0]] / span[moved[0]] <= 0.5
    for sign in (1, -1):
        qm = q.copy()
        qm[moved] += sign * MARGIN * span[moved]
        assert colliding(np.clip(qm, folder.bounds[:, 0], folder.bounds[:, 1])) == []
    codes = [d.code for d in res.diagnostics]
    assert codes.count("home-pose-moved") == 1
    # no smaller single-joint move on the same grid is free: the search is outward from the default
    step = 0.01
    for c in range(len(q0)):
        for k in range(1, int(round(abs(q - q0)[moved[0]] / span[moved[0]] / step))):
            for sign in (1, -1):
                qs = q0.copy()
                qs[c] = np.clip(q0[c] + sign * k * step * span[c], *folder.bounds[c])
                nb = [np.clip(qs + s * MARGIN * span[c] * np.eye(len(q0))[c], *folder.bounds.T) for s in (1, -1)]
                assert colliding(qs) or any(colliding(x) for x in nb), (c, k, sign)


def test_start_state_is_deterministic_and_seeded(folder):
    from setup_assist.collision import compute_collision_matrix
    from setup_assist.srdf import DisabledPair

    cm = compute_collision_matrix(folder, CollisionOptions(samples=4000, jobs=1, default_hide_limit=0.01))
    acm = [DisabledPair(a, b, r) for a, b, r in cm.disabled]
    a = place_start_state(folder, acm, seed=0)
    b = place_start_state(folder, acm, seed=0)
    assert a.found and a.moved and np.array_equal(a.q, b.q) and a.values == b.values
    assert a.colliding == (("base", "link2"),)
    # with the pair disabled (MoveIt's rule), the default state is the start state
    c = place_start_state(folder, [*acm, DisabledPair("base", "link2", "Default")], seed=0)
    assert c.found and not c.moved and np.array_equal(c.q, folder.default_configuration())


def test_package_byte_identical_whatever_jobs(tmp_path, folder):
    generate(folder, tmp_path / "a", samples=4000, jobs=1)
    generate(folder, tmp_path / "b", samples=4000, jobs=2)
    ta, tb = read_tree(tmp_path / "a"), read_tree(tmp_path / "b")
    ta.pop(MANIFEST_NAME), tb.pop(MANIFEST_NAME)  # machine-specific (library versions)
    assert ta == tb


def test_spec_pose_in_collision_stays_an_error(tmp_path, folder):
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text("named_poses:\n  folded: {group: arm, joints: {j1: 0.0, j2: 0.0}}\n")
    from setup_assist.emit import load_spec

    with pytest.raises(PoseCollisionError) as e:
        generate(folder, tmp_path / "pkg", samples=4000, spec=load_spec(spec_file))
    assert e.value.pose == "folded" and e.value.line == 2 and ("base", "link2") in e.value.pairs


def test_spec_home_is_not_moved(tmp_path, folder):
    from setup_assist.emit import load_spec

    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text("named_poses:\n  home: {group: arm, joints: {j1: 0.3, j2: 1.0}}\n")
    res = generate(folder, tmp_path / "pkg", samples=4000, spec=load_spec(spec_file))
    home = next(s for s in _srdf(tmp_path / "pkg").group_states if s.name == "home")
    assert home.as_dict() == {"j1": 0.3, "j2": 1.0}
    assert res.acm.source == "computed"


def test_no_policy_reproduces_moveits_rule(tmp_path, folder):
    """--default-hide-limit 1: the colliding Default pair is disabled and home stays the default state."""
    generate(folder, tmp_path / "pkg", samples=4000, default_hide_limit=1.0, falsify=False)
    srdf = _srdf(tmp_path / "pkg")
    assert ("base", "link2", "Default") in {(d.link1, d.link2, d.reason) for d in srdf.disabled}
    assert np.array_equal(_state(folder, srdf), folder.default_configuration())


# ---- the ACM fingerprint -------------------------------------------------------------------

#: Every GenerateOptions field that reaches CollisionOptions, and a value different from the default.
ACM_CHANGES = {
    "samples": 3000,
    "seed": 5,
    "geometry": "mesh",
    "backend": "fcl",
    "min_collision_fraction": 0.9,
    "decision_geometry": None,
    "falsify": False,
    "falsify_restarts": 8,
    "default_hide_limit": 1.0,
}


def test_every_acm_option_is_in_the_fingerprint(tmp_path):
    base = GenerateOptions(output_dir=tmp_path)
    shared = {f.name for f in dataclasses.fields(CollisionOptions)} & {f.name for f in dataclasses.fields(GenerateOptions)}
    assert shared - {"jobs", "executor"} <= set(ACM_CHANGES), "an ACM option is missing from this test"
    for key, value in ACM_CHANGES.items():
        changed = dataclasses.replace(base, **{key: value})
        assert _acm_settings(changed) != _acm_settings(base), key


def test_generate_defaults_are_the_collisions_defaults(tmp_path):
    from setup_assist.cli import build_parser

    g = build_parser().parse_args(["generate", "r.urdf", "-o", str(tmp_path)])
    c = build_parser().parse_args(["collisions", "r.urdf"])
    for k in ("falsify", "falsify_restarts", "default_hide_limit", "geometry", "samples", "seed", "backend"):
        assert getattr(g, k) == getattr(c, k), k
    o = GenerateOptions(output_dir=tmp_path)
    assert (o.falsify, o.falsify_restarts, o.default_hide_limit, o.decision_geometry) == (
        c.falsify,
        c.falsify_restarts,
        c.default_hide_limit,
        "mesh",
    )


@pytest.mark.parametrize(
    "change",
    [{"falsify": False}, {"falsify_restarts": 4}, {"default_hide_limit": 1.0}, {"decision_geometry": None}],
)
def test_changed_acm_option_recomputes_unchanged_reuses(demo_copy, demo_model, change):
    res = generate(demo_model, demo_copy)
    assert res.acm.source == "reused"  # demo_copy was generated with the same options
    res = generate(demo_model, demo_copy, **change)
    assert res.acm.source == "computed"
    before = read_tree(demo_copy)
    res = generate(demo_model, demo_copy, **change)
    assert res.acm.source == "reused" and read_tree(demo_copy) == before
    m = json.loads((demo_copy / MANIFEST_NAME).read_text())
    assert m["generated_timestamp"] == TIMESTAMP


def test_cli_policy_flags_reach_the_acm(tmp_path, demo_xacro, capsys):
    out = tmp_path / "pkg"
    rep = tmp_path / "r.json"
    argv = ["generate", str(demo_xacro), "-o", str(out), "--samples", "500", "--jobs", "1", "-q", "--json", str(rep)]
    assert main([*argv, "--no-falsify", "--default-hide-limit", "1"]) == 0
    m = json.loads((out / MANIFEST_NAME).read_text())
    assert m["acm"]["falsify"] is False and m["acm"]["default_hide_limit"] == 1.0
    assert m["acm"]["decision_geometry"] == "mesh"
    assert main([*argv, "--geometry", "hull"]) == 0
    m = json.loads((out / MANIFEST_NAME).read_text())
    assert m["acm"]["falsify"] is True and m["acm"]["falsify_restarts"] == 32 and m["acm"]["decision_geometry"] == "hull"
    assert json.loads(rep.read_text())["acm"]["source"] == "computed"
    for bad in (["--falsify-restarts", "0"], ["--default-hide-limit", "1.5"]):
        with pytest.raises(SystemExit) as e:
            main([*argv, *bad])
        assert e.value.code == 2
    capsys.readouterr()


def test_batch_applies_the_policy_and_passes_its_options(tmp_path, capsys):
    """batch generates with generate's defaults; its manifest options reach the ACM."""
    urdf = _folding_arm(tmp_path)
    manifest = tmp_path / "fleet.yaml"
    manifest.write_text(
        "stages: [generate]\n"
        "defaults:\n  options: {samples: 2000, timestamp: 0}\n"
        "robots:\n"
        f"  - {{name: policy, path: {urdf}}}\n"
        f"  - {{name: msa, path: {urdf}, options: {{falsify: false, falsify_restarts: 4, default_hide_limit: 1}}}}\n"
    )
    out = tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q"]) == 0, capsys.readouterr()
    model = load_robot(urdf)
    acm = {}
    for name in ("policy", "msa"):
        pkg = out / name / f"{name}_moveit_config"
        srdf = _srdf(pkg)
        acm[name] = {d.key: d.reason for d in srdf.disabled}
        m = json.loads((pkg / MANIFEST_NAME).read_text())["acm"]
        assert m["decision_geometry"] == "mesh" and m["falsify"] is (name == "policy")
        home = _state(model, srdf)
        assert np.array_equal(home, model.default_configuration()) is (name == "msa")
    assert ("base", "link2") not in acm["policy"] and acm["msa"][("base", "link2")] == "Default"
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"robots:\n  - {{path: {urdf}, options: {{falsify: 1}}}}\n")
    assert main(["batch", str(bad), "-o", str(out), "-q"]) == 2
    assert "options.falsify must be bool" in capsys.readouterr().err
