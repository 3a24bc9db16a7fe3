"""``generate`` benchmark: what the self-check (load the written package as MoveIt will) costs.

Run: ``.venv/bin/python benchmarks/bench_generate.py [--samples N] [--robots a,b]``. Prints a
table: generate without and with the self-check, best of ``--repeat`` runs each, same run.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from _timing import best_of

from setup_assist import corpus
from setup_assist.emit import GenerateOptions, generate_package
from setup_assist.model import LoadOptions, load_robot

REPO = Path(__file__).resolve().parents[1]


def _robots(names: list[str]):
    for n in names:
        if n == "demo_arm":
            yield n, REPO / "robots/demo_arm/urdf/demo_arm.urdf.xacro", ()
            continue
        try:
            r = corpus.locate(n)
        except FileNotFoundError:
            continue
        yield n, r.urdf, (f"example-robot-data={r.share / 'example-robot-data'}",)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--robots", default="demo_arm,panda,ur5,talos")
    a = ap.parse_args()
    print(f"{'robot':<10} {'links':>5} {'without [s]':>11} {'with [s]':>9} {'self-check':>10} {'ratio':>6}")
    for name, path, pp in _robots(a.robots.split(",")):
        model = load_robot(path, LoadOptions(package_paths=pp))
        with tempfile.TemporaryDirectory() as tmp:

            def run(verify: bool, model=model, i=[0]) -> None:  # noqa: B006 - a fresh directory per run
                i[0] += 1
                opts = GenerateOptions(
                    output_dir=Path(tmp) / f"p{i[0]}", samples=a.samples, jobs=1, timestamp=0, verify=verify
                )
                generate_package(model, opts)

            off = best_of(lambda: run(False), a.repeat)
            on = best_of(lambda: run(True), a.repeat)
        print(f"{name:<10} {len(model.links):>5} {off:>11.2f} {on:>9.2f} {on - off:>10.2f} {on / off:>6.2f}")


if __name__ == "__main__":
    main()
