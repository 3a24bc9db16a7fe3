"""The corpus digest: one sha256 per output of benchmarks/corpus_never.py, and one over them all.

For every robot of the corpus (``corpus_never.robots()``: example-robot-data robots with collision
meshes, and the bundled demo arm), in a fresh process each, at the defaults corpus_never uses:

- ``generate ROBOT -o PKG``: the SRDF it writes;
- ``collisions ROBOT --json``: the per-pair JSON (witnesses included), ``elapsed_s`` dropped;

and for panda and tiago (``--audit``) ``audit ROBOT PKG/config/ROBOT.srdf --json``, its
``timing`` dropped and the temporary directory in ``srdf`` replaced by ``<tmp>``. The audit runs
with ``--budget-s 100000``: at its default 60 s budget the targeted search has a per-pair time
cap too (about 0.5 s for tiago's 1,044 entries), which a loaded machine hits on a few pairs, so
those pairs' results depend on the load (the report then says so, ``audit-budget``); without a
cap that binds, the audit is a function of its inputs.

Run it before and after a change that must not change outputs; the lines must be identical::

    PYTHONPATH=. .venv/bin/python benchmarks/corpus_digest.py [--robots panda,z1] [--jobs 2]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from corpus_never import REPO, robots, run  # noqa: E402

AUDITED = ("panda", "tiago")
#: [s] the audit's time cap: never reached, so the search is bounded by restarts and iterations only
AUDIT_BUDGET_S = 100_000


def _canon(doc: dict, tmp: Path) -> bytes:
    """Sorted-key JSON of ``doc`` without its timing keys, the temporary directory replaced by ``<tmp>``."""
    doc = dict(doc)
    doc.pop("elapsed_s", None)
    doc.pop("timing", None)
    text = json.dumps(doc, sort_keys=True, indent=1)
    return text.replace(str(tmp), "<tmp>").encode()


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default=None, help="comma-separated subset (default: the whole corpus)")
    ap.add_argument("--audit", default=",".join(AUDITED), help="robots whose audit JSON is digested")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    sys.path.insert(0, str(REPO))
    audited = set(filter(None, args.audit.split(",")))
    tmp = Path(tempfile.mkdtemp(prefix="corpus_digest_"))
    lines: list[str] = []

    def emit(label: str, data: bytes | None) -> None:
        line = f"{label:40s} {_sha(data) if data is not None else 'MISSING'}"
        lines.append(line)
        print(line, flush=True)

    for name, urdf, pkgs, _ref in robots(args.robots.split(",") if args.robots else None):
        pp = [x for p in pkgs for x in ("--package-path", str(p))]
        pkg = tmp / f"{name}_moveit_config"
        rc, _, err = run(["generate", str(urdf), *pp, "-o", str(pkg), "--force", "-q"])
        srdfs = sorted((pkg / "config").glob("*.srdf")) if (pkg / "config").is_dir() else []
        emit(f"{name} srdf", srdfs[0].read_bytes() if srdfs else None)
        if not srdfs:
            print(f"  generate exit {rc}: {err.strip()[-300:]}", file=sys.stderr)
        cj = tmp / f"{name}_collisions.json"
        run(["collisions", str(urdf), *pp, "--jobs", str(args.jobs), "-q", "--json", str(cj)])
        emit(f"{name} collisions.json", _canon(json.loads(cj.read_text()), tmp) if cj.is_file() else None)
        if name in audited and srdfs:
            aj = tmp / f"{name}_audit.json"
            run(
                ["audit", str(urdf), *pp, str(srdfs[0]), "--jobs", str(args.jobs), "--budget-s", str(AUDIT_BUDGET_S)]
                + ["-q", "--json", str(aj)]
            )
            emit(f"{name} audit.json", _canon(json.loads(aj.read_text()), tmp) if aj.is_file() else None)
    print(f"{'overall':40s} {_sha(chr(10).join(lines).encode())}")
    return 0 if all("MISSING" not in ln for ln in lines) else 1


if __name__ == "__main__":
    sys.exit(main())
