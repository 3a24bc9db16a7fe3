"""Options and helpers shared by subcommands."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from setup_assist.choices import BACKENDS, GEOMETRY_MODES
from setup_assist.fileio import iter_json, write_output, writes_stdout


def add_model_arguments(parser: argparse.ArgumentParser, *, robot: bool = True) -> None:
    """``ROBOT``, ``--xacro-arg`` and ``--package-path``."""
    if robot:
        parser.add_argument("robot", metavar="ROBOT", help="URDF or xacro file of the robot")
    g = parser.add_argument_group("robot model")
    g.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="xacro argument (repeatable)",
    )
    g.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="NAME=DIR|DIR",
        help="where ROS package NAME lives, or a directory to scan for package.xml (repeatable); "
        "ROS_PACKAGE_PATH and AMENT_PREFIX_PATH are also used",
    )


def add_geometry_arguments(group, *, geometry_help: str) -> None:
    """``--geometry``, ``--decomposition-dir`` and ``--backend`` (collisions, audit, generate)."""
    group.add_argument("--geometry", choices=GEOMETRY_MODES, default="hull", help=geometry_help)
    group.add_argument(
        "--decomposition-dir",
        metavar="DIR",
        help="with --geometry decomposed: the output of 'setup-assist decompose' (default: decompose now, cached)",
    )
    group.add_argument("--backend", choices=BACKENDS, default="coal", help="collision library (default coal)")


def load_options_from_args(args: argparse.Namespace, *, load_meshes: bool = True):
    """Build :class:`setup_assist.model.LoadOptions` from parsed model arguments."""
    from setup_assist.model import LoadOptions, parse_xacro_args

    return LoadOptions(
        xacro_args=parse_xacro_args(args.xacro_arg),
        package_paths=tuple(args.package_path),
        load_meshes=load_meshes,
    )


def load_robot_from_args(args: argparse.Namespace, *, load_meshes: bool = True):
    """Load ``args.robot`` with the model options."""
    from setup_assist.model import load_robot

    return load_robot(args.robot, load_options_from_args(args, load_meshes=load_meshes))


def emit_json(obj: Any, dest: str) -> None:
    """Write ``obj`` as JSON to ``dest`` (``-`` or ``/dev/stdout`` for stdout; see
    :func:`setup_assist.fileio.write_output` for FIFOs, devices and symlinks)."""
    write_output(dest, iter_json(obj))  # in pieces: a large report is never one string


def to_stdout(dest: str | None) -> bool:
    """Whether an output option names standard output (then no text table is printed)."""
    return dest is not None and writes_stdout(dest)


def show_progress(args: argparse.Namespace) -> bool:
    """Whether a progress bar may be drawn (not with ``--quiet``)."""
    return not getattr(args, "quiet", False)


def add_report_argument(parser: argparse.ArgumentParser) -> None:
    """``--report report.html``: also write the self-contained HTML report."""
    parser.add_argument(
        "--report",
        metavar="REPORT.html",
        help="also write a self-contained HTML report (collision matrix, audit, pictures)",
    )


def write_report_from_args(args: argparse.Namespace, model, **inputs: Any) -> None:
    """Write ``args.report`` (if given) with :func:`setup_assist.report.write_report`.

    ``inputs`` are the report's keyword inputs (``srdf``, ``acm``, ``audit``, ``decomposition``).
    """
    if not getattr(args, "report", None):
        return
    from setup_assist.report import ReportOptions, generated_timestamp, write_report

    size = write_report(args.report, model, options=ReportOptions(timestamp=generated_timestamp()), **inputs)
    if not getattr(args, "quiet", False):
        print(f"wrote {args.report} ({size / 1024:.0f} KiB)", file=sys.stderr)


def check_geometry_arguments(args: argparse.Namespace) -> None:
    """Refuse ``--decomposition-dir`` without ``--geometry decomposed`` (call before loading)."""
    if getattr(args, "decomposition_dir", None) and args.geometry != "decomposed":
        from setup_assist.errors import UsageError

        raise UsageError("--decomposition-dir is only used with --geometry decomposed")


def decomposition_from_args(args: argparse.Namespace, model):
    """Convex pieces for ``--geometry decomposed`` (None for the other geometry modes).

    From ``--decomposition-dir`` (a ``setup-assist decompose`` output) when given, else computed
    now through the decomposition cache (a second run does no decomposition).
    """
    check_geometry_arguments(args)
    if args.geometry != "decomposed":
        return None
    directory = getattr(args, "decomposition_dir", None)
    if directory:
        from setup_assist.geometry import load_decomposition

        return load_decomposition(directory, model)
    from setup_assist.geometry import DecomposeOptions, decompose_robot
    from setup_assist.progress import progress_bar

    with progress_bar("decompose meshes", enabled=show_progress(args), unit="mesh") as cb:
        return decompose_robot(model, DecomposeOptions(jobs=getattr(args, "jobs", None)), on_progress=cb)


def add_ci_arguments(group) -> None:
    """``--format text|github`` and ``--sarif OUT`` (validate, audit, batch; docs/validate-ci.md)."""
    group.add_argument(
        "--format",
        choices=("text", "github"),
        default="text",
        help="github: also print GitHub Actions annotations (::error file=...,line=...::) for every finding and "
        "append a Markdown summary to $GITHUB_STEP_SUMMARY when it is set (default text)",
    )
    group.add_argument(
        "--sarif", metavar="OUT.sarif", help="write the findings as SARIF 2.1.0 (code scanning), one rule per check id"
    )


def write_ci_outputs(args: argparse.Namespace, findings: list, rules: list, *, tool: str, title: str) -> None:
    """Emit what ``--format github`` / ``--sarif`` ask for (:mod:`setup_assist.ci_formats`)."""
    if args.format == "text" and not args.sarif:
        return
    if args.format == "github" and to_stdout(getattr(args, "json", None)):
        from setup_assist.errors import UsageError

        raise UsageError("--format github writes annotations to stdout: give --json a file, not '-'")
    from setup_assist.ci_formats import emit_ci_outputs
    from setup_assist.fileio import write_output

    emit_ci_outputs(findings, rules, tool=tool, title=title, fmt=args.format, sarif=args.sarif, write=write_output)
