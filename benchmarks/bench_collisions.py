"""Benchmark of ``setup-assist collisions``: speed, memory, a naive baseline, MPLib, agreement.

Prints tables (markdown) for:

0. the falsification overhead: the whole command at its defaults (targeted search of every
   Never candidate) against ``--no-falsify`` (MoveIt's plain sampling), in the same run,
   alternating, best of ``--falsify-reps``: panda, talos, tiago at 100k samples;
1. the whole command, start to finish (a fresh process: imports, loading, Default, Always and
   the main samples), for the panda at 10k and 100k samples and a large robot at 100k, with
   the peak RSS of the largest process;
2. a plain python-fcl pairwise loop (batch FK, then every shape pair of every link pair per
   sample) measured in the same run on a subset of samples and extrapolated, and the ratio;
3. MPLib 0.2.1 (``mplib.urdf_utils.generate_srdf``) in its own venv under /tmp, with
   ``--with-mplib`` (created on first use; skipped gracefully when it cannot be installed);
4. agreement of our disabled pairs with the reference SRDFs of example-robot-data, per robot
   and reason: precision and recall of our pairs with that reason against the reference's.

Run::

    .venv/bin/python benchmarks/bench_collisions.py                 # tables 1, 2, 4
    .venv/bin/python benchmarks/bench_collisions.py --with-mplib    # and MPLib (installs it once)
    .venv/bin/python benchmarks/bench_collisions.py --only-falsify  # table 0 only
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable
MPLIB_VENV = Path("/tmp/setup_assist_bench_mplib")

_WRAP = r"""
import json, resource, subprocess, sys, time
t = time.perf_counter()
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
wall = time.perf_counter() - t
ru = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": r.returncode, "wall": wall, "maxrss_kb": ru.ru_maxrss,
                  "cpu": ru.ru_utime + ru.ru_stime, "err": r.stderr.decode()[-2000:]}))
