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

#: Robots whose generate + validate takes more than ~15 s on the 2-core CI machine.
HEAVY = frozenset({"tiago", "talos", "pr2", "anymal", "solo12", "baxter", "kinova", "anymal_c", "a1"})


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
    out = tmp_path / "validate.json"
    rc = main(["validate", str(pkg), *pp, "--queries", "2", "--json", str(out), "-q"])
    rep = json.loads(out.read_text())
    errors = [f"{f['code']}: {f['message']}" for f in rep["findings"] if f["severity"] == "error"]
    assert errors == [] and rc == 0
    assert "dynamic" in rep["stages"]
    # every group generate wrote was planned for, and its named poses were not found in collision
    planned = set(rep["dynamic"])
    groups = set(json.loads(gen.read_text())["groups"])
    assert groups and groups <= planned
