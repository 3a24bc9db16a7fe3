"""``setup-assist audit``: re-check an SRDF's disabled collision pairs against the URDF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from setup_assist.commands._common import (
    add_geometry_arguments,
    add_model_arguments,
    add_report_argument,
    check_geometry_arguments,
    decomposition_from_args,
    emit_json,
    load_robot_from_args,
    show_progress,
    to_stdout,
    write_report_from_args,
)
from setup_assist.executors import add_executor_arguments, executor_from_args

NAME = "audit"
HELP = "find the disable_collisions entries of an SRDF that let the robot hit itself (with witnesses)"
EXAMPLES = """\
  setup-assist audit robot.urdf.xacro config/robot.srdf
  setup-assist audit robot.urdf my_robot_moveit_config --json audit.json --junit audit.xml
  setup-assist audit robot.urdf robot.srdf --samples 100000 --budget-s 300 --fix robot.fixed.srdf
  setup-assist audit robot.urdf robot.srdf --report audit.html
  setup-assist audit robot.urdf robot.srdf --format github --sarif audit.sarif   # annotations + code scanning
  setup-assist audit panda.urdf panda_moveit_config            # the SRDF MoveIt loads (launch file, .srdf.xacro)
exit codes: 0 no unsafe entry, 1 some entry is unsafe, 2 usage error or unreadable input
"""


def _at_least_one(text: str) -> int:
    v = _positive_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {v}")
    return v


def _nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not v >= 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``audit``'s options."""
    add_model_arguments(parser)
    parser.add_argument("srdf", metavar="SRDF_OR_PACKAGE", help="the SRDF, or a MoveIt config package directory")
    g = parser.add_argument_group("search")
    g.add_argument("--samples", type=_positive_int, default=10_000, help="uniform samples of stage 1 (default 10000)")
    g.add_argument("--seed", type=_positive_int, default=0, help="random seed (default 0); same seed, same report")
    add_geometry_arguments(
        g, geometry_help="geometry of the search (default hull); witnesses are always re-verified on mesh"
    )
    g.add_argument(
        "--margin", type=_nonneg_float, default=0.005, metavar="M", help="near-miss distance [m] (default 0.005)"
    )
    g.add_argument(
        "--budget-s",
        type=_nonneg_float,
        default=60.0,
        metavar="T",
        help="time cap of the targeted search [s] (default 60)",
    )
    g.add_argument(
        "--max-evaluations",
        type=_at_least_one,
        default=None,
        metavar="N",
        help="cap on each pair's distance evaluations in the targeted search (default: none); unlike "
        "--budget-s the same on any machine and load: with --budget-s far above the run time, the report "
        "is reproducible",
    )
    g.add_argument(
        "--restarts",
        type=_positive_int,
        default=32,
        help="most random restarts per pair of the targeted search (default 32; pairs that stay "
        "farther apart than 5 cm stop after 4 restarts without progress)",
    )
    g.add_argument("--jobs", type=int, default=None, metavar="J", help="worker processes (default: all cores)")
    add_executor_arguments(g)
    g.add_argument("--check-user", action="store_true", help="also search entries with reason User")
    g.add_argument(
        "--min-collision-fraction", type=float, default=0.95, metavar="F", help="Always threshold (default 0.95)"
    )
    o = parser.add_argument_group("results")
    o.add_argument("--json", metavar="OUT", help="write the JSON report to OUT ('-' for stdout)")
    o.add_argument("--junit", metavar="OUT.xml", help="write a JUnit XML report (one testcase per entry)")
    from setup_assist.commands._common import add_ci_arguments  # --format github, --sarif (issue 25)

    add_ci_arguments(o)
    parser.add_argument(
        "--srdf",
        dest="srdf_file",
        metavar="FILE",
        help="with a package as SRDF_OR_PACKAGE: audit this SRDF instead of the one MoveIt's rules find",
    )
    o.add_argument(
        "--fix", metavar="OUT.srdf", help="write the SRDF with the unsafe entries removed, everything else unchanged"
    )
    add_report_argument(o)


