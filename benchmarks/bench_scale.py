"""Benchmark of sampling at scale: wall time and peak memory per executor, and Dask scaling.

For each case (panda at 10^6 and 10^7 samples, talos_reduced at 10^5 and 10^6) it runs the
collision matrix, each in a fresh process:

* ``local``: the default executor, forked worker processes (``--jobs 2``);
* ``dask-1`` / ``dask-2``: a ``distributed.LocalCluster`` of 1 or 2 worker processes (one thread
  each, loopback) started before the clock starts (a user's cluster is already running);
* ``dask-2-warm``: the same cluster of 2 after one untimed run of the same computation: the
  second ``collisions`` on a warm cluster (the workers keep the contexts, docs/scale.md);
* ``baseline`` (with ``--baseline DIR``): the local executor of another checkout (e.g. the
  lead's ``/work/main`` before this change), measured in the same run so figures compare;
  ``--baseline-executors dask-2,dask-2-warm`` adds that checkout's ``base/dask-2`` etc. too.

Wall time is the matrix computation alone (model loading excluded), and of it the sampling
(until the last progress call; the rest is the post-pass: the targeted search of the Never
candidates and the mesh re-check of Default/Always); CPU time is that of every
process doing it (client, pool workers or Dask workers), which the machine's load hardly
changes; peak memory is the largest process's maximum RSS (the client, a pool worker, or a
Dask worker). It prints a
markdown table and the ratios the issue asks for (memory at the larger count vs the smaller;
Dask 1 worker vs 2; Dask 2 workers vs local).

Run::

    .venv/bin/python benchmarks/bench_scale.py                         # every case
    .venv/bin/python benchmarks/bench_scale.py --quick                 # 10x fewer samples
    .venv/bin/python benchmarks/bench_scale.py --baseline /work/main   # plus the old code, same run
    .venv/bin/python benchmarks/bench_scale.py --cases panda:1000000 --executors local,dask-2 \
        --baseline /work/main --baseline-executors dask-2                # old and new Dask, interleaved
    .venv/bin/python benchmarks/bench_scale.py --reps 3                # fastest of 3 runs per case
    .venv/bin/python benchmarks/bench_scale.py --cases talos:100000 --executors local,dask-2,dask-2-warm
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CASES = (("panda", 1_000_000), ("panda", 10_000_000), ("talos", 100_000), ("talos", 1_000_000))
EXECUTORS = ("local", "dask-1", "dask-2", "dask-2-warm")

_CHILD = r"""
import json, os, resource, sys, time
robot, samples, executor, seed = sys.argv[1], int(sys.argv[2]), sys.argv[3], 0
from setup_assist import corpus
from setup_assist.model import LoadOptions, load_robot
from setup_assist.collision import CollisionOptions, compute_collision_matrix
r = corpus.locate(robot)
model = load_robot(str(r.urdf), LoadOptions(package_paths=r.package_paths))
worker_rss = 0
if executor.startswith("dask"):
    from distributed import Client, LocalCluster
    from setup_assist.executors import DaskExecutor
    n = int(executor.split("-")[1])  # dask-2 / dask-2-warm
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=":0", silence_logs=40)
    client = Client(cluster)
    opts = CollisionOptions(samples=samples, seed=seed, executor=DaskExecutor(client))
else:
    opts = CollisionOptions(samples=samples, seed=seed, jobs=2)
def _usage():
    import resource
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_maxrss, ru.ru_utime + ru.ru_stime
if executor.endswith("-warm"):  # a first run on the same cluster (untimed): the measured one is the second
    compute_collision_matrix(model, opts)
worker_cpu0 = 0.0
if executor.startswith("dask"):
    worker_cpu0 = sum(c for _, c in client.run(_usage).values())
sampled = []
def _progress(done, total):  # its last call marks the end of sampling (the post-pass follows)
    sampled[:] = [time.perf_counter()]
c0 = time.process_time()
t = time.perf_counter()
cm = compute_collision_matrix(model, opts, _progress)
wall = time.perf_counter() - t
sampling = sampled[0] - t
cpu = time.process_time() - c0
client_cpu = cpu
if executor.startswith("dask"):
    use = client.run(_usage)
    worker_rss = max(r for r, _ in use.values())
    cpu += sum(c for _, c in use.values()) - worker_cpu0
    client.close(); cluster.close()
else:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu += ru.ru_utime + ru.ru_stime
me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
d = cm.to_json(); d.pop("elapsed_s")
import hashlib
acm = sorted((p.link1, p.link2, p.reason) for p in cm.pairs)
print("RESULT " + json.dumps({"wall": wall, "sampling": sampling, "cpu": cpu, "client_cpu": client_cpu, "peak_kb": max(me, kids, worker_rss), "client_kb": me,
      "counts": cm.counts(), "digest": hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12],
      "acm": hashlib.sha256(json.dumps(acm).encode()).hexdigest()[:12]}))
