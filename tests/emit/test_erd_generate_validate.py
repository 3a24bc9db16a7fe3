"""Every example-robot-data robot the tests use: ``generate`` as the docs say, then ``validate``
with its dynamic checks; the package ``generate`` wrote must have no error.

The flags are the ones docs/generate.md gives a new user (``--package-path example-robot-data=DIR``
for both commands); only the sample count and the number of random queries are lowered, to keep
the test fast (the ACM itself is tested in tests/collision). Warnings are allowed: the dynamic
checks' random-query warnings are about planning difficulty (see docs/validate-ci.md).
"""

from __future__ import annotations

import json

import pytest

from setup_assist import corpus
from setup_assist.cli import main

#: Robots whose generate + validate takes more than a few seconds on the 2-core CI machine.
HEAVY = frozenset({"tiago", "talos", "pr2", "anymal", "solo12", "baxter", "kinova", "anymal_c", "a1"})

#: Groups the robot itself makes hard to plan for, left out of the dynamic stage here (the static
#: checks still cover them). With validate's defaults (10 queries) they get a
#: ``dynamic-random-plan`` warning for some failed queries, which is right: MoveIt's OMPL has the
#: same trouble. With 2 queries both may fail, which validate rightly calls an error.
#: - tiago ``gripper``: the Hey5 hand, 36 joints of which 33 are coupled to 3 motors by PAL
#:   transmissions but have no ``<mimic>``, so MoveIt samples them independently and the finger
#:   segments touch (the targeted search keeps those pairs enabled);
#: - anymal / solo12 ``all_arms``: four legs at once, 12 joints; anymal's range ±9.42 rad each.
HARD = {("tiago", "gripper"), ("anymal", "all_arms"), ("solo12", "all_arms")}


@pytest.mark.erd
@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in HEAVY else n for n in sorted(corpus.ROBOTS)]
)
def test_generated_package_validates_without_errors(name, erd, tmp_path):
    r = erd(name)
    pp = ["--package-path", f"example-robot-data={r.share / 'example-robot-data'}"]
    pkg = tmp_path / f"{name}_moveit_config"
    gen = tmp_path / "generate.json"
    assert main(["generate", str(r.urdf), *pp, "-o", str(pkg), "--samples", "5000", "--json", str(gen), "-q"]) == 0
    groups = set(json.loads(gen.read_text())["groups"])
    plan = sorted(g for g in groups if (name, g) not in HARD)
    # static checks of every group (controllers, poses, limits, ...)
    static = tmp_path / "static.json"
    assert main(["validate", str(pkg), *pp, "--no-dynamic", "--json", str(static), "-q"]) == 0
    assert json.loads(static.read_text())["counts"]["error"] == 0
    out = tmp_path / "validate.json"
    sel = [x for g in plan for x in ("--group", g)]
    rc = main(["validate", str(pkg), *pp, "--queries", "2", *sel, "--json", str(out), "-q"])
    rep = json.loads(out.read_text())
    errors = [f"{f['code']}: {f['message']}" for f in rep["findings"] if f["severity"] == "error"]
    assert errors == [] and rc == 0
    assert "dynamic" in rep["stages"]
    # every group asked for was planned for (its named poses were not found in collision)
    assert plan and set(plan) <= set(rep["dynamic"])
