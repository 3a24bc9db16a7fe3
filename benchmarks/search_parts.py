"""Where a targeted-search evaluation goes: CPU time of each part of the lockstep search, per evaluation.

The falsification of the Never candidates of ``--samples`` samples (as ``bench_search.py``,
``jobs=1``, one process), with ``time.process_time`` around the parts of
:class:`~setup_assist.collision.search.lockstep.Lockstep` (the step's evaluation, its
vectorised kinematics and gradient, the narrow phase, the one-call-per-point fallback) and the
searcher's per-pair mesh checks. "outside the evaluation" is the rest: the optimiser, the
tracker, the coroutines, the rest of each pair's run. The timers cost a little themselves.

    PYTHONPATH=. .venv/bin/python benchmarks/search_parts.py --robot tiago
"""

from __future__ import annotations

import argparse
import time


def _timed(owner, name: str, key: str, acc: dict) -> None:
    f = getattr(owner, name)

    def g(*a, **k):
        t = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[key] = acc.get(key, 0.0) + time.process_time() - t

    setattr(owner, name, g)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="tiago")
    ap.add_argument("--samples", type=int, default=20_000)
    a = ap.parse_args()

    from setup_assist import corpus
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.collision.search import checking, lockstep, searcher
    from setup_assist.collision.search.falsify import falsify_pairs
    from setup_assist.executors import single_threaded_blas
    from setup_assist.model import LoadOptions, load_robot

    r = corpus.locate(a.robot)
    model = load_robot(str(r.urdf), LoadOptions(package_paths=(str(r.share),)))
    acc: dict[str, float] = {}
    _timed(lockstep.Lockstep, "evaluate", "evaluation steps (all below)", acc)
    _timed(lockstep, "forward", "  vectorised path kinematics", acc)
    _timed(lockstep, "gradients", "  vectorised gradient", acc)
    _timed(checking.PairChecker, "distances_link_poses", "  narrow phase (coal + wrappers)", acc)
    _timed(lockstep, "answer", "  one call per point (small steps)", acc)
    _timed(searcher.PairSearcher, "collides_mesh", "mesh collision checks", acc)
    _timed(searcher.PairSearcher, "contact", "mesh contacts", acc)
    with single_threaded_blas():
        cm = compute_collision_matrix(model, CollisionOptions(samples=a.samples, falsify=False, jobs=1))
        pairs = sorted((p.link1, p.link2) for p in cm.pairs if p.reason == "Never")
        c0 = time.process_time()
        out = falsify_pairs(model, pairs, seed=0)
        total = time.process_time() - c0
    ev = sum(o.evaluations for o in out)
    inside = acc.get("evaluation steps (all below)", 0.0) + acc.get("mesh collision checks", 0.0)
    inside += acc.get("mesh contacts", 0.0)
    print(f"{a.robot}: {len(pairs)} candidates, {ev:,} evaluations, search CPU {total:.2f} s")
    print("| part | CPU [s] | per evaluation [us] |")
    print("|---|---|---|")
    order = [
        "evaluation steps (all below)",
        "  vectorised path kinematics",
        "  narrow phase (coal + wrappers)",
        "  vectorised gradient",
        "  one call per point (small steps)",
        "mesh collision checks",
        "mesh contacts",
    ]
    for k, v in [*((k, acc.get(k, 0.0)) for k in order), ("outside the evaluation", total - inside), ("total", total)]:
        print(f"| {k} | {v:.2f} | {v / max(ev, 1) * 1e6:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
