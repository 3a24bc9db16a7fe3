"""Peak memory of the collision matrix on long chains: sliced evaluation against unsliced.

For chains of N links (cylinders, alternating revolute axes, ±3 rad; ``tests/hostile``'s chain),
each run is a fresh subprocess computing the matrix (``--samples``, ``--jobs 1``, no
falsification), and its peak RSS (``VmHWM``: ``ru_maxrss`` would include the forking parent) is printed with the time and the pair count:

* ``sliced``: the engine as shipped (:attr:`Engine.SLICE_CELLS` cells per slice);
* ``unsliced``: the same code with the slice and block limits lifted, i.e. every active pair on
  a whole chunk of samples at once, as before the engine sliced its batches.

The last column is the estimate :func:`setup_assist.collision.budget.estimate_bytes` gives, so
the table checks the law the up-front refusal uses.

    python benchmarks/bench_memory.py
    python benchmarks/bench_memory.py --sizes 100 200 500 --samples 2000 --unsliced-max 500

The load average is printed since the machine may be shared; compare columns of one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

_CHILD = r"""
import json, resource, sys, time
from setup_assist.collision.engine import Engine
from setup_assist.collision.matrix import CollisionOptions, compute_collision_matrix
from setup_assist.model import load_robot
def hwm():  # this process's peak RSS [kB]; ru_maxrss would count the forking parent
    return int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM:")).split()[1])
urdf, samples, unsliced = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
if unsliced:
    Engine.SLICE_CELLS = Engine.BLOCK_CELLS = 1 << 62
m = load_robot(urdf)
base = hwm()
t = time.perf_counter()
cm = compute_collision_matrix(m, CollisionOptions(samples=samples, jobs=1, falsify=False))
dt = time.perf_counter() - t
peak = hwm()
print(json.dumps({"pairs": len(cm.pairs), "seconds": dt, "peak_kb": peak, "loaded_kb": base,
                  "enabled": sum(1 for p in cm.pairs if p.reason is None)}))
"""


def chain_urdf(n: int) -> str:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "hostile"))
    from hostile_helpers import chain_urdf as make

    return make(n, 3.0)


def run(urdf: Path, samples: int, unsliced: bool) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(urdf), str(samples), "1" if unsliced else "0"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 200, 500, 1000])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--unsliced-max", type=int, default=500, help="largest chain also run unsliced (memory!)")
    a = ap.parse_args()
    from setup_assist.collision.budget import estimate_bytes
    from setup_assist.collision.matrix import CHUNK

    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; {a.samples} samples, --jobs 1")
    print(
        f"{'links':>6} {'pairs':>9} {'enabled':>8} {'sliced MB':>10} {'s':>7} {'unsliced MB':>12} {'s':>7} "
        f"{'ratio':>6} {'estimate MB':>12}"
    )
    with tempfile.TemporaryDirectory() as d:
        for n in a.sizes:
            urdf = Path(d) / f"chain{n}.urdf"
            urdf.write_text(chain_urdf(n))
            s = run(urdf, a.samples, False)
            u = run(urdf, a.samples, True) if n <= a.unsliced_max else None
            est = estimate_bytes(s["pairs"], min(a.samples, CHUNK), 1, n_dof=n, n_links=n + 1) / 2**20
            um = (
                f"{u['peak_kb'] / 1024:12.0f} {u['seconds']:7.1f} {u['peak_kb'] / s['peak_kb']:5.1f}x"
                if u
                else (f"{'-':>12} {'-':>7} {'-':>6}")
            )
            print(
                f"{n + 1:>6} {s['pairs']:>9,} {s['enabled']:>8,} {s['peak_kb'] / 1024:10.0f} {s['seconds']:7.1f} "
                f"{um} {est:12.0f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
