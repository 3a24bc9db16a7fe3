"""coal and python-fcl behind one interface: same answers on the same samples."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.collision import CollisionOptions, compute_collision_matrix
from setup_assist.collision.backends import CONTACT_TOLERANCE, make_backend
from setup_assist.collision.checker import CheckerOptions, build_checker
from setup_assist.collision.sampling import uniform_samples
from setup_assist.collision.shapes import CollisionSetupError, polytope_shape, primitive_shape


def _model(name, demo_model, erd_model):
    return demo_model if name == "demo" else erd_model(name)


@pytest.mark.parametrize("name", ["demo", "panda"])
def test_backends_classify_alike(name, demo_model, erd_model):
    m = _model(name, demo_model, erd_model)
    res = {
        b: compute_collision_matrix(m, CollisionOptions(samples=2000, seed=5, backend=b, jobs=1))
        for b in ("coal", "fcl")
    }
    assert res["coal"].disabled == res["fcl"].disabled
    for pc, pf in zip(res["coal"].pairs, res["fcl"].pairs):
        assert (pc.collisions, pc.samples, pc.witness) == (pf.collisions, pf.samples, pf.witness)


@pytest.mark.parametrize("name", ["demo", "panda"])
@pytest.mark.parametrize("geometry", ["hull", "mesh"])
def test_backends_agree_cell_by_cell(name, geometry, demo_model, erd_model):
    m = _model(name, demo_model, erd_model)
    q = uniform_samples(m.bounds, 1500 if geometry == "hull" else 400, np.random.default_rng(2))
    a = build_checker(m, CheckerOptions(geometry=geometry, backend="coal")).collide(q)
    b = build_checker(m, CheckerOptions(geometry=geometry, backend="fcl")).collide(q)
    assert a.any()
    assert (a != b).sum() == 0


def test_contact_tolerance_and_touching_boxes():
    box = primitive_shape("a", 0, "a", "box", (0.2, 0.2, 0.2), np.eye(4))
    R = np.eye(3)
    for name in ("coal", "fcl"):
        be = make_backend(name)
        g = be.make(box)
        # exactly touching faces count as a collision; 1e-5 m apart does not
        assert be.collide_rel(g, g, R, np.array([0.2, 0.0, 0.0]), CONTACT_TOLERANCE)[0], name
        assert not be.collide_rel(g, g, R, np.array([0.2 + 1e-5, 0.0, 0.0]), CONTACT_TOLERANCE)[0], name
        hit, lb = be.collide_rel(g, g, R, np.array([0.5, 0.0, 0.0]), CONTACT_TOLERANCE)
        assert not hit and 0.0 <= lb <= 0.3 + 1e-9


def test_distance_is_signed_on_both_backends():
    rng = np.random.default_rng(0)
    from setup_assist.geometry.hull import convex_hull

    h = convex_hull(rng.normal(size=(40, 3)) * 0.05)
    shape = polytope_shape("a", 0, 0, "a", "convex", h.vertices, h.faces, np.eye(4))
    Tb = np.eye(4)
    for name in ("coal", "fcl"):
        be = make_backend(name)
        g = be.make(shape)
        Tb[:3, 3] = (1.0, 0.0, 0.0)
        d, p1, p2 = be.distance(g, np.eye(4), g, Tb)
        assert d > 0.5 and np.linalg.norm(p2 - p1) == pytest.approx(d, rel=1e-3, abs=1e-6)
        Tb[:3, 3] = (0.01, 0.0, 0.0)
        assert be.distance(g, np.eye(4), g, Tb)[0] < 0


def test_unknown_backend():
    with pytest.raises(CollisionSetupError, match="coal, fcl"):
        make_backend("ode")


_HISTORY_SCRIPT = r"""
import json, sys
from setup_assist.collision import backends
if sys.argv[1] == "unsettled":
    backends._COAL_SETTLED = True  # skip the fixed first query (to show what it is for)
from setup_assist.model import LoadOptions, load_robot
from setup_assist.collision.search.falsify import falsify_pairs
m = load_robot(sys.argv[2], LoadOptions())
before = [("forearm_link", "wrist_2_link")] if sys.argv[3] == "after" else []
for p in before:
    falsify_pairs(m, [p], jobs=1)
r = falsify_pairs(m, [("gripper_base", "wrist_2_link")], jobs=1)[0]
print(json.dumps([r.evaluations, r.closest_distance]))
"""


def _search_in_fresh_process(settled: str, history: str) -> list:
    import json
    import subprocess
    import sys
    from pathlib import Path

    urdf = Path(__file__).resolve().parents[2] / "robots/demo_arm/urdf/demo_arm.urdf.xacro"
    out = subprocess.run(
        [sys.executable, "-c", _HISTORY_SCRIPT, settled, str(urdf), history],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_pair_search_does_not_depend_on_what_its_process_searched_before():
    """coal's first distance query leaves state behind that shifts later answers in the last
    digits; the backend's fixed first query makes a pair's targeted search (which follows those
    digits) the same whether its process searched another pair first or not, so worker
    processes given pairs in another order (``--jobs``, Dask) write the same JSON."""
    # without the fixed first query ("unsettled") the second process took another path with
    # coal 3.0.3: 867 evaluations, closest 0.04399999999745 m alone; 636 and 0.04399999999999996 after
    assert _search_in_fresh_process("settled", "alone") == _search_in_fresh_process("settled", "after")
