"""Targeted witness search vs uniform sampling: evaluations (and time) to the first collision.

For rare self-collisions (pairs an SRDF wrongly calls Never), count how many configurations
uniform sampling checks before it first sees the pair collide, and how many distance
evaluations the audit's targeted search (:class:`setup_assist.collision.search.searcher.PairSearcher`)
needs, over several seeds. Uniform sampling uses the collision stage's batch checker (the
cheapest query there is); the targeted search uses the pair's signed distance over the
joints on its kinematic path. Both run on hull geometry, one process, BLAS single-threaded.

    python benchmarks/bench_audit.py                  # default pairs, 20 seeds
    python benchmarks/bench_audit.py --seeds 50 --rate-samples 400000

Prints the uniform collision rate of each pair (measured on ``--rate-samples`` samples),
then a table: median / mean evaluations to the first hit, hit rate within the caps, time per
evaluation and median time to the first hit. Load is shown with ``os.getloadavg()`` since the
machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

#: (robot, link1, link2): rare pairs, found by measuring collision rates (see the docstring).
PAIRS = (
    ("panda", "panda_link2", "panda_link6"),  # ~0.08 % of uniform samples (panda SRDF: enabled)
    ("anymal_c", "LF_FOOT", "RF_KFE"),  # anymal SRDF: Never; audit: unsafe
    ("anymal_c", "LH_KFE", "RH_FOOT"),  # anymal SRDF: Never; audit: unsafe
    ("a1", "FR_thigh", "RL_calf"),  # a1 SRDF: Never; audit: unsafe
)


def _load(name: str):
    from setup_assist import corpus
    from setup_assist.model import LoadOptions, load_robot

    r = corpus.locate(name)
    return load_robot(r.urdf, LoadOptions(package_paths=r.package_paths))


def uniform_rate(checker, bounds: np.ndarray, n: int, seed: int = 12345) -> float:
    """Fraction of ``n`` uniform samples in which pair 0 collides."""
    rng = np.random.default_rng(seed)
    hits, done = 0, 0
    while done < n:
        m = min(20_000, n - done)
        q = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((m, len(bounds)))
        hits += int(checker.collide(q)[:, 0].sum())
        done += m
    return hits / n


def uniform_first_hit(checker, bounds: np.ndarray, seed: int, cap: int, batch: int = 2000) -> int | None:
    """Index (1-based) of the first uniform sample where pair 0 collides, or None within ``cap``."""
    rng = np.random.default_rng(seed)
    done = 0
    while done < cap:
        m = min(batch, cap - done)
        q = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.random((m, len(bounds)))
        hit = checker.collide(q)[:, 0]
        if hit.any():
            return done + int(np.argmax(hit)) + 1
        done += m
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--rate-samples", type=int, default=200_000)
    ap.add_argument("--uniform-cap", type=int, default=200_000, help="uniform samples per seed at most")
    args = ap.parse_args()

    from setup_assist.collision.search import SearchOptions
    from setup_assist.collision.search.checking import make_checker
    from setup_assist.collision.search.searcher import PairSearcher
    from setup_assist.executors import single_threaded_blas

    print(f"load average at start: {os.getloadavg()[0]:.2f} (2 cores)")
    rows = []
    models: dict[str, object] = {}
    with single_threaded_blas():
        for robot, a, b in PAIRS:
            if robot not in models:
                models[robot] = _load(robot)
            m = models[robot]
            pair = [(a, b)]
            chk = make_checker(m, "hull", "coal", pair)
            bounds = m.bounds
            rate = uniform_rate(chk, bounds, args.rate_samples)

            t0 = time.perf_counter()
            u = [uniform_first_hit(chk, bounds, 1000 + s, args.uniform_cap) for s in range(args.seeds)]
            t_u = time.perf_counter() - t0
            u_found = [x for x in u if x is not None]
            n_u = sum(x if x is not None else args.uniform_cap for x in u)

            searcher = PairSearcher(m, pair, chk, chk, SearchOptions(), "hull")
            t0 = time.perf_counter()
            tgt, n_t = [], 0
            for s in range(args.seeds):
                res, _ = searcher._minimize(chk, 0, np.random.default_rng(s), restarts=32, min_depth=0.0, deadline=None)
                n_t += res.evaluations
                tgt.append(res.first_hit_evaluation)
            t_t = time.perf_counter() - t0
            t_found = [x for x in tgt if x is not None]
            rows.append(
                (
                    f"{robot} {a}/{b}",
                    rate,
                    "uniform",
                    u_found,
                    len(u_found) / args.seeds,
                    t_u / n_u * 1e6,
                    (np.median(u_found) if u_found else float("nan")) * t_u / n_u,
                )
            )
            rows.append(
                (
                    "",
                    None,
                    "targeted",
                    t_found,
                    len(t_found) / args.seeds,
                    t_t / n_t * 1e6,
                    (np.median(t_found) if t_found else float("nan")) * t_t / n_t,
                )
            )
            print(f"measured {robot} {a}/{b}: uniform rate {rate:.5f} ({args.rate_samples} samples)", flush=True)

    print()
    print(
        f"{args.seeds} seeds per method; uniform capped at {args.uniform_cap} samples per seed; targeted at 32 restarts"
    )
    head = f"{'pair':36} {'uniform rate':>12} {'method':>9} {'median evals':>12} {'mean evals':>11} {'hit rate':>8} {'us/eval':>8} {'median s':>9}"
    print(head)
    print("-" * len(head))
    for name, rate, method, found, hr, us, med_s in rows:
        med = f"{np.median(found):.0f}" if found else "-"
        mean = f"{np.mean(found):.0f}" if found else "-"
        r = f"{rate:.5f}" if rate is not None else ""
        print(f"{name:36} {r:>12} {method:>9} {med:>12} {mean:>11} {hr:>8.2f} {us:>8.1f} {med_s:>9.4f}")
    print()
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