def run(args: argparse.Namespace) -> int:
    """Audit; exit 1 if any entry is unsafe, else 0 (2 for bad input)."""
    from setup_assist.audit import (
        AuditOptions,
        audit_srdf,
        find_srdf,
        fixed_srdf_text,
        format_junit,
        format_table,
        report_to_dict,
    )
    from setup_assist.audit.locate import AuditInputError, read_srdf_text, srdf_mappings
    from setup_assist.errors import SetupAssistError, SrdfError, UsageError
    from setup_assist.fileio import write_output
    from setup_assist.progress import progress_bar
    from setup_assist.srdf import parse_srdf

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    check_geometry_arguments(args)
    executor = executor_from_args(args)
    if not 0.0 < args.min_collision_fraction <= 1.0:
        raise UsageError(f"--min-collision-fraction must be in (0, 1], got {args.min_collision_fraction}")
    try:
        model = load_robot_from_args(args)
    except SetupAssistError as e:
        e.exit_code = 2  # unreadable input; 1 is reserved for "unsafe"
        raise
    pkg_paths = tuple(args.package_path)
    if args.srdf_file and Path(args.srdf).is_file():
        raise UsageError("--srdf overrides the SRDF of a package: give SRDF_OR_PACKAGE as a package directory")
    path = Path(args.srdf_file) if args.srdf_file else find_srdf(args.srdf, model.name, package_paths=pkg_paths)
    if args.srdf_file and not path.is_file():
        raise UsageError(f"--srdf {args.srdf_file}: no such file")
    maps = srdf_mappings(args.srdf, package_paths=pkg_paths) if Path(args.srdf).is_dir() else {}
    text = read_srdf_text(path, package_paths=pkg_paths, xacro_args=maps or None)
    try:
        srdf = parse_srdf(path, text=text, lenient=True)  # as srdfdom: skip what it skips, audit the rest
    except SrdfError as e:
        raise AuditInputError(e.message, path=e.path, line=e.line) from e
    for what, line, why in srdf.skipped:
        loc = f"{path}:{line}" if line else str(path)
        print(f"{loc}: warning: {what} is skipped: {why} (srdfdom skips it too)", file=sys.stderr)
    try:
        decomposition = decomposition_from_args(args, model)
    except SetupAssistError as e:
        e.exit_code = 2  # unreadable input; 1 is reserved for "unsafe"
        raise
    options = AuditOptions(
        samples=args.samples,
        seed=args.seed,
        geometry=args.geometry,
        backend=args.backend,
        margin=args.margin,
        restarts=args.restarts,
        budget_s=args.budget_s,
        max_evaluations=args.max_evaluations,
        jobs=args.jobs,
        check_user=args.check_user,
        min_collision_fraction=args.min_collision_fraction,
        decomposition=decomposition,
        executor=executor,
    )
    with executor, progress_bar("audit", enabled=show_progress(args)) as cb:
        report = audit_srdf(model, srdf, options, on_progress=cb)
    for d in report.diagnostics:
        print(f"{d.severity}: {d.message}", file=sys.stderr)
    if args.json:
        emit_json(report_to_dict(report), args.json)
    if not args.quiet and not to_stdout(args.json):
        sys.stdout.write(format_table(report))
    if args.junit:
        write_output(args.junit, format_junit(report))
    if args.format != "text" or args.sarif:  # annotations, step summary, SARIF (setup_assist/ci_formats.py)
        from setup_assist.ci_formats import audit_rules, findings_from_audit
        from setup_assist.commands._common import write_ci_outputs

        found = findings_from_audit(report_to_dict(report, timing=False))
        write_ci_outputs(args, found, audit_rules(), tool="audit", title=f"setup-assist audit {path}")
    write_report_from_args(args, model, srdf=srdf, audit=report, decomposition=decomposition)
    if args.fix:
        new, removed = fixed_srdf_text(text, report)
        write_output(args.fix, new)
        if not args.quiet:
            print(
                f"wrote {args.fix}: removed {len(removed)} unsafe entr{'y' if len(removed) == 1 else 'ies'}",
                file=sys.stderr,
            )
    return 1 if report.has_unsafe else 0
