"""Never means never, on the corpus: ``generate`` at defaults, then ``audit`` of the SRDF it wrote.

For every robot of example-robot-data with collision meshes (and the bundled demo arm), in a
fresh process each:

1. ``setup-assist generate ROBOT -o PKG --json`` at its defaults (100,000 samples, seed 0,
   falsification on, Default/Always on the meshes, Default pairs that collide in 1-50 % of
   random configurations kept enabled, the start state moved off a colliding default state),
   and ``setup-assist collisions`` at the same defaults for the per-pair JSON (checked to give
   the same ACM);
2. ``setup-assist audit PKG --json`` at its defaults (10,000 samples, 32 restarts per pair);

and prints one table row per robot: Never written, Never falsified (kept enabled by the targeted
search), Default written / kept enabled by the policy / hull-only, whether the start state
(home) was moved, the audit's unsafe Never count (must be 0), and the times. Then, per robot with a reference SRDF (example-robot-data's;
panda also against moveit_resources' panda_moveit_config), every pair whose disabled reason
differs from the reference, with the reason our JSON gives for it.

Run::

    PYTHONPATH=. .venv/bin/python benchmarks/corpus_never.py [--robots panda,z1] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PY = sys.executable
MOVEIT_PANDA = Path("/work/shared/realpkgs/moveit_resources/panda_moveit_config/config/panda.srdf")


def run(argv: list[str]) -> tuple[int, float, str]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    t = time.perf_counter()
    r = subprocess.run([PY, "-m", "setup_assist", *argv], capture_output=True, text=True, env=env)
    return r.returncode, time.perf_counter() - t, r.stderr[-3000:]


def has_meshes(model) -> bool:
    return any(el.kind == "mesh" for ln in model.links for el in ln.collisions)


def robots(names: list[str] | None):
    """``(name, urdf, package paths, reference SRDF or None)`` of the corpus."""
    from setup_assist import corpus
    from setup_assist.model import LoadOptions, load_robot

    out = [("demo_arm", REPO / "robots/demo_arm/urdf/demo_arm.urdf.xacro", (), None)]
    for name in corpus.ROBOTS:
        try:
            r = corpus.locate(name)
        except FileNotFoundError:
            continue
        if not r.urdf.is_file():
            continue
        m = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths, load_meshes=False))
        if not has_meshes(m):
            continue
        out.append((name, r.urdf, r.package_paths, r.srdf))
    return [x for x in out if names is None or x[0] in names]


def differences(ours: dict, ref: dict, geo: set) -> list[tuple[str, str, str | None, str | None]]:
    """``(link1, link2, ours, reference)`` for pairs of links with geometry whose disable reason differs."""
    keys = sorted(k for k in set(ours) | set(ref) if k[0] in geo and k[1] in geo)
    return [(a, b, ours.get((a, b)), ref.get((a, b))) for a, b in keys if ours.get((a, b)) != ref.get((a, b))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=None, help="comma-separated subset (default: every robot with meshes)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", metavar="DIR", help="keep the packages and reports here")
    ap.add_argument("--reuse", action="store_true", help="with --keep: reuse the reports already there")
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    from setup_assist.errors import SrdfError
    from setup_assist.model import LoadOptions, load_robot
    from setup_assist.srdf import parse_srdf

    tmp = Path(args.keep or tempfile.mkdtemp(prefix="corpus_never_"))
    tmp.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; jobs {args.jobs}\n")
    print(
        "| robot | pairs | Never written | Never falsified | Default written | Default kept enabled | "
        "hull-only kept enabled | home moved | audit unsafe Never | audit hides_collisions | generate [s] | audit [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    diffs = []
    for name, urdf, pkgs, ref in robots(args.robots.split(",") if args.robots else None):
        pkg = tmp / f"{name}_moveit_config"
        gen_json, aud_json = tmp / f"{name}_generate.json", tmp / f"{name}_audit.json"
        pp = [x for p in pkgs for x in ("--package-path", str(p))]
        rc, t_gen, err = (
            (0, float("nan"), "")
            if args.reuse and gen_json.is_file()
            else run(["generate", str(urdf), *pp, "-o", str(pkg), "--force", "-q", "--json", str(gen_json)])
        )
        if rc not in (0, 1) or not gen_json.is_file():
            print(f"| {name} | generate failed (exit {rc}): {err.strip().splitlines()[-1] if err.strip() else ''} |")
            continue
        srdf = next((pkg / "config").glob("*.srdf"))
        rc_a, t_aud, err_a = (
            (0, float("nan"), "")
            if args.reuse and aud_json.is_file()
            else run(["audit", str(urdf), *pp, str(srdf), "--jobs", str(args.jobs), "-q", "--json", str(aud_json)])
        )

        aud = json.loads(aud_json.read_text()) if aud_json.is_file() else None
        cm = _matrix(tmp / f"{name}_collisions.json", urdf, pp, args.jobs, args.reuse)
        pairs = cm["pairs"]
        same = {(p["link1"], p["link2"]): p["reason"] for p in pairs if p["reason"]} == {
            d.key: d.reason for d in parse_srdf(srdf).disabled
        }
        if not same:
            print(f"| {name} | (the generated SRDF's ACM differs from `collisions` at the same defaults) |")
        notes = [p.get("note") for p in pairs]
        unsafe_never = (
            sum(1 for e in aud["entries"] if e["verdict"] == "unsafe" and e["reason"] == "Never") if aud else "?"
        )
        hides = sum(1 for e in aud["entries"] if e["verdict"] == "hides_collisions") if aud else "?"
        print(
            f"| {name} | {len(pairs)} | {cm['counts']['Never']} | {notes.count('falsified')} | "
            f"{cm['counts']['Default']} | {_kept(pairs)} | "
            f"{notes.count('hull_default_only') + notes.count('hull_always_only')} | {_moved(gen_json)} | "
            f"{unsafe_never} | {hides} | "
            f"{t_gen:.1f} | {t_aud:.1f} |",
            flush=True,
        )
        model = load_robot(urdf, LoadOptions(package_paths=pkgs, load_meshes=False))
        geo = set(model.collision_links)
        ours = {d.key: d.reason for d in parse_srdf(srdf).disabled}
        by = {(p["link1"], p["link2"]): p for p in pairs}
        refs = [("example-robot-data", ref)] if ref else []
        if name == "panda" and MOVEIT_PANDA.is_file():
            refs.append(("moveit_resources", MOVEIT_PANDA))
        for label, path in refs:
            note = ""
            try:
                theirs = {d.key: d.reason for d in parse_srdf(path).disabled}
            except SrdfError as e:  # srdfdom skips a bad element and reads on: so do we, for the ACM
                theirs, note = _lenient_acm(path), f" (reference read leniently: {e.message})"
            reasonless = not any(theirs.values())
            mine = {k: ("disabled" if reasonless else r) for k, r in ours.items()}
            if reasonless:
                theirs = dict.fromkeys(theirs, "disabled")
                label += " (no reasons: compared as disabled sets)"
            label += note
            for a, b, o, t in differences(mine, theirs, geo):
                p = by.get((a, b), {})
                why = p.get("note") or ("collided in sampling" if o is None and p.get("collisions") else "")
                diffs.append((name, label, a, b, o, t, why, p))
    print("\nreasons that differ from the reference SRDFs (pairs whose links both have collision geometry):\n")
    print("| robot | reference | ours | reference | why (our JSON) | pairs | examples |")
    print("|---|---|---|---|---|---|---|")
    groups: dict[tuple, list] = {}
    for name, label, a, b, o, t, why, p in diffs:
        extra = ""
        if p.get("mesh_samples"):
            extra = f"{p['mesh_collisions']}/{p['mesh_samples']} on the meshes"
        elif p.get("collisions"):
            extra = f"{p['collisions']}/{p['samples']} samples"
        groups.setdefault((name, label, o or "enabled", t or "enabled", why), []).append(
            f"{a}/{b}" + (f" ({extra})" if extra else "")
        )
    for (name, label, o, t, why), items in groups.items():
        ex = ", ".join(items[:4]) + (" ..." if len(items) > 4 else "")
        print(f"| {name} | {label} | {o} | {t} | {why or '-'} | {len(items)} | {ex} |")
    return 0


def _lenient_acm(path: Path) -> dict:
    """``disable_collisions`` of an SRDF our strict reader refuses (read as srdfdom would: skip, go on)."""
    from lxml import etree

    root = etree.parse(str(path)).getroot()
    out = {}
    for el in root.iter("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        if a and b:
            out[(a, b) if a < b else (b, a)] = el.get("reason")
    return out


def _kept(pairs: list[dict]) -> str:
    """Default pairs kept enabled because they collide on the meshes in 1-50 % of samples."""
    h = [p for p in pairs if p.get("note") == "default_hides_collisions"]
    return str(len(h)) + (
        " (" + ", ".join(f"{p['link1']}/{p['link2']} {p['mesh_fraction']:.1%}" for p in h) + ")" if h else ""
    )


def _moved(gen_json: Path) -> str:
    """The joints generate moved off a colliding default state (``home-pose-moved``), or ``-``."""
    for d in json.loads(gen_json.read_text()).get("diagnostics", []):
        if d.get("code") == "home-pose-moved":
            return "yes: " + d["message"].split("found instead: ")[-1].split(". Give")[0]
    return "-"


def _matrix(path: Path, urdf: Path, pp: list[str], jobs: int, reuse: bool) -> dict:
    """The per-pair report of ``collisions`` at generate's defaults (the same seeded computation:
    generate's JSON has counts only); the caller checks that both wrote the same ACM."""
    if reuse and path.is_file():
        return json.loads(path.read_text())
    run(["collisions", str(urdf), *pp, "--jobs", str(jobs), "-q", "--json", str(path)])
    return json.loads(path.read_text())


if __name__ == "__main__":
    sys.exit(main())