"""


def run_one(robot: str, samples: int, executor: str, checkout: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout))
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, robot, str(samples), executor],
        capture_output=True,
        text=True,
        env=env,
        cwd=str(checkout),
    )
    total = time.perf_counter() - t
    line = next((x for x in out.stdout.splitlines() if x.startswith("RESULT ")), None)
    if out.returncode != 0 or line is None:
        raise RuntimeError(f"{robot} {samples} {executor} failed:\n{out.stderr[-3000:]}")
    res = json.loads(line[len("RESULT ") :])
    res["process_s"] = total
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="10x fewer samples (a smoke run)")
    ap.add_argument("--baseline", type=Path, help="another checkout to measure with the local executor too")
    ap.add_argument(
        "--baseline-executors", default="", help="with --baseline: its executors besides local (base/EXEC rows)"
    )
    ap.add_argument("--only", choices=("panda", "talos"), help="one robot only")
    ap.add_argument("--cases", help="comma-separated ROBOT:SAMPLES instead of the default cases (e.g. talos:100000)")
    ap.add_argument(
        "--reps", type=int, default=1, help="runs per case; the table shows the fastest (this machine may be shared)"
    )
    ap.add_argument("--executors", default=",".join(EXECUTORS), help=f"comma-separated subset of {','.join(EXECUTORS)}")
    args = ap.parse_args()
    print(
        f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} (1, 5, 15 min); cores: {os.cpu_count()}"
    )
    chosen = [(c.split(":")[0], int(c.split(":")[1])) for c in args.cases.split(",")] if args.cases else CASES
    cases = [(r, n // 10 if args.quick else n) for r, n in chosen if not args.only or r == args.only]
    execs = [e for e in args.executors.split(",") if e in EXECUTORS] + (["baseline"] if args.baseline else [])
    if args.baseline:
        execs += [f"base/{e}" for e in args.baseline_executors.split(",") if e in EXECUTORS and e != "local"]
    rows: dict[tuple[str, int, str], dict] = {}
    print(f"\nbest of {args.reps} run(s) per case (wall time); CPU and memory of that run")
    print(
        "\n| robot | samples | executor | wall [s] | of which sampling [s] | CPU [s] (all processes) "
        "| of which this process [s] | peak RSS [MB] | JSON digest | ACM digest |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---|---|")
    for robot, n in cases:
        for _rep in range(args.reps):  # executors interleaved: a burst of load hits each one alike
            for ex in execs:
                base = ex == "baseline" or ex.startswith("base/")
                checkout = args.baseline if base else REPO
                res = run_one(robot, n, "local" if ex == "baseline" else ex.removeprefix("base/"), checkout)
                best = rows.get((robot, n, ex))
                if best is not None and res["digest"] != best["digest"]:
                    raise RuntimeError(f"{robot} {n} {ex}: a repetition gave another result")
                if best is None or res["wall"] < best["wall"]:
                    rows[(robot, n, ex)] = res
        for ex in execs:
            res = rows[(robot, n, ex)]
            print(
                f"| {robot} | {n:,} | {ex} | {res['wall']:.1f} | {res['sampling']:.1f} | {res['cpu']:.1f} "
                f"| {res.get('client_cpu', float('nan')):.1f} | {res['peak_kb'] / 1024:.0f} "
                f"| {res['digest']} | {res['acm']} |",
                flush=True,
            )
    print("\n| ratio | value |")
    print("|---|---:|")
    for robot in dict.fromkeys(r for r, _ in cases):
        ns = sorted(n for r, n in cases if r == robot)
        lo, hi = ns[0], ns[-1]
        for ex in execs:
            a, b = rows[(robot, lo, ex)], rows[(robot, hi, ex)]
            print(f"| {robot} {ex}: peak memory at {hi:,} / at {lo:,} | {b['peak_kb'] / a['peak_kb']:.2f} |")
        for n in ns:
            r = {ex: rows[(robot, n, ex)] for ex in execs}
            if "dask-1" in r and "dask-2" in r:
                print(
                    f"| {robot} {n:,}: dask-1 wall / dask-2 wall (speed-up of 2 workers) | {r['dask-1']['wall'] / r['dask-2']['wall']:.2f} |"
                )
            if "dask-2" in r and "local" in r:
                print(f"| {robot} {n:,}: dask-2 wall / local wall | {r['dask-2']['wall'] / r['local']['wall']:.2f} |")
                print(
                    f"| {robot} {n:,}: dask-2 CPU / local CPU (overhead, load-independent) | {r['dask-2']['cpu'] / r['local']['cpu']:.2f} |"
                )
            if "dask-2-warm" in r and "local" in r:
                w, loc = r["dask-2-warm"], r["local"]
                print(f"| {robot} {n:,}: dask-2-warm wall / local wall | {w['wall'] / loc['wall']:.2f} |")
                print(f"| {robot} {n:,}: dask-2-warm CPU / local CPU | {w['cpu'] / loc['cpu']:.2f} |")
            if "dask-2-warm" in r and "dask-2" in r:
                w, cold = r["dask-2-warm"], r["dask-2"]
                print(
                    f"| {robot} {n:,}: dask-2-warm wall / dask-2 wall (second run vs first) | {w['wall'] / cold['wall']:.2f} |"
                )
            for ex in [e for e in r if e.startswith("base/") and e[5:] in r]:
                print(f"| {robot} {n:,}: {ex[5:]} wall / {ex} wall | {r[ex[5:]]['wall'] / r[ex]['wall']:.2f} |")
                print(f"| {robot} {n:,}: {ex[5:]} CPU / {ex} CPU | {r[ex[5:]]['cpu'] / r[ex]['cpu']:.2f} |")
            if "baseline" in r and "local" in r:
                print(
                    f"| {robot} {n:,}: local wall / baseline wall | {r['local']['wall'] / r['baseline']['wall']:.2f} |"
                )
                print(f"| {robot} {n:,}: local CPU / baseline CPU | {r['local']['cpu'] / r['baseline']['cpu']:.2f} |")
                print(
                    f"| {robot} {n:,}: local peak / baseline peak | {r['local']['peak_kb'] / r['baseline']['peak_kb']:.2f} |"
                )
            same = len({x["digest"] for ex, x in r.items() if ex != "baseline" and not ex.startswith("base/")}) == 1
            print(f"| {robot} {n:,}: identical JSON across executors | {'yes' if same else 'NO'} |")
            if "baseline" in r:
                same = len({x["acm"] for x in r.values()}) == 1
                print(f"| {robot} {n:,}: same ACM as the baseline | {'yes' if same else 'NO'} |")
    print(f"\nload after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
