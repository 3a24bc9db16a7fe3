"""``setup-assist batch``: run the pipeline over a fleet of robots listed in a manifest."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import emit_json, show_progress
from setup_assist.executors import add_executor_arguments, executor_from_args

NAME = "batch"
HELP = "generate/validate/audit/report every robot of a fleet manifest; incremental; JUnit + HTML index for CI"
EXAMPLES = """\
  setup-assist batch fleet.yaml -o out/fleet                  # every robot, stages from the manifest
  setup-assist batch fleet.yaml -o out/fleet                  # again: unchanged robots are skipped
  setup-assist batch fleet.yaml -o out/fleet --only arm_long --force
  setup-assist batch fleet.yaml -o out/fleet --executor dask --scheduler tcp://10.0.0.5:8786
  setup-assist batch fleet.yaml -o out/fleet --json - -q      # summary as JSON on stdout
  setup-assist batch fleet.yaml -o out/fleet --format github --sarif fleet.sarif   # annotations + code scanning
exit codes: 0 every robot passed, 1 some robot failed (or a bad manifest: 2), 3 an internal error
manifest format and CI recipes: docs/scale.md
"""


def _pos_int(s: str) -> int:
    v = int(s)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``batch``'s options."""
    parser.add_argument("manifest", metavar="MANIFEST.yaml", help="the fleet: robots, defaults, stages (docs/scale.md)")
    parser.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="output directory (everything goes under it)"
    )
    parser.add_argument(
        "--force", action="store_true", help="re-run unchanged robots and overwrite edited package files"
    )
    parser.add_argument("--only", action="append", default=[], metavar="NAME", help="run only this robot (repeatable)")
    parser.add_argument("--json", metavar="SUMMARY", help="also write the summary JSON here ('-' for stdout)")
    g = parser.add_argument_group("execution")
    g.add_argument(
        "--jobs", "-j", type=_pos_int, default=None, metavar="J", help="local worker processes (default: all cores)"
    )
    add_executor_arguments(g)
    from setup_assist.commands._common import add_ci_arguments  # --format github, --sarif (issue 25)

    add_ci_arguments(parser.add_argument_group("CI"))


def run(args: argparse.Namespace) -> int:
    """Run the fleet; exit 0 all ok, 1 some robot failed, 3 some internal error."""
    from pathlib import Path

    from setup_assist.batch import BatchOptions, load_manifest, run_batch
    from setup_assist.batch.outputs import summary
    from setup_assist.errors import UsageError
    from setup_assist.progress import progress_bar

    manifest = load_manifest(args.manifest)
    unknown = sorted(set(args.only) - {r.name for r in manifest.robots})
    if unknown:
        raise UsageError(f"--only names no robot of the manifest: {', '.join(unknown)}")
    executor = executor_from_args(args)
    quiet = args.quiet or args.json == "-"

    def line(res, i: int, n: int) -> None:
        if quiet:
            return
        note = " (unchanged, skipped)" if res.skipped else ""
        msg = f": {res.message}" if res.message and res.status != "ok" else ""
        print(f"[{i}/{n}] {res.name}: {res.status}{note}{msg}", file=sys.stderr)

    opts = BatchOptions(
        output=Path(args.output), executor=executor, jobs=args.jobs, force=args.force, only=tuple(args.only)
    )
    with executor, progress_bar("robots", enabled=show_progress(args) and not quiet, unit="robot") as cb:
        results = run_batch(manifest, opts, on_progress=cb, on_robot=line)
    summ = summary(manifest, results)
    if args.json:
        emit_json(summ, args.json)
    if not quiet:
        c = summ["counts"]
        print(
            f"{c['total']} robots: {c['ok']} ok, {c['failed']} failed, {c['error']} internal errors, "
            f"{c['skipped']} unchanged; see {Path(args.output) / 'index.html'}"
        )
    if args.format != "text" or args.sarif:  # every robot's validate/audit findings (setup_assist/ci_formats.py)
        from setup_assist.ci_formats import batch_findings
        from setup_assist.commands._common import write_ci_outputs

        found, rules = batch_findings(Path(args.output), [r.to_dict() for r in results])
        write_ci_outputs(args, found, rules, tool="batch", title=f"setup-assist batch {args.manifest}")
    if any(r.status == "error" for r in results):
        return 3
    return 1 if any(r.status != "ok" for r in results if not (r.skipped and r.status == "skipped")) else 0
