"""Package writing benchmark: the guarded writer (confinement, regular-file checks, lock, temp
cleanup) against a bare atomic writer (mkstemp + write + fsync + rename), same files, same run.

Run: ``.venv/bin/python benchmarks/bench_write.py [--repeat N]``. Prints a table; quote the
ratios (the machine may be loaded).
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

from _timing import best_of

REPO = Path(__file__).resolve().parents[1]


def _bare_write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(text.encode("utf-8"))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    from setup_assist.emit import GenerateOptions, generate_package
    from setup_assist.emit.write import write_config
    from setup_assist.model import load_robot

    model = load_robot(REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro")
    work = Path(tempfile.mkdtemp(prefix="bench_write_"))
    try:
        res = generate_package(model, GenerateOptions(output_dir=work / "seed", samples=2000, timestamp=0))
        files, manifest = res.files, {k: v for k, v in res.write.manifest.items() if k not in ("files", "pending_new")}
        n = [0]

        def fresh(kind):
            n[0] += 1
            return work / f"{kind}{n[0]}"

        rows = []
        bare_new = best_of(lambda: _bare_write(fresh("b"), files), args.repeat)
        guarded_new = best_of(lambda: write_config(fresh("g"), files, manifest), args.repeat)
        rows.append(("write a new package", bare_new, guarded_new))
        (work / "bu").mkdir()
        _bare_write(work / "bu", files)
        prev = write_config(work / "gu", files, manifest).manifest
        bare_same = best_of(lambda: _bare_write(work / "bu", files), args.repeat)
        guarded_same = best_of(lambda: write_config(work / "gu", files, manifest, previous=prev), args.repeat)
        rows.append(("rewrite, unchanged (bare rewrites, guarded compares)", bare_same, guarded_same))
        print(f"{len(files)} files, {sum(len(t) for t in files.values()) / 1024:.0f} KiB, best of {args.repeat}")
        print(f"{'case':55s} {'bare ms':>9s} {'guarded ms':>11s} {'ratio':>7s}")
        for name, b, g in rows:
            print(f"{name:55s} {b * 1e3:9.2f} {g * 1e3:11.2f} {g / b:7.2f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
