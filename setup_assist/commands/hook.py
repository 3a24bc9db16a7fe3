"""``setup-assist hook``: the pre-commit entry points (``.pre-commit-hooks.yaml``).

pre-commit passes the changed files; this maps them to the MoveIt config packages they belong to
(a commit touching ``pkg/config/x.srdf`` validates ``pkg``) and runs ``validate`` on each package,
or ``audit`` on each changed SRDF, with fast defaults. The exit code is the worst of the runs'.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

NAME = "hook"
HELP = "pre-commit entry point: validate the config packages / audit the SRDFs that the given files belong to"
EXAMPLES = """\
  setup-assist hook --run validate pkg/config/panda.srdf pkg/config/kinematics.yaml   # validates pkg once
  setup-assist hook --run validate --package-path src --strict src/robot_moveit_config/.setup_assistant
  setup-assist hook --run audit --samples 5000 src/robot_moveit_config/config/robot.srdf
  setup-assist hook --run validate --dynamic --arg=--queries=2 pkg/package.xml   # any validate option
pre-commit configuration (.pre-commit-hooks.yaml, hooks setup-assist-validate and setup-assist-audit):
see docs/validate-ci.md#pre-commit
exit codes: 0 every run clean (or no package among the files), 1 findings, 2 usage error
"""

#: Files that mark the root of a MoveIt config package.
_MARKERS = (".setup_assistant",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``hook``'s options."""
    parser.add_argument(
        "--run",
        dest="check",
        choices=("validate", "audit"),
        required=True,
        help="validate the config packages of FILES, or audit the SRDFs among FILES",
    )
    parser.add_argument("files", nargs="*", metavar="FILE", help="changed files (pre-commit passes them)")
    parser.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="NAME=DIR|DIR",
        help="where the robot description packages live (repeatable; passed on)",
    )
    parser.add_argument("--xacro-arg", action="append", default=[], metavar="NAME:=VALUE", help="passed on")
    v = parser.add_argument_group("validate (fast defaults: static checks only)")
    v.add_argument("--dynamic", action="store_true", help="also plan with each package (default: static checks only)")
    v.add_argument("--strict", action="store_true", help="warnings fail too")
    a = parser.add_argument_group("audit (fast defaults)")
    a.add_argument("--samples", type=int, default=2000, help="uniform samples (default 2000; audit's own is 10000)")
    a.add_argument("--budget-s", type=float, default=10.0, metavar="T", help="targeted-search cap [s] (default 10)")
    parser.add_argument(
        "--arg",
        action="append",
        default=[],
        metavar="=OPT",
        help="any other option (or option value) of validate/audit, passed on in order after the others "
        "(write it with '=': --arg=--queries=5, or --arg=--queries --arg=5)",
    )


def package_root(path: Path) -> Path | None:
    """The nearest directory at or above ``path`` that holds ``.setup_assistant``, or else both
    ``package.xml`` and ``config/`` (None: not in a config package)."""
    p = path if path.is_dir() else path.parent
    for d in (p, *p.parents):
        if any((d / m).is_file() for m in _MARKERS) or ((d / "package.xml").is_file() and (d / "config").is_dir()):
            return d
    return None


def packages_of(files: list[str]) -> list[Path]:
    """The config packages of ``files``, each once, in the order first met."""
    out: list[Path] = []
    for f in files:
        root = package_root(Path(f).absolute())
        if root is not None and root not in out:
            out.append(root)
    return out


def _run_command(module, argv: list[str]) -> int:
    """Parse ``argv`` with ``module``'s own parser and run it (errors are reported as the CLI does)."""
    from setup_assist.errors import SetupAssistError

    p = argparse.ArgumentParser(prog=f"setup-assist {module.NAME}")
    p.add_argument("-v", "--verbose", action="count", default=0)
    p.add_argument("-q", "--quiet", action="store_true")
    module.add_arguments(p)
    args = p.parse_args(argv)
    try:
        return module.run(args)
    except SetupAssistError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code


def run(args: argparse.Namespace) -> int:
    """Run validate/audit on each package of ``args.files``; the worst exit code."""
    from setup_assist.commands import audit, validate

    common = [x for p in args.package_path for x in ("--package-path", p)]
    common += [x for a in args.xacro_arg for x in ("--xacro-arg", a)]
    if args.quiet:
        common.append("-q")
    codes = [0]
    if args.check == "validate":
        pkgs = packages_of(args.files)
        for pkg in pkgs:
            argv = [str(pkg), *common, "--no-info"]
            argv += ["--dynamic"] if args.dynamic else ["--no-dynamic"]
            argv += ["--strict"] if args.strict else []
            codes.append(_run_command(validate, argv + list(args.arg)))
    else:
        from setup_assist.runtime.package import PackageOptions, discover_package

        pkgs = []
        for f in args.files:
            if not f.endswith((".srdf", ".srdf.xacro")):
                continue
            root = package_root(Path(f).absolute())
            if root is None:
                print(
                    f"{f}: not in a MoveIt config package (no .setup_assistant above it); not audited", file=sys.stderr
                )
                continue
            layout = discover_package(root, PackageOptions(package_paths=tuple(args.package_path)))
            if layout.urdf_path is None:
                print(f"{f}: the package {root} names no robot description; not audited", file=sys.stderr)
                codes.append(1)
                continue
            pkgs.append(root)
            xa = [x for k, val in layout.xacro_args.items() for x in ("--xacro-arg", f"{k}:={val}")]
            argv = [str(layout.urdf_path), str(root), "--srdf", str(Path(f).absolute()), *xa, *common]
            argv += ["--samples", str(args.samples), "--budget-s", str(args.budget_s)]
            codes.append(_run_command(audit, argv + list(args.arg)))
    if not pkgs and not args.quiet:
        print(f"setup-assist hook --run {args.check}: no MoveIt config package among the {len(args.files)} file(s)")
    return max(codes)
