"""Benchmark of the bundled planner runtime: panda free-space planning.

100 random valid start/goal pairs (seeded) for the panda's 7-joint arm group, self-collision
only (no world objects), default planner of the package (RRTConnect). Prints a table with the
median and p90 planning time (OMPL solve + simplification, what MoveIt reports as planning
time), the same for the whole pipeline (+ time parameterization + dense re-check), the success
rate, and what state validity checking costs.

Then, on the same run: TOTG (MoveIt's default time parameterization, numpy) against TOPP-RA on
the very paths the planner returned (trajectory duration and compute time, as ratios), and the
Pilz planners: PTP between the same start/goal pairs and LIN moves of the tip by 10 cm from the
starts (compute time, success, duration).

Last, path simplification behind a 4 cm wall (``--simplify-queries``, 0 skips it): the runtime's
work-bounded simplifier against OMPL's ``simplify`` with a 1 s wall-clock budget (what MoveIt
runs with the planning time left), on the same solutions (same seeds): path length and TOTG
duration as ratios, simplification time, and how many paths came out identical.

The package: ``setup-assist generate`` for example-robot-data's panda when ``--package`` is not
given and generate works; otherwise the hand-made test fixture (tests/runtime/pkgtools.py).

    .venv/bin/python benchmarks/bench_runtime.py [--queries 100] [--seed 0] [--geometry mesh|hull]
        [--package PKG --package-path SHARE] [--pilz-queries 30] [--pilz-scaling 0.3]
        [--simplify-queries 20]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def _package(args, tmp: Path) -> tuple[Path, tuple[str, ...], str]:
    from setup_assist import corpus

    r = corpus.locate("panda")
    if args.package:
        return Path(args.package), tuple(args.package_path) or r.package_paths, "given"
    out = tmp / "panda_moveit_config"
    cmd = [sys.executable, "-m", "setup_assist", "generate", str(r.urdf), "--package-path", str(r.share), "-o", str(out), "--samples", "20000", "-q"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode == 0 and out.is_dir():
        return out, r.package_paths, "generated (setup-assist generate, 20000 samples)"
    sys.path.insert(0, str(REPO / "tests" / "runtime"))
    from pkgtools import write_panda_package

    return write_panda_package(tmp, r.srdf), r.package_paths, f"hand-made fixture (generate failed: {p.stderr.strip()[:120]})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--geometry", default="mesh", choices=("mesh", "hull"))
    ap.add_argument("--group", default="arm")
    ap.add_argument("--package")
    ap.add_argument("--package-path", action="append", default=[])
    ap.add_argument("--pilz-queries", type=int, default=30)
    ap.add_argument("--pilz-scaling", type=float, default=0.3)
    ap.add_argument("--simplify-queries", type=int, default=20)
    args = ap.parse_args(argv)

    from setup_assist.runtime import (
        PackageOptions,
        PlanOptions,
        StateValidity,
        ValidityOptions,
        load_planning_model,
        plan,
    )
    from setup_assist.validate.dynamic import random_valid_configs

    with tempfile.TemporaryDirectory() as td:
        pkg, paths, how = _package(args, Path(td))
        t0 = time.perf_counter()
        pm = load_planning_model(pkg, PackageOptions(package_paths=paths))
        val = StateValidity(pm, (), ValidityOptions(geometry=args.geometry))
        t_load = time.perf_counter() - t0
        group = args.group if args.group in pm.groups else next(iter(pm.groups))
        rng = np.random.default_rng(args.seed)
        Q = random_valid_configs(pm, group, val, 2 * args.queries, rng)
        # validity-check cost, measured apart from planning: single states and batches of 32
        V = Q[: min(len(Q), 64)]
        val.valid(V[:1])  # builds the checker's single-state fast path
        t = time.perf_counter()
        for q in V:
            val.valid(q[None])
        single_us = (time.perf_counter() - t) / len(V) * 1e6
        t = time.perf_counter()
        for _ in range(5):
            val.valid(np.repeat(V[:1], 32, axis=0) + 0.0)
        batch_us = (time.perf_counter() - t) / (5 * 32) * 1e6
        plan_t, total_t, ok, states, batches, dense, paths = [], [], 0, [], [], [], []
        plan(pm, group, Q[0], Q[1], val, PlanOptions(seed=0))  # warm-up (imports, toppra)
        for k in range(args.queries):
            a, b = Q[2 * k], Q[2 * k + 1]
            t = time.perf_counter()
            r = plan(pm, group, a, b, val, PlanOptions(seed=args.seed + k))
            total_t.append(time.perf_counter() - t)
            plan_t.append(r.planning_time_s)
            ok += r.success
            states.append(r.checks["states"])
            batches.append(r.checks["state_batches"])
            dense.append(r.dense_states)
            if r.success:
                paths.append(r.path)
        name = r.planner
        timing_rows = _timing_rows(pm, group, paths, "planned paths")
        poly = _polylines(pm, group, 40, args.seed)
        timing_rows += _timing_rows(pm, group, poly, "random 3-8 waypoint polylines")
        pilz_rows = _pilz_rows(pm, group, val, Q, args)
        simp_rows = _simplify_rows(pm, group, args) if args.simplify_queries > 0 else []
    pt, tt = np.array(plan_t) * 1e3, np.array(total_t) * 1e3
    print(f"package: {how}")
    print(f"robot {pm.model.name}, group {group} ({len(pm.groups[group].variables)} joints), planner {name}, geometry {args.geometry}, "
          f"{len(pm.enabled_pairs)} ACM-enabled pairs; load + checker build {t_load:.2f} s")
    print(f"{args.queries} random valid start/goal pairs, seed {args.seed}, free space (self-collision only)\n")
    print("| metric | median | p90 | max |")
    print("|---|---|---|---|")
    print(f"| planning time (solve + simplify) [ms] | {np.median(pt):.1f} | {np.percentile(pt, 90):.1f} | {pt.max():.1f} |")
    print(f"| whole pipeline (+ time param. + dense re-check) [ms] | {np.median(tt):.1f} | {np.percentile(tt, 90):.1f} | {tt.max():.1f} |")
    print(f"| states validity-checked per query | {np.median(states):.0f} | {np.percentile(states, 90):.0f} | {max(states)} |")
    print(f"| checker calls (batches) per query | {np.median(batches):.0f} | {np.percentile(batches, 90):.0f} | {max(batches)} |")
    print(f"| dense re-check states per query | {np.median(dense):.0f} | {np.percentile(dense, 90):.0f} | {max(dense)} |")
    print(f"\nsuccess rate: {ok}/{args.queries} ({100.0 * ok / args.queries:.0f} %)")
    print(f"validity check cost: {single_us:.0f} us per single state, {batch_us:.1f} us per state in batches of 32")
    target = np.median(pt) <= 20 and np.percentile(pt, 90) <= 50
    print(f"target (median <= 20 ms, p90 <= 50 ms planning time): {'met' if target else 'NOT met'}")
    print(f"\ntime parameterization, same paths and limits x scaling for both ({len(paths)} planned paths, {len(poly)} polylines):\n")
    print("| paths | parameterization | median duration [s] | median compute [ms] | p90 compute [ms] | duration vs TOPP-RA (median ratio) | compute vs TOPP-RA (median ratio) |")
    print("|---|---|---|---|---|---|---|")
    for row in timing_rows:
        print(row)
    print(f"\nPilz (deterministic), scaling {args.pilz_scaling:g}:\n")
    print("| planner | queries | success | median compute [ms] | p90 compute [ms] | median duration [s] | refusals |")
    print("|---|---|---|---|---|---|---|")
    for row in pilz_rows:
        print(row)
    if simp_rows:
        print("\npath simplification behind a wall, same solutions (same seeds):\n")
        for row in simp_rows:
            print(row)
    return 0


def _simplify_rows(pm, group, args) -> list[str]:
    """Work-bounded simplifier (runtime) against OMPL's simplify with a 1 s clock budget."""
    from setup_assist.runtime import PlanOptions, SceneObject, StateValidity, ValidityOptions, plan
    from setup_assist.runtime import planner as planner_mod
    from setup_assist.runtime.scene import pose_matrix
    from setup_assist.runtime.simplify import SimplifyOutcome, simplify_path
    from setup_assist.validate.dynamic import random_valid_configs

    wall = SceneObject("wall", "box", (0.5, 0.04, 0.5), pose_matrix((0.55, 0.0, 0.45), (0, 0, 0, 1)))
    val = StateValidity(pm, [wall], ValidityOptions(geometry=args.geometry))
    rng = np.random.default_rng(args.seed + 2)
    ran: list = []

    def new(si, path, cap, **kw):
        ran.append(1)
        return simplify_path(si, path, cap, **kw)

    def legacy(si, path, cap, **kw):
        import ompl.geometric as og

        ran.append(1)
        og.PathSimplifier(si).simplify(path, 1.0, True)
        return SimplifyOutcome(1, True, False, True, cap)

    def length(W):
        return float(np.sum(np.linalg.norm(np.diff(W, axis=0), axis=1)))

    rows: dict[str, list] = {"new": [], "legacy": []}
    saved = planner_mod.simplify_path
    tries = 0
    try:
        while len(rows["new"]) < args.simplify_queries and tries < 20 * args.simplify_queries:
            tries += 1
            a, b = random_valid_configs(pm, group, val, 2, rng)
            out = {}
            for name, fn in (("new", new), ("legacy", legacy)):
                ran.clear()
                planner_mod.simplify_path = fn
                r = plan(pm, group, a, b, val, PlanOptions(seed=tries))
                out[name] = (r, bool(ran))
            if not all(r.success and used for r, used in out.values()):
                continue  # straight line free, or a failed plan: nothing to compare
            for name, (r, _) in out.items():
                rows[name].append((length(r.path), r.trajectory.duration, r.timings["simplify"], r.path))
    finally:
        planner_mod.simplify_path = saved
    if not rows["new"]:
        return ["no query needed simplification"]
    n_, o_ = rows["new"], rows["legacy"]
    same = sum(np.array_equal(x[3], y[3]) for x, y in zip(n_, o_))
    lr = np.array([x[0] / y[0] for x, y in zip(n_, o_)])
    dr = np.array([x[1] / y[1] for x, y in zip(n_, o_)])
    tn, to = np.array([x[2] for x in n_]) * 1e3, np.array([x[2] for x in o_]) * 1e3
    return [
        f"{len(n_)} queries that needed simplification ({tries} drawn); identical paths: {same}/{len(n_)}",
        "",
        "| metric | median | min | max |",
        "|---|---|---|---|",
        f"| path length, work-bounded / OMPL 1 s budget | {np.median(lr):.4f} | {lr.min():.4f} | {lr.max():.4f} |",
        f"| TOTG duration, work-bounded / OMPL 1 s budget | {np.median(dr):.4f} | {dr.min():.4f} | {dr.max():.4f} |",
        f"| simplification time [ms], work-bounded | {np.median(tn):.1f} | {tn.min():.1f} | {tn.max():.1f} |",
        f"| simplification time [ms], OMPL 1 s budget | {np.median(to):.1f} | {to.min():.1f} | {to.max():.1f} |",
    ]


