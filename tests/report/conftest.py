"""Report inputs built once per session with the real collision and audit stages (small effort)."""

from __future__ import annotations

import pytest
import report_scenario as scenario


@pytest.fixture(scope="session")
def panda_case(erd, erd_model, tmp_path_factory):
    """Panda with an SRDF that has two planted wrong Never entries, its ACM JSON and audit JSON.

    Returns a dict: ``model``, ``srdf_path``, ``acm`` (collisions JSON), ``audit`` (audit JSON),
    ``planted`` (the two pairs, sorted names).
    """
    from setup_assist.fileio import write_json_atomic, write_text_atomic

    model = erd_model("panda")
    acm = scenario.acm_json(model)
    cands = scenario.colliding_enabled_pairs(acm)
    planted = [(p["link1"], p["link2"]) for p in cands[:2]]
    d = tmp_path_factory.mktemp("panda_report")
    srdf_path = d / "panda.srdf"
    write_text_atomic(srdf_path, scenario.planted_srdf_text(erd("panda").srdf.read_text(), planted))
    audit = scenario.audit_doc(model, srdf_path)
    write_json_atomic(d / "acm.json", acm)
    write_json_atomic(d / "audit.json", audit)
    return {
        "model": model,
        "srdf_path": srdf_path,
        "acm": acm,
        "audit": audit,
        "planted": planted,
        "acm_path": d / "acm.json",
        "audit_path": d / "audit.json",
        "dir": d,
    }


@pytest.fixture(scope="session")
def demo_acm(demo_model):
    """The bundled robot's collisions JSON (real computation)."""
    return scenario.acm_json(demo_model, samples=1000)


@pytest.fixture(scope="session")
def demo_decomposition(demo_model):
    """The bundled robot's decomposition JSON (real CoACD run, small settings, no cache)."""
    from setup_assist.geometry.decompose import DecomposeOptions, decompose_robot

    res = decompose_robot(demo_model, DecomposeOptions(jobs=1, use_cache=False, fidelity_samples=200, max_pieces=4))
    return res.to_dict(timing=False)
