"""``setup-assist report``: one self-contained HTML page with the collision matrix, audit and pictures."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import add_model_arguments, load_robot_from_args, show_progress, to_stdout

NAME = "report"
HELP = "write a self-contained HTML report: collision matrix, audit verdicts, pictures of colliding pairs"
EXAMPLES = """\
  setup-assist report robots/demo_arm/urdf/demo_arm.urdf.xacro --acm-json acm.json -o report.html
  setup-assist report panda.urdf --srdf panda.srdf --audit-json audit.json -o report.html
  setup-assist report robot.urdf --package my_moveit_config --acm-json acm.json --decomposition-json decomp.json -o r.html
  setup-assist report panda.urdf --package-path SHARE --task-json solution.json -o task.html   # after 'setup-assist task --json'
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``report``'s options."""
    add_model_arguments(parser)
    src = parser.add_argument_group("inputs (all optional)").add_mutually_exclusive_group()
    src.add_argument("--srdf", metavar="SRDF", help="SRDF whose disable_collisions the matrix shows")
    src.add_argument("--package", metavar="PKG", help="MoveIt config package: its config/<robot>.srdf")
    g = parser.add_argument_group("stage results")
    g.add_argument("--acm-json", metavar="R.json", help="JSON of 'setup-assist collisions --json'")
    g.add_argument("--audit-json", metavar="A.json", help="JSON of 'setup-assist audit --json'")
    g.add_argument("--decomposition-json", metavar="D.json", help="JSON of 'setup-assist decompose --json'")
    # --- pick-and-place task page (helper 22c) ---
    g.add_argument(
        "--task-json",
        metavar="S.json",
        help="JSON of 'setup-assist task --json': write a page of the task's stages and pictures of its key states instead",
    )
    # --- end task ---
    o = parser.add_argument_group("report")
    o.add_argument("-o", "--output", required=True, metavar="report.html", help="HTML file to write")
    o.add_argument("--title", help="page title (default 'Collision report: <robot>')")
    o.add_argument("--no-pictures", action="store_true", help="no PNG pictures (smaller, faster)")
    o.add_argument(
        "--examples",
        type=int,
        default=2,
        metavar="N",
        help="pictures of sampled Default and Always pairs, each (default 2)",
    )
    o.add_argument(
        "--no-timestamp",
        action="store_true",
        help="leave the date out of the page (byte-identical output for identical inputs; "
        "SOURCE_DATE_EPOCH is honoured otherwise)",
    )


def run(args: argparse.Namespace) -> int:
    """Read the inputs, render, write; exit 0."""
    from pathlib import Path

    from setup_assist.errors import UsageError
    from setup_assist.fileio import sha256_file
    from setup_assist.progress import progress_bar
    from setup_assist.report import ReportOptions, generated_timestamp, write_report
    from setup_assist.report.inputs import (
        find_package_srdf,
        load_json_file,
        parse_acm,
        parse_audit,
        parse_decomposition,
    )
    from setup_assist.runtime.package import load_srdf

    if args.examples < 0:
        raise UsageError(f"--examples must be >= 0, got {args.examples}")
    model = load_robot_from_args(args)
    if args.task_json:  # pick-and-place task page (helper 22c)
        return _task_page(args, model, load_json_file)
    inputs = [("robot", Path(args.robot).name, sha256_file(args.robot))]
    srdf_path = args.srdf or (_package_srdf(args, model.name, find_package_srdf) if args.package else None)
    srdf = None
    if srdf_path is not None:
        srdf = load_srdf(srdf_path, package_paths=tuple(args.package_path))  # xacro-expanded, lenient as srdfdom
        inputs.append(("SRDF", Path(srdf_path).name, sha256_file(srdf_path)))
    acm = audit = decomposition = None
    if args.acm_json:
        acm = parse_acm(load_json_file(args.acm_json), args.acm_json)
        inputs.append(("collision matrix", Path(args.acm_json).name, sha256_file(args.acm_json)))
    if args.audit_json:
        audit = parse_audit(load_json_file(args.audit_json), args.audit_json)
        inputs.append(("audit", Path(args.audit_json).name, sha256_file(args.audit_json)))
    if args.decomposition_json:
        decomposition = parse_decomposition(load_json_file(args.decomposition_json), args.decomposition_json)
        inputs.append(("decomposition", Path(args.decomposition_json).name, sha256_file(args.decomposition_json)))
    options = ReportOptions(
        title=args.title,
        timestamp=None if args.no_timestamp else generated_timestamp(),
        pictures=not args.no_pictures,
        examples_per_reason=args.examples,
        inputs=tuple(inputs),
    )
    with progress_bar("pictures", enabled=show_progress(args)) as cb:
        size = write_report(
            args.output,
            model,
            srdf=srdf,
            acm=acm,
            audit=audit,
            decomposition=decomposition,
            options=options,
            on_progress=cb,
        )
    if not args.quiet and not to_stdout(args.output):
        sys.stdout.write(f"wrote {args.output} ({size} bytes)\n")
    return 0


def _task_page(args: argparse.Namespace, model, load_json_file) -> int:
    """``--task-json``: the task page instead of the collision report."""
    from setup_assist.report.task_page import check_solution, write_task_page

    sol = load_json_file(args.task_json)
    check_solution(sol, model, args.task_json)
    size = write_task_page(args.output, model, sol, title=args.title, pictures=not args.no_pictures)
    if not args.quiet and not to_stdout(args.output):
        sys.stdout.write(f"wrote {args.output} ({size} bytes)\n")
    return 0


def _package_srdf(args: argparse.Namespace, robot_name: str, fallback):
    """The SRDF MoveIt loads from ``args.package`` (launch file, ``.setup_assistant``), else ``fallback``'s pick."""
    from setup_assist.errors import SetupAssistError
    from setup_assist.runtime.package import PackageOptions, discover_package

    try:
        layout = discover_package(args.package, PackageOptions(package_paths=tuple(args.package_path)))
    except SetupAssistError:
        layout = None
    if layout is not None and layout.srdf_path is not None:
        return layout.srdf_path
    return fallback(args.package, robot_name)
