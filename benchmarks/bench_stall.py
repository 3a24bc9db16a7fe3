"""The targeted search's stall rule: the same collisions found, for fewer evaluations?

A restart of the search (:func:`setup_assist.collision.search.minimize.minimize_signed_distance`) that sits
in a local minimum, collision-free, used to spend every one of its ``max_iter`` iterations on
sub-millimetre changes. The stall rule ends it after ``stall`` iterations without a gain of
``stall_tol``. This benchmark checks that the rule costs no safety, on the data it is for:

1. for every robot of example-robot-data with collision meshes (and the bundled demo arm), the
   Never candidates of plain sampling (``collisions --no-falsify`` at its defaults: 100,000
   samples, seed 0, hulls);
2. the collision stage's falsification of those candidates (32 restarts, the defaults) with the
   rule off (``stall=None``: every restart runs to ``max_iter``) and at each ``--stall`` value;

and prints per robot and value the pairs found colliding, the evaluations and the CPU time,
and every pair whose verdict differs from the rule-off run. A value that finds fewer collisions
anywhere is not safe as a default. One process, BLAS single-threaded, ``jobs=1``; the machine
load is printed (CPU time is less sensitive to it than wall time).

    PYTHONPATH=. .venv/bin/python benchmarks/bench_stall.py [--stall 10,7] [--robots panda,tiago]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def candidates(model, samples: int) -> list[tuple[str, str]]:
    """Never pairs of plain sampling (no falsification) at the collision stage's defaults."""
    from setup_assist.collision import CollisionOptions, compute_collision_matrix

    cm = compute_collision_matrix(model, CollisionOptions(samples=samples, falsify=False, jobs=1))
    return sorted((p.link1, p.link2) for p in cm.pairs if p.reason == "Never")


def main() -> int:
    import corpus_never

    from setup_assist.collision.search import minimize as search
    from setup_assist.collision.search.falsify import falsify_pairs
    from setup_assist.model import LoadOptions, load_robot

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stall", default=f"{search.STALL_ITERATIONS}", help="comma-separated stall values to compare")
    ap.add_argument("--robots", default=None, help="comma-separated subset (default: every robot with meshes)")
    ap.add_argument("--samples", type=int, default=100_000)
    args = ap.parse_args()
    values: list[int | None] = [None] + [int(v) for v in args.stall.split(",") if v]
    names = args.robots.split(",") if args.robots else None
    print(f"load average at start: {os.getloadavg()[0]:.2f}\n")
    print(
        "| robot | Never candidates | stall | found colliding | evaluations | CPU [s] | vs off: evaluations, CPU | differs |"
    )
    print("|---|---|---|---|---|---|---|---|")
    total: dict[int | None, list[float]] = {v: [0, 0, 0.0] for v in values}
    defaults = dict(search.minimize_signed_distance.__kwdefaults__)
    try:
        for name, urdf, pp, _ in corpus_never.robots(names):
            model = load_robot(urdf, LoadOptions(package_paths=pp))
            pairs = candidates(model, args.samples)
            base: tuple[set, int, float] | None = None
            for v in values:
                # a new dict (not an in-place edit): CPython caches a function's defaults per version
                search.minimize_signed_distance.__kwdefaults__ = {**defaults, "stall": v}
                t = time.process_time()
                res = falsify_pairs(model, pairs, jobs=1)
                cpu = time.process_time() - t
                hit = {(r.link1, r.link2) for r in res if r.collides}
                ev = sum(r.evaluations for r in res)
                total[v][0] += len(hit)
                total[v][1] += ev
                total[v][2] += cpu
                if base is None:
                    base = (hit, ev, cpu)
                diff = sorted(base[0] ^ hit)
                rel = f"{ev / max(base[1], 1):.2f}, {cpu / max(base[2], 1e-9):.2f}"
                print(
                    f"| {name} | {len(pairs)} | {'off' if v is None else v} | {len(hit)} | {ev} | {cpu:.2f} | {rel} | "
                    f"{', '.join(f'{a}/{b}' for a, b in diff) or '-'} |",
                    flush=True,
                )
    finally:
        search.minimize_signed_distance.__kwdefaults__ = defaults
    print("\n| stall | found colliding (all robots) | evaluations | CPU [s] |")
    print("|---|---|---|---|")
    for v, (h, ev, cpu) in total.items():
        print(f"| {'off' if v is None else v} | {int(h)} | {int(ev)} | {cpu:.1f} |")
    return 0


if __name__ == "__main__":
    from setup_assist.executors import single_threaded_blas

    with single_threaded_blas():
        sys.exit(main())
