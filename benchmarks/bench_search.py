"""Cost per evaluation of the targeted search, this checkout against a baseline checkout.

For each robot: the Never candidates of plain sampling (``--samples``, seed 0, hulls, no
falsification), then the collision stage's falsification of exactly those pairs
(:func:`~setup_assist.collision.search.falsify.falsify_pairs`, its defaults: 32 restarts,
``jobs=1``) in a fresh process per run, alternating this checkout and ``--baseline DIR`` (a
second worktree, put first on ``PYTHONPATH``). Prints per run the evaluations, the CPU and wall
time of the search alone, the CPU time per evaluation, and a digest of every pair's result:
the digests must be equal (the search's decisions are not allowed to change), the times say
what a change saved. CPU time is the figure to quote on a shared machine (wall time moves with
the load, printed).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_search.py --baseline ../wt-base [--robots panda,tiago]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent


def _worker(robot: str, samples: int, step: int) -> None:
    from setup_assist import corpus
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.collision.search.falsify import falsify_pairs
    from setup_assist.executors import single_threaded_blas
    from setup_assist.model import LoadOptions, load_robot

    r = corpus.locate(robot)
    model = load_robot(str(r.urdf), LoadOptions(package_paths=(str(r.share),)))
    with single_threaded_blas():
        cm = compute_collision_matrix(model, CollisionOptions(samples=samples, falsify=False, jobs=1))
        pairs = sorted((p.link1, p.link2) for p in cm.pairs if p.reason == "Never")[::step]
        t0, c0 = time.perf_counter(), time.process_time()
        out = falsify_pairs(model, pairs, seed=0)
        t1, c1 = time.perf_counter(), time.process_time()
    evals = sum(o.evaluations for o in out)
    digest = hashlib.sha256(repr(out).encode()).hexdigest()[:16]
    res = dict(
        pairs=len(pairs),
        falsified=sum(o.collides for o in out),
        evaluations=evals,
        cpu=c1 - c0,
        wall=t1 - t0,
        digest=digest,
        origin=str(Path(sys.modules["setup_assist"].__file__).parent.parent),
    )
    print(json.dumps(res))


def _run(checkout: Path, robot: str, samples: int, step: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout))
    argv = [sys.executable, str(Path(__file__).resolve()), "--worker", robot, "--samples", str(samples)]
    out = subprocess.run(argv + ["--step", str(step)], capture_output=True, text=True, env=env, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    if Path(res["origin"]).resolve() != checkout.resolve():
        raise SystemExit(f"{checkout}: the run imported setup_assist from {res['origin']}")
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="panda,talos,tiago")
    ap.add_argument("--samples", type=int, default=20_000, help="samples for the Never candidates")
    ap.add_argument("--step", type=int, default=1, help="search every STEP-th candidate only (faster runs)")
    ap.add_argument("--reps", type=int, default=2, help="runs per checkout (alternating; best CPU is kept)")
    ap.add_argument("--baseline", default=None, help="a checkout of the code to compare against")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        _worker(a.worker, a.samples, a.step)
        return 0
    sides = [("this", HERE)] + ([("baseline", Path(a.baseline).resolve())] if a.baseline else [])
    print(f"load average at start: {os.getloadavg()[0]:.2f}\n")
    print(
        "| robot | checkout | candidates | falsified | evaluations | search CPU [s] | wall [s] | CPU/eval [us] | digest |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for robot in a.robots.split(","):
        best: dict[str, dict] = {}
        for _ in range(max(1, a.reps)):
            for name, path in sides:
                r = _run(path, robot, a.samples, a.step)
                if name not in best or r["cpu"] < best[name]["cpu"]:
                    best[name] = r
        for name, _ in sides:
            r = best[name]
            per = 1e6 * r["cpu"] / max(1, r["evaluations"])
            print(
                f"| {robot} | {name} | {r['pairs']} | {r['falsified']} | {r['evaluations']:,} | {r['cpu']:.2f} "
                f"| {r['wall']:.2f} | {per:.1f} | {r['digest']} |"
            )
        if a.baseline:
            t, b = best["this"], best["baseline"]
            same = "same results" if t["digest"] == b["digest"] else "RESULTS DIFFER"
            print(
                f"| {robot} | this / baseline | | | | {t['cpu'] / b['cpu']:.3f} | {t['wall'] / b['wall']:.3f} | | {same} |"
            )
    print(f"\nload average at end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
