"""How often ``validate``'s random queries fail on *correct* packages: random pairs vs random-walk goals.

For each package, ``K`` queries of each kind, same seed, same planner (the group's own default),
same planning time:

* ``pairs``: start and goal both uniform random collision-free configurations (the old rule),
  planned once;
* ``walk``: start uniform random collision-free, goal at the end of a collision-free random walk
  from it (:func:`setup_assist.validate.dynamic.random_walk_goals`), with the retry the dynamic
  checks use (another seed, MoveIt's 5 s).

Prints one row per package and kind: queries, failures (by status), mean planning time and the
time the goals cost to pick. Packages: ``setup-assist generate`` for example-robot-data's ur5
(±2π joints) and panda, plus ``--package`` ones (e.g. the real fanuc).

    .venv/bin/python benchmarks/bench_dynamic_queries.py [--queries 20] [--seed 0] [--time 2]
        [--package PKG ...] [--package-path SHARE ...]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np


def _generate(name: str, tmp: Path) -> tuple[Path, tuple[str, ...]]:
    from setup_assist import corpus

    r = corpus.locate(name)
    out = tmp / f"{name}_moveit_config"
    cmd = [sys.executable, "-m", "setup_assist", "generate", str(r.urdf), "--package-path", str(r.share), "-o", str(out), "--samples", "20000", "-q"]
    subprocess.run(cmd, check=True)
    return out, (str(r.share),)


def _run(pkg: Path, paths: tuple[str, ...], args) -> list[tuple]:
    from setup_assist.runtime import PackageOptions, StateValidity, ValidityOptions, load_planning_model
    from setup_assist.runtime.planner import PlanOptions
    from setup_assist.validate.dynamic import _run_one, random_valid_configs, random_walk_goals

    pm = load_planning_model(pkg, PackageOptions(package_paths=paths))
    v = StateValidity(pm, (), ValidityOptions(geometry="mesh"))
    rows = []
    for group, g in pm.groups.items():
        if len(g.variables) < 3:
            continue
        popts = PlanOptions(time=args.time, seed=args.seed)
        rng = np.random.default_rng(args.seed)
        t = time.perf_counter()
        P = random_valid_configs(pm, group, v, 2 * args.queries, rng)
        t_pairs = time.perf_counter() - t
        t = time.perf_counter()
        S = random_valid_configs(pm, group, v, args.queries, np.random.default_rng(args.seed))
        G = random_walk_goals(pm, group, v, S, np.random.default_rng(args.seed + 1))
        t_walk = time.perf_counter() - t
        for kind, pairs, t_pick, retry in (
            ("pairs", [(P[2 * k], P[2 * k + 1]) for k in range(len(P) // 2)], t_pairs, False),
            ("walk", list(zip(S, G, strict=True)), t_walk, True),
        ):
            out = [_run_one(pm, group, a, b, v, popts, kind, "a", "b", retry=retry) for a, b in pairs]
            fails = Counter(o.status for o in out if not o.success)
            dist = np.mean([np.linalg.norm(b[g.indices] - a[g.indices]) for a, b in pairs])
            rows.append(
                (pkg.name, group, kind, len(out), sum(fails.values()), dict(fails), np.mean([o.planning_time_s for o in out]), t_pick, dist)
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time", type=float, default=2.0)
    ap.add_argument("--package", action="append", default=[])
    ap.add_argument("--package-path", action="append", default=[])
    ap.add_argument("--robots", default="ur5,panda", help="example-robot-data robots to generate (comma list)")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        pkgs = [(_generate(r, Path(tmp))) for r in args.robots.split(",") if r]
        pkgs += [(Path(p), tuple(args.package_path)) for p in args.package]
        for pkg, paths in pkgs:
            rows += _run(pkg, paths, args)
    print(f"{'package':34s} {'group':16s} {'kind':6s} {'queries':>7s} {'failed':>6s} {'mean plan s':>11s} {'pick s':>7s} {'mean |dq|':>9s}  failures")
    for pkg, group, kind, n, nf, fails, tp, tpick, dist in rows:
        print(f"{pkg:34s} {group:16s} {kind:6s} {n:7d} {nf:6d} {tp:11.3f} {tpick:7.2f} {dist:9.2f}  {fails or ''}")


if __name__ == "__main__":
    main()