"""


def run_measured(argv: list[str]) -> dict:
    """Run ``argv`` in a fresh process; wall time, CPU time and peak RSS (largest process)."""
    out = subprocess.run([PY, "-c", _WRAP, *argv], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    if res["rc"] != 0:
        raise RuntimeError(f"{' '.join(argv)} failed: {res['err']}")
    return res


def command(
    robot: str, samples: int, jobs: int, tmp: Path, geometry: str | None = None, extra: tuple[str, ...] = ()
) -> tuple[dict, dict]:
    """Time ``setup-assist collisions`` (this checkout) on an example-robot-data robot; return (measure, report).

    ``geometry`` None = the command's default (Never on hulls, Default/Always on the meshes).
    """
    from setup_assist import corpus

    r = corpus.locate(robot)
    rep = tmp / f"{robot}_{samples}.json"
    argv = [PY, "-m", "setup_assist", "collisions", str(r.urdf), "--package-path", str(r.share)]
    argv += ["--samples", str(samples), "--jobs", str(jobs), "-q", "--json", str(rep), "-o", str(tmp / f"{robot}.srdf")]
    if geometry:
        argv += ["--geometry", geometry]
    m = run_measured(argv + list(extra))
    return m, json.loads(rep.read_text())


def falsify_table(robots: list[str], samples: int, jobs: int, tmp: Path, reps: int) -> None:
    """The whole command with the targeted search (default) against ``--no-falsify``, same run, alternating."""
    print(f"\nfalsification overhead: whole `collisions` command, {samples} samples, jobs {jobs}, best of {reps}:\n")
    print(
        "| robot | Never candidates | falsified | search evaluations | --no-falsify wall [s] | default wall [s] | "
        "ratio (wall) | --no-falsify CPU [s] | default CPU [s] | ratio (CPU) | --falsify-restarts 8: wall, ratio |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for robot in robots:
        best: dict[str, dict] = {}
        rep_on = None
        for _ in range(reps):
            for mode, extra in (("off", ("--no-falsify",)), ("on", ()), ("r8", ("--falsify-restarts", "8"))):
                m, rep = command(robot, samples, jobs, tmp, extra=extra)
                if mode == "on":
                    rep_on = rep
                b = best.setdefault(mode, m)
                best[mode] = {"wall": min(b["wall"], m["wall"]), "cpu": min(b["cpu"], m["cpu"])}
        assert rep_on is not None
        f = rep_on["falsify"]
        cand = rep_on["counts"]["Never"] + f["falsified"]
        off, on = best["off"], best["on"]
        print(
            f"| {robot} | {cand} | {f['falsified']} | {f['evaluations']} | {off['wall']:.2f} | {on['wall']:.2f} | "
            f"{on['wall'] / off['wall']:.2f} | {off['cpu']:.2f} | {on['cpu']:.2f} | {on['cpu'] / off['cpu']:.2f} | "
            f"{best['r8']['wall']:.2f}, {best['r8']['wall'] / off['wall']:.2f} |",
            flush=True,
        )


def fcl_baseline(robot: str, n: int, seed: int = 0) -> tuple[float, float]:
    """(wall, CPU) µs per sample of a plain python-fcl pairwise loop on hulls (batch FK included)."""
    import fcl

    from setup_assist import corpus
    from setup_assist.collision.shapes import robot_shapes
    from setup_assist.model import Kinematics, LoadOptions, load_robot

    r = corpus.locate(robot)
    m = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths))
    shapes, _ = robot_shapes(m, "hull")
    objs = []
    for s in shapes:
        if s.kind == "box":
            g = fcl.Box(*s.size)
        elif s.kind == "sphere":
            g = fcl.Sphere(s.size[0])
        elif s.kind == "cylinder":
            g = fcl.Cylinder(*s.size)
        elif s.kind == "capsule":
            g = fcl.Capsule(*s.size)
        else:
            f = np.asarray(s.faces, dtype=np.int64)
            g = fcl.Convex(np.asarray(s.vertices), len(f), np.hstack([np.full((len(f), 1), 3), f]).ravel())
        objs.append(fcl.CollisionObject(g, fcl.Transform()))
    kin = Kinematics.from_model(m)
    li = {nm: i for i, nm in enumerate(kin.link_names)}
    body = [li[s.body] for s in shapes]
    links = sorted({s.body for s in shapes})
    by = {ln: [i for i, s in enumerate(shapes) if s.body == ln] for ln in links}
    pairs = [(a, b) for i, a in enumerate(links) for b in links[i + 1 :]]
    b = m.bounds
    q = b[:, 0] + (b[:, 1] - b[:, 0]) * np.random.default_rng(seed).random((n, len(b)))
    req = fcl.CollisionRequest()
    t0 = time.perf_counter()
    c0 = time.process_time()
    T = kin.forward(q)
    for k in range(n):
        for s_idx, o in enumerate(objs):
            P = T[k, body[s_idx]] @ shapes[s_idx].origin
            o.setTransform(fcl.Transform(P[:3, :3], P[:3, 3]))
        for a, c in pairs:
            for x in by[a]:
                for y in by[c]:
                    fcl.collide(objs[x], objs[y], req, fcl.CollisionResult())
    return (time.perf_counter() - t0) / n * 1e6, (time.process_time() - c0) / n * 1e6


def ensure_mplib() -> Path | None:
    """The venv's python with mplib 0.2.1, creating it on first use; None if that fails."""
    py = MPLIB_VENV / "bin" / "python"
    if py.exists() and subprocess.run([str(py), "-c", "import mplib"], capture_output=True).returncode == 0:
        return py
    try:
        subprocess.run([sys.executable, "-m", "venv", str(MPLIB_VENV)], check=True, capture_output=True)
        subprocess.run(
            [str(py), "-m", "pip", "install", "-q", "mplib==0.2.1"], check=True, capture_output=True, timeout=900
        )
    except (subprocess.SubprocessError, OSError) as e:
        print(f"(MPLib skipped: cannot create its venv: {e})", file=sys.stderr)
        return None
    return py


_MPLIB = r"""
import json, shutil, sys, time
from pathlib import Path
urdf, share, n, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
t = time.perf_counter()
from mplib.urdf_utils import generate_srdf
p = generate_srdf(urdf, share, num_samples=n)
shutil.copy(p, out)
print(json.dumps({"wall": time.perf_counter() - t}))
"""


