"""Costs of hostile-sized inputs: world objects in the checker, YAML loading, alias bombs.

1. Checker with N world spheres, first single-configuration query (what ``plan`` pays before
   planning): pinocchio's fast path (thresholds lifted) against the vectorized engine (the
   path taken above ``PIN_MAX_GEOMETRIES``), for N = 250, 500, 1000, 2000.
2. Loading a scene YAML of N objects: ``yaml.safe_load`` (pure-Python parser) against
   ``readers.load_yaml`` (limits pass + libyaml compose + safe construct).
3. An alias bomb of 1 KB: ``readers.load_yaml`` refusing it, against ``yaml.safe_load`` of a
   small version (the full one is not run: it would take gigabytes).

    python benchmarks/bench_hostile.py
    python benchmarks/bench_hostile.py --sizes 250 500 1000

Times are medians of ``--repeat`` runs in one process; ratios compare runs of the same
invocation. The load average is printed since the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
from _timing import median_of


def _arm(tmp: Path):
    from setup_assist.model import load_robot

    links = ['<link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>']
    joints = []
    for i in range(3):
        links.append(
            f'<link name="l{i}"><collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision></link>'
        )
        joints.append(
            f'<joint name="j{i}" type="revolute"><parent link="{"base" if i == 0 else f"l{i - 1}"}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 0.1"/><axis xyz="0 {i % 2} {1 - i % 2}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
    p = tmp / "arm.urdf"
    p.write_text('<robot name="arm">' + "".join(links + joints) + "</robot>")
    return load_robot(p)


def _spheres(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        p = rng.uniform(-3, 3, 3)
        if np.linalg.norm(p) >= 0.6:
            out.append(p)
    return out


def bench_checker(model, sizes, repeat: int) -> None:
    from setup_assist.collision import checker as C

    q = np.zeros((1, len(model.active_joint_names)))
    print("\n1. checker with N world spheres: build + first single-configuration query [s]")
    print(f"{'N':>6} {'pinocchio':>10} {'engine':>10} {'ratio':>7}")
    for n in sizes:
        world = [
            C.WorldObject(f"s{i}", "sphere", (0.02,), np.block([[np.eye(3), p[:, None]], [0, 0, 0, 1]]))
            for i, p in enumerate(_spheres(n))
        ]

        def run(limit: int, world=world) -> None:
            old = C.PIN_MAX_GEOMETRIES, C.PIN_MAX_PAIRS
            C.PIN_MAX_GEOMETRIES, C.PIN_MAX_PAIRS = limit, 10**9 if limit else 0
            try:
                C.build_checker(model, world=world).any_collision(q)
            finally:
                C.PIN_MAX_GEOMETRIES, C.PIN_MAX_PAIRS = old

        t_pin = median_of(lambda: run(10**9), repeat)
        t_eng = median_of(lambda: run(0), repeat)
        print(f"{n:>6} {t_pin:>10.3f} {t_eng:>10.3f} {t_pin / t_eng:>6.1f}x")


def bench_yaml(sizes, repeat: int) -> None:
    import yaml

    from setup_assist.readers import load_yaml

    print("\n2. scene YAML of N objects: load [s]")
    print(f"{'N':>6} {'safe_load':>10} {'load_yaml':>10} {'ratio':>7}")
    for n in sizes:
        text = "".join(
            f"- {{name: s{i}, type: sphere, size: [0.02], pose: [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}]}}\n"
            for i, p in enumerate(_spheres(n))
        )
        t_py = median_of(lambda text=text: yaml.safe_load(text), repeat)
        t_ours = median_of(lambda text=text: load_yaml(text), repeat)
        print(f"{n:>6} {t_py:>10.3f} {t_ours:>10.3f} {t_py / t_ours:>6.1f}x")


def bench_bomb(repeat: int) -> None:
    import yaml

    from setup_assist.readers import YamlLimitError, load_yaml

    def bomb(levels: int) -> str:
        t = 'a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        for k in range(1, levels):
            t += f"a{k}: &a{k} [" + ",".join([f"*a{k - 1}"] * 9) + "]\n"
        return t

    def refuse() -> None:
        try:
            load_yaml(bomb(9))
        except YamlLimitError:
            return
        raise AssertionError("not refused")

    def walk(x) -> int:  # what a consumer does with the data: visit it
        return 1 + (
            sum(walk(v) for v in x)
            if isinstance(x, list)
            else sum(walk(v) for v in x.values())
            if isinstance(x, dict)
            else 0
        )

    small = bomb(6)  # 9**6 = 531,441 strings once expanded
    t_ref = median_of(refuse, repeat)
    t_small = median_of(lambda: walk(yaml.safe_load(small)), 1)
    print("\n3. alias bomb (9 levels of 9, 1 KB)")
    print(f"   load_yaml refuses it in {t_ref * 1e3:.2f} ms;")
    print(f"   safe_load + one walk of a 6-level one (9**6 leaves) takes {t_small:.2f} s ({t_small / t_ref:,.0f}x);")
    print("   the 9-level one expands 729x further (not run).")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[250, 500, 1000, 2000])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as d:
        model = _arm(Path(d))
    bench_checker(model, a.sizes, 1)
    bench_yaml([s * 2 for s in a.sizes], a.repeat)
    bench_bomb(a.repeat)


if __name__ == "__main__":
    main()
