"""``setup-assist decompose``: convex decomposition of the collision meshes, with a fidelity report."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import add_model_arguments, emit_json, load_robot_from_args, show_progress, to_stdout

NAME = "decompose"
HELP = "decompose concave collision meshes into convex pieces (CoACD, cached) and write a collision URDF"
EXAMPLES = """\
  setup-assist decompose robots/demo_arm/urdf/demo_arm.urdf.xacro -o build/demo_arm_decomposed
  setup-assist decompose tiago.urdf --package-path example-robot-data=SHARE/example-robot-data -o out --jobs 2
  setup-assist decompose robot.urdf -o out --threshold 0.1 --max-pieces 8 --time-budget 30 --json report.json
  setup-assist collisions robot.urdf --geometry decomposed --decomposition-dir out   # use the pieces
"""


def _positive_float(s: str) -> float:
    v = float(s)
    if v <= 0.0:
        raise argparse.ArgumentTypeError(f"must be positive, got {s}")
    return v


def _positive_int(s: str) -> int:
    v = int(s)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``decompose``'s options."""
    add_model_arguments(parser)
    parser.add_argument(
        "-o", "--output", required=True, metavar="DIR", help="output directory (pieces, collision URDF, manifest)"
    )
    g = parser.add_argument_group("decomposition")
    g.add_argument(
        "--threshold",
        type=_positive_float,
        default=0.05,
        metavar="T",
        help="CoACD concavity threshold, smaller = tighter and more pieces (default 0.05)",
    )
    g.add_argument("--max-pieces", type=_positive_int, default=None, metavar="N", help="at most N pieces per mesh")
    g.add_argument(
        "--max-vertices",
        type=_positive_int,
        default=None,
        metavar="N",
        help="cap each piece at N vertices (CoACD decimation; may cut slightly into the mesh)",
    )
    g.add_argument(
        "--face-cap",
        type=_positive_int,
        default=20000,
        metavar="N",
        help="simplify meshes with more faces to N before CoACD (default 20000)",
    )
    g.add_argument(
        "--time-budget",
        type=float,
        default=120.0,
        metavar="S",
        help="per-mesh time budget in seconds; over it the mesh falls back to its hull (default 120; 0 = no limit)",
    )
    g.add_argument(
        "--convex-tolerance",
        type=float,
        default=0.02,
        metavar="TOL",
        help="treat a mesh as convex when hull volume <= (1 + TOL) x its volume (default 0.02)",
    )
    g.add_argument(
        "--max-uncovered",
        type=float,
        default=0.05,
        metavar="F",
        help="reject pieces that leave the mesh uncovered by more than F x its size, using the hull (default 0.05)",
    )
    g.add_argument("--seed", type=int, default=0, help="CoACD seed (default 0)")
    g.add_argument(
        "--jobs", "-j", type=_positive_int, default=None, metavar="J", help="worker processes (default: CPUs)"
    )
    c = parser.add_argument_group("cache")
    c.add_argument("--cache-dir", metavar="D", help="cache directory (default $XDG_CACHE_HOME/setup_assist)")
    c.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    parser.add_argument(
        "--json", metavar="REPORT", help="write the fidelity report as JSON to REPORT ('-' for stdout, no table)"
    )
    parser.add_argument("--strict", action="store_true", help="exit 1 if any mesh fell back to its hull")


def _ratio(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def format_table(result, urdf_path=None) -> str:
    """Text summary: one row per mesh element, then totals."""
    rows = [
        (
            "element",
            "faces",
            "method",
            "pieces",
            "verts",
            "hull/orig",
            "union/orig",
            "union/hull",
            "out mm",
            "time s",
            "cache",
        )
    ]
    for r in result.reports:
        rows.append(
            (
                f"{r.link}[{r.index}]",
                str(r.faces),
                r.method,
                str(r.pieces),
                str(r.vertices),
                _ratio(r.hull_ratio),
                _ratio(r.union_ratio),
                _ratio(r.union_hull_ratio),
                f"{r.outward_max * 1000:.2f}",
                f"{r.time_s:.2f}",
                "hit" if r.cache_hit else ("same" if r.same_as else "-"),
            )
        )
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(c.ljust(w) if i in (0, 2) else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths)))
        for row in rows
    ]
    t = result.to_dict()["totals"]
    lines.append("")
    lines.append(
        f"{result.robot}: {t['elements']} mesh elements -> {t['pieces']} pieces "
        f"({t['decomposed']} decomposed, {t['convex']} convex, {t['convex_parts']} of convex parts, "
        f"{t['fallbacks']} fell back to the hull); "
        f"{t['cache_hits']}/{t['elements']} from cache; {result.elapsed_s:.1f} s"
    )
    for r in result.reports:
        if r.fallback:
            lines.append(f"  fallback {r.label}: {r.fallback}")
    if urdf_path is not None:
        lines.append(f"wrote {urdf_path}")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """Decompose, write DIR, print the table; exit 0 (1 with --strict if a mesh fell back)."""
    from setup_assist.errors import UsageError
    from setup_assist.geometry import DecomposeOptions, decompose_robot, write_decomposition
    from setup_assist.progress import progress_bar

    try:
        opts = DecomposeOptions(
            threshold=args.threshold,
            max_pieces=args.max_pieces,
            max_vertices_per_piece=args.max_vertices,
            face_cap=args.face_cap,
            time_budget_s=args.time_budget if args.time_budget and args.time_budget > 0 else None,
            convex_tolerance=args.convex_tolerance,
            jobs=args.jobs,
            cache_dir=args.cache_dir,
            use_cache=not args.no_cache,
            seed=args.seed,
            max_uncovered=args.max_uncovered,
        )
    except ValueError as e:
        raise UsageError(str(e)) from e
    model = load_robot_from_args(args)
    with progress_bar("decompose", enabled=show_progress(args), unit="mesh") as cb:
        result = decompose_robot(model, opts, on_progress=cb)
    urdf = write_decomposition(result, model, args.output)
    if not args.quiet:
        for d in result.diagnostics:
            if d.severity != "info":
                print(d, file=sys.stderr)
    if args.json:
        emit_json(result.to_dict(), args.json)
    if not args.quiet and not to_stdout(args.json):
        sys.stdout.write(format_table(result, urdf))
    if args.strict and any(r.method == "hull" for r in result.reports):
        return 1
    return 0