def mplib_run(py: Path, robot: str, n: int, tmp: Path) -> tuple[dict, Path]:
    """MPLib's generate_srdf on a copy of the robot's URDF; (measure, SRDF path)."""
    from setup_assist import corpus

    r = corpus.locate(robot)
    d = tmp / f"mplib_{robot}"
    d.mkdir(exist_ok=True)
    urdf = d / r.urdf.name
    shutil.copy(r.urdf, urdf)
    out = tmp / f"{robot}_mplib.srdf"
    keyword = os.path.relpath(r.share, d) + "/"  # MPLib resolves mesh paths relative to the URDF
    m = run_measured([str(py), "-c", _MPLIB, str(urdf), keyword, str(n), str(out)])
    return m, out


def agreement(ours: dict[tuple[str, str], str], ref: dict[tuple[str, str], str | None]) -> list[tuple]:
    """Rows ``(reason, ours, ref, common, precision, recall)``; 'disabled' compares sets only."""
    rows = []
    reasoned = any(r for r in ref.values())
    reasons = ("Adjacent", "Default", "Always", "Never") if reasoned else ()
    for reason in reasons:
        o = {k for k, r in ours.items() if r == reason}
        f = {k for k, r in ref.items() if r == reason}
        rows.append((reason, len(o), len(f), len(o & f), _ratio(len(o & f), len(o)), _ratio(len(o & f), len(f))))
    o, f = set(ours), set(ref)
    rows.append(("disabled", len(o), len(f), len(o & f), _ratio(len(o & f), len(o)), _ratio(len(o & f), len(f))))
    return rows


def _ratio(a: int, b: int) -> str:
    return "-" if b == 0 else f"{a / b:.3f}"