def _polylines(pm, group, n, seed) -> list:
    """Random polylines inside the joint bounds (3 to 8 waypoints), for paths with corners."""
    g = pm.group(group)
    lo, hi = pm.limits.position[g.indices, 0], pm.limits.position[g.indices, 1]
    rng = np.random.default_rng(seed + 1)
    return [rng.uniform(lo, hi, (int(rng.integers(3, 9)), len(g.indices))) for _ in range(n)]


def _timing_rows(pm, group, paths, label) -> list[str]:
    from setup_assist.runtime.timing import time_parameterize
    from setup_assist.runtime.totg import totg

    g = pm.group(group)
    lim = pm.limits
    v, a = lim.velocity[g.indices], lim.acceleration[g.indices]
    kw = {"velocity_scaling": lim.velocity_scaling, "acceleration_scaling": lim.acceleration_scaling}
    res = {"TOTG": ([], []), "TOPP-RA": ([], [])}
    for W in paths:
        for name, fn in (("TOTG", lambda W: totg(W, g.variables, v, a, **kw)), ("TOPP-RA", lambda W: time_parameterize(W, g.variables, v, a, resample_dt=0.1, **kw))):
            t = time.perf_counter()
            tr = fn(W)
            res[name][1].append(time.perf_counter() - t)
            res[name][0].append(tr.duration)
    base_d, base_c = np.array(res["TOPP-RA"][0]), np.array(res["TOPP-RA"][1])
    rows = []
    for name, (d, c) in res.items():
        d, c = np.array(d), np.array(c)
        if not len(d):
            continue
        rows.append(
            f"| {label} | {name} | {np.median(d):.3f} | {np.median(c) * 1e3:.1f} | {np.percentile(c, 90) * 1e3:.1f} | "
            f"{np.median(d / base_d):.3f} | {np.median(c / base_c):.3f} |"
        )
    return rows


