"""Against the reference SRDFs of example-robot-data (made with MoveIt's Setup Assistant)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from setup_assist.collision import CollisionOptions, compute_collision_matrix
from setup_assist.collision.checker import CheckerOptions, build_checker
from setup_assist.fileio import dumps_json

N = 3000


def _geo_disabled(model, srdf_path):
    from setup_assist.srdf import parse_srdf

    geo = set(model.collision_links)
    return {d.key: d.reason for d in parse_srdf(srdf_path).disabled if d.link1 in geo and d.link2 in geo}


@pytest.mark.parametrize("name", ["panda", "xarm7", "a1", "anymal_c"])
def test_reference_never_pairs_we_see_colliding_have_real_witnesses(name, erd, erd_model):
    model = erd_model(name)
    ref = _geo_disabled(model, erd(name).srdf)
    cm = compute_collision_matrix(model, CollisionOptions(samples=N, seed=1, jobs=1))
    report = json.loads(dumps_json(cm.to_json()))
    by_key = {(p["link1"], p["link2"]): p for p in report["pairs"]}
    ours_adj = {k for k, p in by_key.items() if p["reason"] == "Adjacent"}
    assert ours_adj == {k for k, r in ref.items() if r == "Adjacent"}
    contested = [k for k, r in ref.items() if r == "Never" and by_key[k]["reason"] != "Never"]
    for k in contested:
        # seen colliding in the samples, Default, or found colliding by the targeted search
        assert by_key[k]["collisions"] > 0 or by_key[k]["reason"] == "Default" or by_key[k].get("note") == "falsified"
        assert "witness" in by_key[k], k
    if contested:  # re-check every witness with the other library
        chk = build_checker(model, CheckerOptions(geometry="hull", backend="fcl"), pairs=contested)
        q = np.stack([model.configuration_from_dict(by_key[k]["witness"]) for k in chk.pairs])
        hits = chk.collide(q)
        assert hits[np.arange(len(chk.pairs)), np.arange(len(chk.pairs))].all()
    # most of the reference's Never pairs are Never for us too (hulls are conservative)
    ref_never = [k for k, r in ref.items() if r == "Never"]
    agree = sum(1 for k in ref_never if by_key[k]["reason"] == "Never")
    assert agree >= 0.9 * len(ref_never)


def test_panda_matches_its_reference_exactly(erd, erd_model):
    model = erd_model("panda")
    ref = _geo_disabled(model, erd("panda").srdf)
    cm = compute_collision_matrix(model, CollisionOptions(samples=10_000, seed=0, jobs=2))
    assert {(a, b): r for a, b, r in cm.disabled} == ref


def test_ur5_reasonless_srdf_as_a_disabled_set(erd, erd_model):
    model = erd_model("ur5")
    ref = set(_geo_disabled(model, erd("ur5").srdf))
    cm = compute_collision_matrix(model, CollisionOptions(samples=N, seed=0, jobs=1))
    ours = {(a, b) for a, b, _ in cm.disabled}
    common = ours & ref
    # measured: 7 of 10 in common. The hand-written reference predates ee_link (we add ee_link's
    # Adjacent pair and 2 Never pairs) and disables 3 pairs we see colliding in 15-30 % of the
    # samples (base/upper_arm, forearm/wrist_2, forearm/wrist_3); their witnesses are in the report
    assert len(common) >= 0.7 * len(ref)
    assert len(common) >= 0.7 * len(ours)
