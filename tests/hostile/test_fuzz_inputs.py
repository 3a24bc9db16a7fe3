"""Fuzz: seeded random mutations of real URDFs and SRDFs, run through ``inspect`` and ``collisions``.

A few hundred cases (fixed seed, so the same cases every run), made from the bundled demo arm and
robots of example-robot-data. Each runs in-process in one of two child processes
(``fuzz_child.py``) that have a memory limit (``RLIMIT_AS``) and a per-case alarm. Every case must
end with exit code 0, 1 or 2, print no traceback, not kill its process with a signal, stay within
the time limit, and change nothing in its directory outside its output directory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hostile_helpers import run_in_children
from hostile_mutate import mutate

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
SEED = 14
N_URDF = 240
N_SRDF = 60
CASE_TIMEOUT = 20.0  # s, per case (typical: well under 1 s)
ERD_ROBOTS = ("panda", "ur5", "a1", "solo12")


def _sources(demo_model) -> list[dict]:
    """``{"name", "urdf": bytes, "srdf": bytes | None, "packages": [...], "urdf_path"}`` per robot."""
    out = [
        {
            "name": "demo_arm",
            "urdf": demo_model.urdf_xml.encode("utf-8"),
            "srdf": None,
            "packages": [str(REPO / "robots")],
            "urdf_path": None,
        }
    ]
    from setup_assist import corpus

    if corpus.find_share() is not None:
        for name in ERD_ROBOTS:
            r = corpus.locate(name)
            if r.urdf.is_file():
                out.append(
                    {
                        "name": name,
                        "urdf": r.urdf.read_bytes(),
                        "srdf": r.srdf.read_bytes() if r.srdf and r.srdf.is_file() else None,
                        "packages": list(r.package_paths),
                        "urdf_path": str(r.urdf),
                    }
                )
    return out


def _make_cases(tmp: Path, sources: list[dict]) -> list[dict]:
    cases = []
    with_srdf = [s for s in sources if s["srdf"] is not None and s["urdf_path"]]
    for i in range(N_URDF + N_SRDF):
        rng = np.random.default_rng([SEED, i])
        d = tmp / f"case{i:03d}"
        out = d / "out"
        out.mkdir(parents=True)
        if i < N_URDF or not with_srdf:
            src = sources[int(rng.integers(len(sources)))]
            urdf = d / "robot.urdf"
            urdf.write_bytes(mutate(src["urdf"], rng, d))
            pkg_args = [a for p in src["packages"] for a in ("--package-path", p)]
            if i % 2 == 0:
                argv = ["inspect", str(urdf), *pkg_args, *(["--json"] if i % 4 == 0 else [])]
            else:
                argv = ["collisions", str(urdf), *pkg_args, "--samples", "20", "-q", "-o", str(out / "r.srdf")]
                if i % 6 != 1:  # a third of them falsify too (with 20 samples every pair is a candidate)
                    argv.append("--no-falsify")
            what = f"{src['name']} URDF"
        else:
            src = with_srdf[int(rng.integers(len(with_srdf)))]
            srdf = d / "robot.srdf"
            srdf.write_bytes(mutate(src["srdf"], rng, d))
            pkg_args = [a for p in src["packages"] for a in ("--package-path", p)]
            argv = [
                "collisions", src["urdf_path"], *pkg_args, "--srdf", str(srdf), "--samples", "20", "-q",
                "-o", str(out / "r.srdf"), *(["--no-falsify"] if i % 3 else []),
            ]  # fmt: skip
            what = f"{src['name']} SRDF"
        cases.append(
            {
                "id": f"{i:03d} ({what}, {argv[0]})",
                "dir": str(d),
                "out": str(out),
                "argv": argv,
                "timeout": CASE_TIMEOUT,
            }
        )
    return cases


@pytest.mark.slow
def test_fuzzed_urdfs_and_srdfs_never_crash_hang_or_write_outside(tmp_path, demo_model):
    sources = _sources(demo_model)
    cases = _make_cases(tmp_path, sources)
    assert len(cases) == N_URDF + N_SRDF
    results = run_in_children(cases, tmp_path)
    bad = [
        r
        for r in results
        if r["rc"] not in (0, 1, 2) or r["traceback"] or r["changed"] or (r["seconds"] or 0) > CASE_TIMEOUT
    ]
    report = "\n".join(
        f"case {r['id']}: rc={r['rc']} changed={r['changed']} stderr={r['stderr'][-300:]!r}" for r in bad
    )
    assert not bad, f"{len(bad)} of {len(results)} fuzz cases failed:\n{report}"
    codes = {rc: sum(r["rc"] == rc for r in results) for rc in (0, 1, 2)}
    # the mutations must reach both outcomes: mostly refusals, yet some inputs still load
    assert codes[1] + codes[2] > len(results) // 3 and codes[0] > 10, codes
