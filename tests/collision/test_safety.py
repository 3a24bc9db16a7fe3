"""Never means never: falsification, decisions on the meshes, the Default policy (robots built here)."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest
from collision_helpers import box_link, joint

from setup_assist.collision import CollisionOptions, compute_collision_matrix
from setup_assist.collision.safety import mesh_collision_rates

# --- a pair that collides in a thin corner of joint space ---------------------------------------
#: Planar 2-link arm (0.5 m + 0.5 m); the tip's 4 mm cube meets a 4 mm cube on the base only
#: when (q1, q2) is within a few mrad of (Q1, Q2): about 3e-6 of the joint space.
L, S = 0.5, 0.004
Q1, Q2 = 0.3, math.pi / 2


def _post() -> tuple[float, float]:
    x = L * math.cos(Q1) + L * math.cos(Q1 + Q2)
    y = L * math.sin(Q1) + L * math.sin(Q1 + Q2)
    return x, y


def _thin_corner_body() -> str:
    px, py = _post()
    lim = (-math.pi, math.pi)
    return (
        box_link("base", (S, S, S), xyz=(px, py, 0.0))
        + box_link("l1", (S, S, S))
        + box_link("l2", (S, S, S), xyz=(L, 0.0, 0.0))
        + joint("j1", "revolute", "base", "l1", limits=lim)
        + joint("j2", "revolute", "l1", "l2", xyz=(L, 0.0, 0.0), limits=lim)
    )


def _fcl_tip_hits_post(q1: float, q2: float) -> bool:
    """Independent check: planar FK written out here, boxes in python-fcl."""
    px, py = _post()
    tip = (
        L * math.cos(q1) + L * math.cos(q1 + q2),
        L * math.sin(q1) + L * math.sin(q1 + q2),
    )
    a = q1 + q2
    R = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    o1 = fcl.CollisionObject(fcl.Box(S, S, S), fcl.Transform(np.eye(3), np.array([px, py, 0.0])))
    o2 = fcl.CollisionObject(fcl.Box(S, S, S), fcl.Transform(R, np.array([tip[0], tip[1], 0.0])))
    return fcl.collide(o1, o2, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


def test_thin_corner_collision_is_rare_for_uniform_sampling():
    # the collision's measure, by a fine grid around the corner (nothing collides elsewhere)
    fine = np.linspace(-0.02, 0.02, 81)
    hits = sum(_fcl_tip_hits_post(Q1 + a, Q2 + b) for a in fine for b in fine)
    frac = hits * (0.04 / 80) ** 2 / (2 * math.pi) ** 2
    assert 0 < frac < 1e-5, frac  # well under 0.01 % of uniform samples


def test_never_candidate_in_a_thin_corner_is_falsified(tiny_robot):
    m = tiny_robot("thin", _thin_corner_body())
    plain = compute_collision_matrix(m, CollisionOptions(samples=20_000, seed=0, jobs=1, falsify=False))
    assert plain.pair("base", "l2").reason == "Never"  # uniform sampling misses it
    cm = compute_collision_matrix(m, CollisionOptions(samples=20_000, seed=0, jobs=1))
    p = cm.pair("base", "l2")
    assert p.reason is None and p.note == "falsified"
    assert p.witness_geometry == "mesh" and p.elements is not None
    assert p.depth is not None and p.depth > 0
    q = dict(p.witness)
    assert _fcl_tip_hits_post(q["j1"], q["j2"])  # the independent check confirms the witness
    assert any(d.code == "never-falsified" for d in cm.diagnostics)
    d = cm.to_json()
    assert d["falsify"]["falsified"] == 1 and d["falsify"]["evaluations"] >= p.falsify_evaluations > 0
    entry = next(e for e in d["pairs"] if (e["link1"], e["link2"]) == ("base", "l2"))
    assert entry["note"] == "falsified" and entry["witness"] and entry["depth"] > 0


def test_every_never_says_how_it_was_established(demo_model):
    cm = compute_collision_matrix(demo_model, CollisionOptions(samples=2000, seed=1, jobs=1))
    nev = [p for p in cm.to_json()["pairs"] if p["reason"] == "Never"]
    assert nev
    for p in nev:
        est = p["established"]
        assert est["samples"] == p["samples"] > 0
        assert est["falsify_evaluations"] > 0
        assert est["p_upper_95"] == p["p_upper_95"]
        assert est["closest_distance"] is None or est["closest_distance"] > 0
    plain = compute_collision_matrix(demo_model, CollisionOptions(samples=2000, seed=1, jobs=1, falsify=False))
    assert all(p["established"]["falsify_evaluations"] == 0 for p in plain.to_json()["pairs"] if p["reason"] == "Never")


def test_falsification_does_not_depend_on_jobs(tiny_robot):
    m = tiny_robot("thin", _thin_corner_body())
    a = compute_collision_matrix(m, CollisionOptions(samples=2000, seed=4, jobs=1)).to_json()
    b = compute_collision_matrix(m, CollisionOptions(samples=2000, seed=4, jobs=2)).to_json()
    for d in (a, b):
        d.pop("elapsed_s")
    assert a == b


def test_the_command_writes_the_same_json_whatever_jobs(demo_xacro, tmp_path):
    """Each run a fresh process, as users run it: the workers of ``--jobs 2`` search their pairs
    in another order than ``--jobs 1`` does (a coal first-query effect once made the targeted
    search's evaluation counts differ between them)."""
    import json
    import subprocess
    import sys

    docs = []
    for jobs in (1, 2):
        out = tmp_path / f"j{jobs}.json"
        argv = [sys.executable, "-m", "setup_assist", "collisions", str(demo_xacro), "--samples", "20000"]
        argv += ["--jobs", str(jobs), "-q", "--json", str(out), "-o", str(tmp_path / f"j{jobs}.srdf")]
        subprocess.run(argv, check=True, capture_output=True)
        d = json.loads(out.read_text())
        d.pop("elapsed_s")
        docs.append(d)
    assert docs[0]["falsify"]["evaluations"] > 0
    assert docs[0] == docs[1]
    assert (tmp_path / "j1.srdf").read_bytes() == (tmp_path / "j2.srdf").read_bytes()


# --- hulls overlap at the default state, meshes do not ------------------------------------------


def _u_mesh(path) -> None:
    """A U-shaped open box (floor and two walls, 0.2 m wide) as a binary STL."""
    boxes = [
        ((0.0, 0.0, 0.0), (0.2, 0.05, 0.01)),
        ((-0.1, 0.0, 0.1), (0.01, 0.05, 0.2)),
        ((0.1, 0.0, 0.1), (0.01, 0.05, 0.2)),
    ]
    tris = []
    for (cx, cy, cz), (sx, sy, sz) in boxes:
        c = np.array([cx, cy, cz])
        h = np.array([sx, sy, sz]) / 2
        v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h + c
        for f in (
            (0, 1, 3),
            (0, 3, 2),
            (4, 6, 7),
            (4, 7, 5),
            (0, 4, 5),
            (0, 5, 1),
            (2, 3, 7),
            (2, 7, 6),
            (0, 2, 6),
            (0, 6, 4),
            (1, 5, 7),
            (1, 7, 3),
        ):
            tris.append(v[list(f)])
    tris = np.array(tris, dtype=np.float32)
    head = b"\0" * 80 + np.uint32(len(tris)).tobytes()
    rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tris
    path.write_bytes(head + rec.tobytes())


def test_hull_overlap_at_default_is_not_a_default_disable(tiny_robot, tmp_path):
    _u_mesh(tmp_path / "u.stl")
    body = (
        f'  <link name="cup"><collision><geometry><mesh filename="{tmp_path / "u.stl"}"/></geometry></collision></link>\n'
        + box_link("mid", (0.02, 0.02, 0.02), xyz=(0.0, 0.0, -0.5))
        + box_link("ball", (0.04, 0.04, 0.04), xyz=(0.0, 0.0, 0.1))  # in the cup, touching nothing, at q = 0
        + joint("j1", "revolute", "cup", "mid", axis=(0, 1, 0), limits=(-0.3, 0.3))
        + joint("j2", "revolute", "mid", "ball", axis=(1, 0, 0), limits=(-1.0, 1.0))
    )
    m = tiny_robot("cup", body)
    hull_only = compute_collision_matrix(
        m, CollisionOptions(samples=500, jobs=1, decision_geometry=None, falsify=False, default_hide_limit=None)
    )
    assert hull_only.pair("ball", "cup").reason == "Default"  # the hull bridges the cup's opening
    cm = compute_collision_matrix(m, CollisionOptions(samples=500, jobs=1))
    p = cm.pair("ball", "cup")
    assert p.reason is None and p.note == "hull_default_only" and p.decided_on == "mesh"
    assert not p.disabled and p.witness is not None  # the hulls collide at the default state: never Never


# --- Default pairs that also collide elsewhere --------------------------------------------------


def _default_body(reach: float) -> str:
    """``arm`` overlaps ``base`` around q = 0: in about ``reach / pi`` of the joint range."""
    return (
        box_link("base", (0.1, 0.1, 0.1), xyz=(0.3, 0.0, 0.0))
        + box_link("hub", (0.02, 0.02, 0.02), xyz=(0.0, 0.0, 0.5))
        + box_link("arm", (0.1, 0.1, 0.1), xyz=(0.3, 0.0, 0.0))
        + box_link("glued", (0.1, 0.1, 0.1), xyz=(0.3, 0.0, 0.0))
        + joint("j1", "revolute", "base", "hub", limits=(-math.pi, math.pi))
        + joint("j2", "fixed", "hub", "arm")
        + joint("j3", "fixed", "base", "mid")
        + '  <link name="mid"/>\n'
        + joint("j4", "revolute", "mid", "mid2", limits=(-reach, reach))
        + '  <link name="mid2"><collision><origin xyz="0 0 -1"/><geometry><sphere radius="0.01"/></geometry></collision></link>\n'
        + joint("j5", "fixed", "mid2", "glued")
    )


def test_default_pair_that_collides_often_elsewhere_stays_enabled(tiny_robot):
    m = tiny_robot("dflt", _default_body(0.05))
    # base/arm overlap for |q1| < ~0.4 rad of [-pi, pi] (~12 %); base/glued overlap whatever j4 does (100 %)
    cm = compute_collision_matrix(m, CollisionOptions(samples=1000, jobs=1, default_hide_limit=0.01))
    arm = cm.pair("arm", "base")
    assert arm.reason is None and arm.note == "default_hides_collisions"
    frac = arm.mesh_collisions / arm.mesh_samples
    assert 0.05 < frac < 0.25
    rate = mesh_collision_rates(m, [("arm", "base")], seed=cm.seed)[("arm", "base")]
    assert (rate.collisions, rate.samples) == (arm.mesh_collisions, arm.mesh_samples)
    glued = cm.pair("base", "glued")
    assert glued.reason == "Default" and glued.mesh_collisions == glued.mesh_samples  # overlaps by construction
    assert any(d.code == "default-kept-enabled" for d in cm.diagnostics)
    # MoveIt's rule (the library's default, which generate uses), still measured and reported
    msa = compute_collision_matrix(m, CollisionOptions(samples=1000, jobs=1))
    assert msa.pair("arm", "base").reason == "Default"
    assert msa.pair("arm", "base").mesh_samples > 0  # still measured and reported


@pytest.mark.parametrize("limit", [0.0, 0.01, 0.2])
def test_default_policy_threshold(tiny_robot, limit):
    m = tiny_robot("dflt", _default_body(0.05))
    cm = compute_collision_matrix(m, CollisionOptions(samples=200, jobs=1, default_hide_limit=limit, falsify=False))
    p = cm.pair("arm", "base")
    frac = p.mesh_collisions / p.mesh_samples
    assert (p.reason is None) == (limit <= frac < 0.5)


def test_collisions_command_keeps_hiding_default_pairs_enabled(tiny_robot, tmp_path, capsys):
    from setup_assist.cli import main

    m = tiny_robot("dflt", _default_body(0.05))
    urdf = tmp_path / "dflt.urdf"
    urdf.write_text(m.urdf_xml)
    out = tmp_path / "out.srdf"
    assert main(["collisions", str(urdf), "--samples", "500", "--jobs", "1", "-q", "-o", str(out)]) == 0
    text = out.read_text()
    assert 'link1="arm" link2="base"' not in text and 'link1="base" link2="glued" reason="Default"' in text
    assert main(["collisions", str(urdf), "--samples", "500", "--jobs", "1", "--default-hide-limit", "1"]) == 0
    summary = capsys.readouterr().out
    assert "disabling hides collisions in" in summary
