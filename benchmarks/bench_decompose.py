"""Convex decomposition benchmark: per-mesh time, pieces, volume ratios; cold vs cached; ACM effect.

For each robot: decompose every mesh collision element with an empty cache (cold run), then
again with the cache filled (warm run); print one row per element; then, unless --no-acm,
compute the collision matrix with hull geometry and with the decomposed pieces and list the
pairs that are Never under the pieces but not under the hulls.

    .venv/bin/python benchmarks/bench_decompose.py                      # demo arm + tiago
    .venv/bin/python benchmarks/bench_decompose.py --robots pr2 --samples 20000 --jobs 2 --with-mesh
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from setup_assist import corpus  # noqa: E402
from setup_assist.geometry import DecomposeOptions, decompose_robot  # noqa: E402
from setup_assist.model import LoadOptions, load_robot  # noqa: E402


def load(name: str):
    """The bundled demo arm or an example-robot-data robot."""
    if name == "demo_arm":
        return load_robot(REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro")
    r = corpus.locate(name)
    return load_robot(r.urdf, LoadOptions(package_paths=r.package_paths))


def fmt(x, spec=".3f"):
    return "-" if x is None else format(x, spec)


def table(res) -> str:
    head = (
        "element",
        "faces",
        "method",
        "pieces",
        "verts",
        "hull/orig",
        "union/orig",
        "union/hull",
        "out mm",
        "hull out mm",
        "uncov mm",
        "time s",
    )
    rows = [head]
    for r in res.reports:
        rows.append(
            (
                r.label.removesuffix(":mesh"),
                str(r.faces),
                r.method + ("*" if r.same_as else ""),
                str(r.pieces),
                str(r.vertices),
                fmt(r.hull_ratio),
                fmt(r.union_ratio),
                fmt(r.union_hull_ratio),
                f"{r.outward_max * 1e3:.2f}",
                f"{r.hull_outward_max * 1e3:.2f}",
                f"{r.uncovered_max * 1e3:.2f}",
                f"{r.time_s:.2f}",
            )
        )
    w = [max(len(row[i]) for row in rows) for i in range(len(head))]
    return "\n".join(
        "  ".join(c.ljust(w[i]) if i in (0, 2) else c.rjust(w[i]) for i, c in enumerate(row)) for row in rows
    )


def acm_difference(model, res, samples: int, jobs: int, with_mesh: bool = False) -> None:
    from setup_assist.collision import CollisionOptions, compute_collision_matrix

    t0 = time.perf_counter()
    hull = compute_collision_matrix(model, CollisionOptions(samples=samples, geometry="hull", jobs=jobs))
    t_hull = time.perf_counter() - t0
    t0 = time.perf_counter()
    dec = compute_collision_matrix(
        model, CollisionOptions(samples=samples, geometry="decomposed", jobs=jobs, decomposition=res)
    )
    t_dec = time.perf_counter() - t0
    print(f"\nACM with {samples} samples (seed 0): hull {t_hull:.1f} s, decomposed {t_dec:.1f} s")
    print(f"  counts hull:       {hull.counts()}")
    print(f"  counts decomposed: {dec.counts()}")
    h = {(p.link1, p.link2): p.reason for p in hull.pairs}
    d = {(p.link1, p.link2): p.reason for p in dec.pairs}
    gained = sorted(k for k in d if d[k] == "Never" and h[k] != "Never")
    lost = sorted(k for k in d if h[k] == "Never" and d[k] != "Never")
    other = sorted(k for k in d if d[k] != h[k] and k not in gained and k not in lost)
    print(f"  Never under decomposed geometry but not under hulls: {len(gained)}")
    for a, b in gained:
        print(f"    {a} -- {b}  (hull: {h[(a, b)] or 'enabled'})")
    print(f"  Never under hulls but not under decomposed geometry: {len(lost)}")
    for a, b in lost:
        print(f"    {a} -- {b}  (decomposed: {d[(a, b)] or 'enabled'})")
    if other:
        print(f"  other changes: {len(other)}")
        for a, b in other:
            print(f"    {a} -- {b}  hull: {h[(a, b)] or 'enabled'}  decomposed: {d[(a, b)] or 'enabled'}")
    if with_mesh:
        t0 = time.perf_counter()
        mesh = compute_collision_matrix(model, CollisionOptions(samples=samples, geometry="mesh", jobs=jobs))
        t_mesh = time.perf_counter() - t0
        m = {(p.link1, p.link2): p.reason for p in mesh.pairs}
        differ = sorted(k for k in d if d[k] != m[k])
        print(f"  triangle meshes ({t_mesh:.1f} s): {mesh.counts()}")
        print(f"  pairs where decomposed and mesh geometry disagree: {len(differ)}")
        for a, b in differ:
            print(f"    {a} -- {b}  decomposed: {d[(a, b)] or 'enabled'}  mesh: {m[(a, b)] or 'enabled'}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--robots", default="demo_arm,tiago", help="comma-separated: demo_arm and/or example-robot-data names"
    )
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--threshold", type=float, default=0.05)
    ap.add_argument("--time-budget", type=float, default=120.0)
    ap.add_argument("--samples", type=int, default=20000, help="ACM samples (0 or --no-acm to skip)")
    ap.add_argument("--no-acm", action="store_true")
    ap.add_argument("--with-mesh", action="store_true", help="also compare with the ACM on the triangle meshes")
    args = ap.parse_args(argv)
    for name in args.robots.split(","):
        model = load(name)
        with tempfile.TemporaryDirectory(prefix="bench_decompose_") as cache:
            opts = DecomposeOptions(
                threshold=args.threshold, time_budget_s=args.time_budget, jobs=args.jobs, cache_dir=cache
            )
            t0 = time.perf_counter()
            cold = decompose_robot(model, opts)
            t_cold = time.perf_counter() - t0
            t0 = time.perf_counter()
            warm = decompose_robot(model, opts)
            t_warm = time.perf_counter() - t0
        tot = cold.to_dict()["totals"]
        print(
            f"\n=== {name}: {tot['elements']} mesh elements, jobs={args.jobs}, threshold={args.threshold}, "
            f"budget={args.time_budget:g} s, coacd {cold.coacd_version}"
        )
        print(table(cold))
        print("(* = same mesh as an earlier element, decomposed once)")
        print(
            f"totals: {tot['pieces']} pieces; {tot['decomposed']} decomposed, {tot['convex']} convex, "
            f"{tot['convex_parts']} convex parts, {tot['fallbacks']} fallbacks"
        )
        for r in cold.reports:
            if r.fallback:
                print(f"  fallback {r.label}: {r.fallback}")
        print(
            f"cold run {t_cold:.2f} s; cached run {t_warm:.3f} s ({warm.cache_hits}/{len(warm.reports)} hits, "
            f"{100 * t_warm / t_cold:.1f} % of cold)"
        )
        if not args.no_acm and args.samples > 0:
            try:
                acm_difference(model, cold, args.samples, args.jobs, args.with_mesh)
            except ImportError as e:
                print(f"(no ACM comparison: {e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
