"""``setup-assist validate``: static and dynamic checks of a MoveIt config package, for CI."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import emit_json, to_stdout

NAME = "validate"
HELP = "check a MoveIt config package (files, names, limits, controllers, poses) and plan with it; JSON/JUnit for CI"
EXAMPLES = """\
  setup-assist validate out/demo_arm_moveit_config --package-path robots   # after ./dev demo
  setup-assist validate panda_moveit_config --package-path /path/to/share --junit validate.xml --json validate.json
  setup-assist validate PKG --strict --queries 20 --seed 1
  setup-assist validate PKG --no-dynamic            # static checks only (seconds)
  setup-assist validate PKG --requests requests/    # also plan every MotionPlanRequest file in requests/
  setup-assist validate panda_moveit_config --task pick_place.yaml --queries 0   # the pick and place only
  setup-assist validate PKG --format github --sarif validate.sarif   # annotations + code scanning (GitHub)
  setup-assist validate dual_arm_panda_moveit_config --urdf config/panda.urdf.xacro --srdf config/panda.srdf
exit codes: 0 no errors (and no warnings with --strict), 1 findings, 2 usage error or unreadable package
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``validate``'s options."""
    parser.add_argument("package", metavar="PKG", help="MoveIt config package directory")
    o = parser.add_argument_group("report")
    o.add_argument("--json", metavar="OUT", help="write the JSON report here ('-' for stdout)")
    o.add_argument(
        "--junit", metavar="OUT.xml", help="write a JUnit XML report (one test case per check and per group)"
    )
    o.add_argument("--strict", action="store_true", help="warnings fail too (exit 1)")
    o.add_argument("--no-info", action="store_true", help="leave info findings out of the text report")
    from setup_assist.commands._common import add_ci_arguments  # --format github, --sarif (issue 25)

    add_ci_arguments(o)
    d = parser.add_argument_group("dynamic checks")
    d.add_argument(
        "--dynamic", dest="dynamic", action="store_true", default=True, help="plan with the package (default)"
    )
    d.add_argument("--no-dynamic", dest="dynamic", action="store_false", help="static checks only")
    d.add_argument(
        "--queries", type=int, default=10, metavar="K", help="random start/goal pairs per group (default 10)"
    )
    d.add_argument(
        "--seed", type=int, default=0, metavar="S", help="seed of random configurations and planners (default 0)"
    )
    d.add_argument("--time", type=float, default=2.0, metavar="T", help="planning time per query [s] (default 2)")
    d.add_argument("--group", action="append", default=[], metavar="G", help="plan only for this group (repeatable)")
    d.add_argument("--planner", metavar="NAME", help="planner config for every group (default: each group's default)")
    d.add_argument(
        "--requests",
        metavar="DIR",
        help="plan every request file (*.yaml: moveit_msgs/MotionPlanRequest, as plan --request reads it) under DIR "
        "as a dynamic check; each failure names the file, line and field",
    )
    d.add_argument(
        "--geometry",
        choices=("mesh", "hull", "decomposed"),
        default="mesh",
        help="robot collision geometry (default mesh, as MoveIt)",
    )
    from setup_assist.commands._sensing import add_pointcloud_arguments  # 22b
    # --- pick-and-place task (helper 22c) ---
    d.add_argument(
        "--task",
        metavar="FILE",
        help="also solve this pick-and-place task file (see 'setup-assist task'); each failure is a finding (task-*)",
    )
    # --- end task ---
    from setup_assist.commands.plan import add_package_model_arguments

    add_pointcloud_arguments(parser)
    add_package_model_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Validate; exit 0 clean, 1 findings, 2 unreadable package (raised as ConfigPackageError)."""
    from setup_assist.commands._common import show_progress
    from setup_assist.commands.plan import package_options_from_args
    from setup_assist.errors import UsageError
    from setup_assist.fileio import write_output
    from setup_assist.progress import progress_bar
    from setup_assist.validate import DynamicOptions, ValidateOptions, format_text, to_junit, validate_config

    if args.queries < 0:
        raise UsageError(f"--queries must be >= 0, got {args.queries}")
    if args.time <= 0:
        raise UsageError(f"--time must be > 0, got {args.time}")
    if args.requests is not None:
        from pathlib import Path

        if not Path(args.requests).is_dir():
            raise UsageError(f"--requests {args.requests}: not a directory")
        if not args.dynamic:
            raise UsageError("--requests plans request files as dynamic checks: leave out --no-dynamic")
    if args.task and not args.dynamic:  # pick-and-place task (helper 22c)
        raise UsageError("--task is a dynamic check: drop --no-dynamic (or --queries 0 to skip the random plans)")
    opts = ValidateOptions(
        requests=args.requests,
        task=args.task,
        package=package_options_from_args(args),
        dynamic=args.dynamic,
        geometry=args.geometry,
        dynamic_options=DynamicOptions(
            queries=args.queries, seed=args.seed, time=args.time, groups=tuple(args.group), planner=args.planner
        ),
        sensing=_sensing_options(args),  # 22b
    )
    with progress_bar("planning", enabled=show_progress(args)) as cb:
        report = validate_config(args.package, opts, on_progress=cb)
    if args.json:
        emit_json(report.to_dict(), args.json)
    if args.junit:
        write_output(args.junit, to_junit(report, strict=args.strict))
    if args.format != "text" or args.sarif:  # annotations, step summary, SARIF (setup_assist/ci_formats.py)
        from setup_assist.ci_formats import findings_from_validate, validate_rules
        from setup_assist.commands._common import write_ci_outputs

        doc = report.to_dict()
        found = findings_from_validate(doc, show_info=not args.no_info)
        write_ci_outputs(args, found, validate_rules(doc), tool="validate", title=f"setup-assist validate {args.package}")
    if not args.quiet and not to_stdout(args.json):
        sys.stdout.write(format_text(report, show_info=not args.no_info))
    return report.exit_code(strict=args.strict)


def _sensing_options(args: argparse.Namespace):
    """22b: ``--pointcloud``/``--sensor-origin``/``--sensor-frame`` as validate's SensingOptions (None without a cloud)."""
    from setup_assist.errors import UsageError
    from setup_assist.validate.sensing import SensingOptions

    if not args.pointcloud:
        if args.sensor_origin or args.sensor_frame:
            raise UsageError("--sensor-origin / --sensor-frame need --pointcloud")
        return None
    return SensingOptions(tuple(args.pointcloud), args.sensor_origin, args.sensor_frame)