def ref_pairs(model, srdf_path) -> dict[tuple[str, str], str | None]:
    """The reference's disabled pairs whose links both have collision geometry."""
    from setup_assist.srdf import parse_srdf

    geo = set(model.collision_links)
    return {d.key: d.reason for d in parse_srdf(srdf_path).disabled if d.link1 in geo and d.link2 in geo}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--small", type=int, default=10_000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--large", default="talos,tiago", help="large robots, comma-separated (default talos,tiago)")
    ap.add_argument("--baseline-samples", type=int, default=300)
    ap.add_argument("--with-mplib", action="store_true", help="also run MPLib 0.2.1 (own venv under /tmp)")
    ap.add_argument("--mplib-samples", type=int, default=10_000)
    ap.add_argument("--agreement-robots", default="panda,xarm7,a1,anymal_c,ur5,talos")
    ap.add_argument("--agreement-samples", type=int, default=100_000)
    ap.add_argument("--agreement-geometry", default="hull", help="comma-separated geometry modes (default hull)")
    ap.add_argument("--skip-agreement", action="store_true")
    ap.add_argument("--falsify-robots", default="panda,talos,tiago", help="robots of the falsification table")
    ap.add_argument("--falsify-reps", type=int, default=2, help="runs per mode (best is kept)")
    ap.add_argument("--only-falsify", action="store_true", help="only the falsification table")
    args = ap.parse_args()

    sys.path.insert(0, str(REPO))
    os.environ["PYTHONPATH"] = str(REPO)  # the child processes run this checkout
    from setup_assist import corpus
    from setup_assist.model import LoadOptions, load_robot

    tmp = Path(tempfile.mkdtemp(prefix="bench_collisions_"))
    print(
        f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; jobs {args.jobs}; default geometry\n"
    )
    falsify_table([r for r in args.falsify_robots.split(",") if r], args.samples, args.jobs, tmp, args.falsify_reps)
    if args.only_falsify:
        shutil.rmtree(tmp, ignore_errors=True)
        return 0

    # ---- 1. the command ------------------------------------------------------------------
    runs = [("panda", args.small), ("panda", args.samples)] + [(r, args.samples) for r in args.large.split(",") if r]
    print(
        "| robot | links | pairs | samples | command wall [s] | CPU [s] | engine [s] | µs/sample (wall) | peak RSS [MB] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    per_sample, cpu_per_sample, wall_of = {}, {}, {}
    for robot, n in runs:
        m, rep = command(robot, n, args.jobs, tmp)
        us = m["wall"] / n * 1e6
        per_sample[(robot, n)] = us
        cpu_per_sample[(robot, n)] = m["cpu"] / n * 1e6
        wall_of[(robot, n)] = m["wall"]
        print(
            f"| {robot} | {len(rep['links'])} | {len(rep['pairs'])} | {n} | {m['wall']:.2f} | {m['cpu']:.2f} | "
            f"{rep['elapsed_s']:.2f} | {us:.1f} | {m['maxrss_kb'] / 1024:.0f} |"
        )

    # ---- 2. naive baseline -----------------------------------------------------------------
    base, base_cpu = fcl_baseline("panda", args.baseline_samples)
    ours = per_sample[("panda", args.samples)]
    ours_cpu = cpu_per_sample[("panda", args.samples)]
    small, big = wall_of[("panda", args.small)], wall_of[("panda", args.samples)]
    marginal = (big - small) / max(args.samples - args.small, 1) * 1e6
    print(
        f"\nplain python-fcl pairwise loop (panda, hulls, batch FK, all 55 link pairs, 1 process), measured on "
        f"{args.baseline_samples} samples: {base:.0f} µs/sample wall, {base_cpu:.0f} µs CPU → "
        f"{base * args.samples / 1e6:.1f} s for {args.samples} (extrapolated).\n"
        f"ours, panda {args.samples}: whole command {ours:.1f} µs/sample wall (**{base / ours:.0f}×** less), "
        f"{ours_cpu:.1f} µs CPU over all processes (**{base_cpu / ours_cpu:.0f}×** less CPU); "
        f"marginal cost between {args.small} and {args.samples} samples {marginal:.1f} µs/sample wall "
        f"({base / marginal:.0f}×)."
    )

    # ---- 3. MPLib ----------------------------------------------------------------------------
    if args.with_mplib:
        py = ensure_mplib()
        if py is not None:
            m, srdf = mplib_run(py, "panda", args.mplib_samples, tmp)
            r = corpus.locate("panda")
            model = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths))
            from setup_assist.srdf import parse_srdf

            theirs = {d.key: d.reason for d in parse_srdf(srdf).disabled}
            ref = ref_pairs(model, r.srdf)
            geo = set(model.collision_links)
            theirs = {k: v for k, v in theirs.items() if k[0] in geo and k[1] in geo}
            differ = sorted(k for k in set(ref) | set(theirs) if ref.get(k) != theirs.get(k))
            same = f"{len(differ)} pairs differ" + (
                f" ({', '.join('/'.join(k) for k in differ[:4])})" if differ else ""
            )
            us = m["wall"] / args.mplib_samples * 1e6
            print(
                f"\nMPLib 0.2.1 generate_srdf, panda, {args.mplib_samples} samples: {m['wall']:.1f} s wall "
                f"({us:.0f} µs/sample; {us * args.samples / 1e6:.0f} s extrapolated to {args.samples}), "
                f"peak RSS {m['maxrss_kb'] / 1024:.0f} MB; against the reference SRDF: {same}. "
                f"Ours at {args.samples}: {ours:.1f} µs/sample ({us / ours:.0f}× less)."
            )
    # ---- 4. agreement ---------------------------------------------------------------------------
    if not args.skip_agreement:
        from setup_assist.collision import CollisionOptions, compute_collision_matrix

        for geometry in [g for g in args.agreement_geometry.split(",") if g]:
            print(f"\nagreement with the reference SRDFs ({args.agreement_samples} samples, seed 0, {geometry}):\n")
            print("| robot | reason | ours | reference | common | precision | recall |")
            print("|---|---|---|---|---|---|---|")
            for robot in [r for r in args.agreement_robots.split(",") if r]:
                rb = corpus.locate(robot)
                if rb.srdf is None:
                    continue
                model = load_robot(rb.urdf, LoadOptions(package_paths=rb.package_paths))
                opts = CollisionOptions(samples=args.agreement_samples, jobs=args.jobs, geometry=geometry)
                cm = compute_collision_matrix(model, opts)
                ours_d = {(a, b): r for a, b, r in cm.disabled}
                for row in agreement(ours_d, ref_pairs(model, rb.srdf)):
                    print(f"| {robot} | " + " | ".join(str(x) for x in row) + " |", flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
