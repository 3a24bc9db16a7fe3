"""Golden files: the bundled robot's package, byte for byte.

The package is generated with 2000 samples, seed 0 and a fixed timestamp (see conftest.py).
After an intended change to the output (a template, a default, the ACM sampler), review the
diff and accept it with::

    UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/emit/test_emit_golden.py
"""

from __future__ import annotations

import difflib
import json
import os
import shutil
from pathlib import Path

from emit_helpers import SAMPLES, TIMESTAMP, read_tree

from setup_assist import __version__
from setup_assist.emit import MANIFEST_NAME
from setup_assist.fileio import sha256_bytes

GOLDEN = Path(__file__).resolve().parent / "golden" / "demo_arm_moveit_config"


def test_demo_arm_package_matches_golden(demo_pkg):
    pkg, _ = demo_pkg
    got = read_tree(pkg)
    got.pop(MANIFEST_NAME)  # machine-specific (absolute input paths, library versions): checked below
    if os.environ.get("UPDATE_GOLDEN"):
        shutil.rmtree(GOLDEN, ignore_errors=True)
        for rel, data in got.items():
            (GOLDEN / rel).parent.mkdir(parents=True, exist_ok=True)
            (GOLDEN / rel).write_bytes(data)
    want = read_tree(GOLDEN)
    assert sorted(got) == sorted(want), "file set differs from the golden package"
    diffs = []
    for rel in sorted(want):
        if got[rel] != want[rel]:
            diffs += difflib.unified_diff(
                want[rel].decode().splitlines(),
                got[rel].decode().splitlines(),
                f"golden/{rel}",
                f"generated/{rel}",
                lineterm="",
            )
    assert not diffs, "generated package differs from tests/emit/golden (UPDATE_GOLDEN=1 to accept):\n" + "\n".join(
        diffs[:200]
    )


def test_manifest_records_inputs_options_and_every_file(demo_pkg, demo_xacro):
    pkg, _ = demo_pkg
    m = json.loads((pkg / MANIFEST_NAME).read_text())
    assert m["tool"] == {"name": "setup-assist", "version": __version__}
    assert {"numpy", "coal", "jinja2", "xacro"} <= set(m["libraries"])
    assert m["generated_timestamp"] == TIMESTAMP and m["ros_distro"] == "jazzy"
    assert m["inputs"]["robot"]["path"] == "package://demo_arm_description/urdf/demo_arm.urdf.xacro"  # no machine path
    assert len(m["inputs"]["robot"]["urdf_sha256"]) == 64 and m["inputs"]["robot"]["collision_meshes"]
    assert m["acm"]["samples"] == SAMPLES and m["acm"]["seed"] == 0 and m["acm"]["geometry"] == "hull"
    files = {
        p.relative_to(pkg).as_posix(): sha256_bytes(p.read_bytes())
        for p in pkg.rglob("*")
        if p.is_file() and p.name != MANIFEST_NAME
    }
    assert m["files"] == files
    assert set(m["srdf_generated"]) == {"groups", "group_states", "end_effectors", "virtual_joints", "passive_joints"}
