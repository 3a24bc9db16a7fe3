"""Model stage benchmark: load time and batch-FK cost per sample vs yourdfpy, same run.

Run: ``.venv/bin/python benchmarks/bench_model.py`` (or ``./dev bench``). Prints a table.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np
from _timing import best_of

from setup_assist import corpus
from setup_assist.model import Kinematics, LoadOptions, load_robot

REPO = Path(__file__).resolve().parents[1]


def bench(name: str, path: Path, opts: LoadOptions, n: int) -> dict:
    load_s = best_of(lambda: load_robot(path, opts), repeat=2)
    model = load_robot(path, opts)
    kin = Kinematics.from_model(model)
    b = model.bounds
    q = np.random.default_rng(0).uniform(b[:, 0], b[:, 1], size=(n, len(b)))
    fk_s = best_of(lambda: kin.forward(q), 3)
    import yourdfpy

    u = yourdfpy.URDF.load(io.BytesIO(model.urdf_xml.encode()), load_meshes=False, build_collision_scene_graph=False)
    m = min(n, 200)
    jv = kin.joint_values(q[:m])

    def ydp():
        for i in range(m):
            u.update_cfg(dict(zip(kin.joint_names, jv[i])))
            for ln in model.link_names:
                u.get_transform(ln, model.root_link)

    ydp_s = best_of(ydp, repeat=1)
    return {
        "robot": name,
        "links": len(model.links),
        "dof": len(b),
        "load_s": load_s,
        "fk_us": fk_s / n * 1e6,
        "ydp_us": ydp_s / m * 1e6,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10000)
    a = ap.parse_args()
    rows = [bench("demo_arm (xacro)", REPO / "robots/demo_arm/urdf/demo_arm.urdf.xacro", LoadOptions(), a.samples)]
    if corpus.find_share():
        for name in ("panda", "talos", "tiago"):
            r = corpus.locate(name)
            rows.append(bench(name, r.urdf, LoadOptions(package_paths=r.package_paths), a.samples))
    print(f"\nModel stage: load + batch FK ({a.samples} samples; yourdfpy FK per sample as baseline)")
    print(f"{'robot':<18}{'links':>6}{'dof':>5}{'load [s]':>10}{'FK [us/sample]':>16}{'yourdfpy [us/sample]':>22}{'speed-up':>10}")
    for r in rows:
        print(
            f"{r['robot']:<18}{r['links']:>6}{r['dof']:>5}{r['load_s']:>10.3f}{r['fk_us']:>16.2f}{r['ydp_us']:>22.0f}"
            f"{r['ydp_us'] / r['fk_us']:>9.0f}x"
        )


if __name__ == "__main__":
    main()