def _pilz_rows(pm, group, val, Q, args) -> list[str]:
    from setup_assist.runtime.ik import TipJacobian
    from setup_assist.runtime.pilz import PilzRequest, plan_pilz

    n = min(args.pilz_queries, len(Q) // 2)
    sc = args.pilz_scaling
    tj = TipJacobian(pm, group)
    rng = np.random.default_rng(args.seed)
    rows = []
    for planner in ("PTP", "LIN"):
        times, durs, ok, why = [], [], 0, {}
        for k in range(n):
            a, b = Q[2 * k], Q[2 * k + 1]
            if planner == "PTP":
                req = PilzRequest("PTP", goal_q=b, velocity_scaling=sc, acceleration_scaling=sc)
            else:
                T = tj.pose_and_jacobian(a[None])[0][0].copy()
                d = rng.normal(size=3)
                T[:3, 3] += 0.1 * d / np.linalg.norm(d)
                req = PilzRequest("LIN", goal_pose=T, velocity_scaling=sc, acceleration_scaling=sc)
            t = time.perf_counter()
            r = plan_pilz(pm, group, a, req, val)
            times.append(time.perf_counter() - t)
            if r.success:
                ok += 1
                durs.append(r.trajectory.duration)
            else:
                why[r.status] = why.get(r.status, 0) + 1
        c = np.array(times) * 1e3
        rows.append(
            f"| {planner} | {n} | {ok}/{n} | {np.median(c):.1f} | {np.percentile(c, 90):.1f} | "
            f"{np.median(durs) if durs else float('nan'):.3f} | {', '.join(f'{k} {v}' for k, v in sorted(why.items())) or '-'} |"
        )
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
