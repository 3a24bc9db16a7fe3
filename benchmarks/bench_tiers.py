"""Where the collision matrix's sampling time goes: cells per tier and time per tier.

For each robot it computes the matrix (``--jobs 1``, no falsification, hull geometry) three times
in one process: twice plainly for the wall time per sample (the faster of the two: the first also
pays one-time imports), once under ``cProfile`` to split the time
between the engine's tiers (``setup_assist.collision.engine``):

* cells per sample after each tier, from :attr:`Engine.tier_counts` (sphere tier input, after
  spheres, after boxes, narrow phase) over every sample the matrix drew (Always batches included);
* the profile's share of each tier: forward kinematics (``SoaKinematics.forward``), the box
  test (``obb_separated``), the axis cache (``AxisCache.test``), the narrow phase
  (``collide_rel`` calls), and the rest of ``Engine._slices``/``_narrow`` (spheres, the pose
  gathers and products of the box and relative-pose steps, the Python loop of the narrow phase).

Run::

    .venv/bin/python benchmarks/bench_tiers.py                       # panda and talos, 200k samples
    .venv/bin/python benchmarks/bench_tiers.py --robots talos --samples 300000
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time

from setup_assist import corpus
from setup_assist.collision import CollisionOptions, compute_collision_matrix
from setup_assist.collision import engine as engine_mod
from setup_assist.model import LoadOptions, load_robot

_PARTS = (
    ("FK", ("fk.py", "forward")),
    ("boxes (SAT)", ("soa3.py", "obb_separated")),
    ("axis cache", ("axiscache.py", "test")),
    ("narrow phase", ("backends.py", "collide_rel")),
)


def _matrix(model, samples: int, engines: list | None = None):
    opts = CollisionOptions(
        samples=samples, seed=0, jobs=1, falsify=False, default_hide_limit=None, decision_geometry=None
    )
    if engines is None:
        return compute_collision_matrix(model, opts)
    orig = engine_mod.Engine.__init__

    def init(self, *a, **k):
        orig(self, *a, **k)
        engines.append(self)

    engine_mod.Engine.__init__ = init
    try:
        return compute_collision_matrix(model, opts)
    finally:
        engine_mod.Engine.__init__ = orig


def _cum(stats: pstats.Stats, file_end: str, func: str) -> float:
    return sum(v[3] for (f, _l, name), v in stats.stats.items() if f.endswith(file_end) and name == func)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="panda,talos", help="comma-separated corpus robots")
    ap.add_argument("--samples", type=int, default=200_000)
    args = ap.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} (1 min); cores: {os.cpu_count()}; samples: {args.samples:,}; jobs 1")
    rows = []
    for name in args.robots.split(","):
        r = corpus.locate(name)
        model = load_robot(str(r.urdf), LoadOptions(package_paths=r.package_paths))
        wall = float("inf")
        for _ in range(2):  # the first call also pays one-time imports and set-up
            t = time.perf_counter()
            cm = _matrix(model, args.samples)
            wall = min(wall, time.perf_counter() - t)
        drawn = args.samples + cm.always_samples
        engines: list = []
        prof = cProfile.Profile()
        prof.enable()
        _matrix(model, args.samples, engines)
        prof.disable()
        st = pstats.Stats(prof)
        total = _cum(st, "engine.py", "_slices")
        eng = engines[0]
        per = eng.tier_counts / max(drawn, 1)
        shares = [_cum(st, f, fn) for _label, (f, fn) in _PARTS]
        rows.append((name, wall / args.samples * 1e6, per, shares, total))
    print("\n| robot | µs per sample | shape pairs | after spheres | after boxes | narrow phase |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, us, per, _s, _t in rows:
        print(f"| {name} | {us:.1f} | {per[0]:.0f} | {per[1]:.1f} | {per[2]:.2f} | {per[3]:.3f} |")
    labels = [label for label, _ in _PARTS]
    print("\nshare of the profiled sampling time (`Engine._slices`, cumulative):\n")
    print("| robot | " + " | ".join(labels) + " | rest (spheres, pose gathers, loops) |")
    print("|---|" + "---:|" * (len(labels) + 1))
    for name, _us, _per, shares, total in rows:
        cells = [f"{100 * s / total:.0f} %" for s in shares]
        print(f"| {name} | " + " | ".join(cells) + f" | {100 * (total - sum(shares)) / total:.0f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
