"""Command-line interface: ``setup-assist <command> ...``.

Each subcommand lives in :mod:`setup_assist.commands` as a module with ``NAME``, ``HELP``,
``EXAMPLES``, ``add_arguments(parser)`` and ``run(args) -> int``. This module only parses,
sets up logging and maps exceptions to exit codes:

* 0 success, 1 findings / known error, 2 usage error or unreadable input, 3 internal error,
  130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from setup_assist import __version__
from setup_assist.errors import SetupAssistError

#: Subcommands in pipeline order; modules that are not present are skipped.
COMMANDS = ("inspect", "decompose", "collisions", "generate", "plan", "validate", "audit", "report", "batch")

EXIT_OK, EXIT_FINDINGS, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _load_commands() -> list[ModuleType]:
    mods = []
    for name in COMMANDS:
        try:
            mods.append(importlib.import_module(f"setup_assist.commands.{name}"))
        except ModuleNotFoundError as e:
            if e.name != f"setup_assist.commands.{name}":
                raise
    return mods


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (used by ``--help`` and the docs)."""
    parser = _Parser(
        prog="setup-assist",
        description="Headless MoveIt 2 Setup Assistant: from a URDF/xacro to a verified MoveIt config package.",
        epilog="Run 'setup-assist COMMAND --help' for a command's options and examples.",
    )
    parser.add_argument("--version", action="version", version=f"setup-assist {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for mod in _load_commands():
        p = sub.add_parser(
            mod.NAME,
            help=mod.HELP,
            description=mod.HELP,
            epilog="examples:\n" + mod.EXAMPLES,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        g = p.add_argument_group("output")
        g.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
        g.add_argument("-q", "--quiet", action="store_true", help="only errors; no progress bar")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _setup_logging(verbose: int, quiet: bool) -> None:
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s: %(message)s", stream=sys.stderr, force=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``) and return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    _setup_logging(args.verbose, args.quiet)
    try:
        return int(args._run(args))
    except SetupAssistError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
    except Exception as e:  # noqa: BLE001 - last resort: never a bare traceback for users
        print(f"internal error: {type(e).__name__}: {e}", file=sys.stderr)
        if args.verbose:
            traceback.print_exc()
        else:
            print("(run with -v for a traceback; please report this as a bug)", file=sys.stderr)
        return EXIT_INTERNAL


def entrypoint() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    entrypoint()
