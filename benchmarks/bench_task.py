"""Benchmark of the pick-and-place task: example-robot-data's panda, a table and a 4 cm box.

The package is ``setup-assist generate``'s for the panda with the poses ``ready``, ``open`` and
``close`` (the spec below); the box stands on the table at (0.45, -0.15) and is placed 30 cm
away, as in tests/runtime/test_task.py. The task is solved once per seed (the seed drives IK
restarts and OMPL); ``--jitter`` also moves the box by up to 3 cm and turns it by up to 45 deg,
seeded. Prints the success rate, the median and p90 planning time of the whole task (package
loading excluded; every collision checker of the task's scenes included) and of each stage.

    .venv/bin/python benchmarks/bench_task.py [--seeds 20] [--jitter] [--package PKG --package-path SHARE]

Target (issue 22): >= 19/20 solved, median whole task <= 2 s on the 2-core machine.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

SPEC = """named_poses:
  ready: {group: arm, joints: {panda_joint2: -0.785, panda_joint4: -2.356, panda_joint6: 1.571, panda_joint7: 0.785}}
  open: {group: gripper, joints: {panda_finger_joint1: 0.04}}
  close: {group: gripper, joints: {panda_finger_joint1: 0.0}}
"""


def _package(args, tmp: Path) -> tuple[Path, tuple[str, ...]]:
    from setup_assist import corpus

    r = corpus.locate("panda")
    if args.package:
        return Path(args.package), tuple(args.package_path) or r.package_paths
    spec = tmp / "spec.yaml"
    spec.write_text(SPEC)
    out = tmp / "panda_moveit_config"
    cmd = [sys.executable, "-m", "setup_assist", "generate", str(r.urdf), "--package-path", str(r.share), "-o", str(out), "--spec", str(spec), "-q"]
    subprocess.run(cmd, check=True)
    return out, r.package_paths


def _world(rng, jitter: bool):
    from setup_assist.runtime.scene import SceneObject, pose_matrix

    dx, dy, yaw = (rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(-np.pi / 4, np.pi / 4)) if jitter else (0.0, 0.0, 0.0)
    table = SceneObject("table", "box", (0.6, 1.0, 0.04), pose_matrix([0.5, 0, 0.2], [0, 0, 0, 1]))
    box = SceneObject("box", "box", (0.04, 0.04, 0.04), pose_matrix([0.45 + dx, -0.15 + dy, 0.24], [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)]))
    return [table, box], (0.45 + dx, 0.15 + dy, 0.24)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--jitter", action="store_true", help="move and turn the box a little per seed")
    ap.add_argument("--package")
    ap.add_argument("--package-path", action="append", default=[])
    args = ap.parse_args(argv)

    from setup_assist.runtime import PackageOptions, load_planning_model
    from setup_assist.runtime.task import STAGES, TaskSpec, solve_task

    with tempfile.TemporaryDirectory() as td:
        pkg, paths = _package(args, Path(td))
        pm = load_planning_model(pkg, PackageOptions(package_paths=paths))
        totals, per_stage, fails, other = [], {n: [] for n, _ in STAGES}, [], []
        for seed in range(args.seeds):
            world, place = _world(np.random.default_rng(seed), args.jitter)
            spec = TaskSpec(pick="box", place=place, start="ready", seed=seed)
            sol = solve_task(pm, spec, world)
            if not sol.success:
                fails.append((seed, sol.failure.summary().splitlines()[0]))
                continue
            totals.append(sol.time_s)
            for s in sol.stages:
                per_stage[s.name].append(s.time_s)
            other.append(sol.time_s - sum(s.time_s for s in sol.stages))
    n_ok = len(totals)
    print(f"panda pick and place, {args.seeds} seeds{' (box jittered)' if args.jitter else ''}: {n_ok}/{args.seeds} solved")
    for seed, why in fails:
        print(f"  seed {seed}: {why}")
    if totals:
        print(f"{'':36s} {'median':>9s} {'p90':>9s}")
        print(f"{'whole task':36s} {np.median(totals) * 1000:8.1f}ms {np.percentile(totals, 90) * 1000:8.1f}ms")
        for name, ts in [*per_stage.items(), ("(rejected grasps, checker builds)", other)]:
            if ts:
                print(f"  {name:34s} {np.median(ts) * 1000:8.1f}ms {np.percentile(ts, 90) * 1000:8.1f}ms")
    return 0 if n_ok >= args.seeds - args.seeds // 20 else 1


if __name__ == "__main__":
    raise SystemExit(main())
