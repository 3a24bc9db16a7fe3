"""Command-line interface: ``setup-assist <command> ...``.

Each subcommand lives in :mod:`setup_assist.commands` as a module with ``NAME``, ``HELP``,
``EXAMPLES``, ``add_arguments(parser)`` and ``run(args) -> int``. This module only parses,
sets up logging and maps exceptions to exit codes:

* 0 success, 1 findings / known error, 2 usage error or unreadable input, 3 internal error,
  130 interrupted (Ctrl-C, SIGTERM or SIGHUP: one line, worker pools stopped).

OS errors that escape a stage (disk full, read-only file system, a path under a file) are
mapped to 1 or 2 with the file named; only our own bugs give 3.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import logging
import sys
import traceback
from collections.abc import Sequence
from types import ModuleType

from setup_assist import __version__
from setup_assist.errors import SetupAssistError
from setup_assist.signals import Terminated, install_handlers, quiet_shutdown, restore_handlers

#: Subcommands in pipeline order; modules that are not present are skipped.
COMMANDS = ("inspect", "decompose", "collisions", "generate", "plan", "task", "validate", "audit", "report", "batch", "hook")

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
    """Log to this call's ``sys.stderr`` at the level the flags ask for, in place of the root
    logger's handlers (:func:`main` puts the caller's back when it returns)."""
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    root = logging.getLogger()
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    root.handlers[:] = [handler]
    root.setLevel(level)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``) and return the exit code.

    SIGTERM and SIGHUP are handled like Ctrl-C while it runs; the caller's signal handlers and
    root-logger handlers are put back afterwards (``main`` is also called in-process, by tests
    and scripts).
    """
    previous = install_handlers()
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        return _main(argv)
    finally:
        restore_handlers(previous)
        # a handler on this call's stderr must not outlive the call: an in-process caller's
        # stream (a test's captured stderr) may be closed by the time a later record arrives
        root.handlers[:] = handlers
        root.setLevel(level)


def _main(argv: Sequence[str] | None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt as e:
        return _interrupted(e)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    _setup_logging(args.verbose, args.quiet)
    missing = _missing_input(args)
    if missing:
        print(f"error: {missing}", file=sys.stderr)
        return EXIT_USAGE
    try:
        return int(args._run(args))
    except SetupAssistError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt as e:
        return _interrupted(e)
    except BrokenPipeError:
        return EXIT_OK
    except OSError as e:
        if e.errno in _OS_EXIT:  # the machine or a path, not our bug: say which file and why
            where = f"{e.filename}: " if e.filename else ""
            print(f"error: {where}{e.strerror or e}", file=sys.stderr)
            return _OS_EXIT[e.errno]
        return _internal(e, args.verbose)
    except Exception as e:  # noqa: BLE001 - last resort: never a bare traceback for users
        return _internal(e, args.verbose)


#: errno values of OS errors that are the environment's (exit 1) or a path's (exit 2) fault.
_OS_EXIT = {
    errno.ENOSPC: EXIT_FINDINGS,
    errno.EDQUOT: EXIT_FINDINGS,
    errno.EIO: EXIT_FINDINGS,
    errno.ENOMEM: EXIT_FINDINGS,
    errno.EROFS: EXIT_USAGE,
    errno.EACCES: EXIT_USAGE,
    errno.EPERM: EXIT_USAGE,
    errno.ENOENT: EXIT_USAGE,
    errno.ENOTDIR: EXIT_USAGE,
    errno.EISDIR: EXIT_USAGE,
    errno.ENAMETOOLONG: EXIT_USAGE,
    errno.ELOOP: EXIT_USAGE,
    errno.EEXIST: EXIT_USAGE,
}


#: Input options naming a file (or, for the directory ones, a directory) that must exist.
#: (Inputs whose own reader already says "file not found" with exit 2 are not listed.)
_INPUT_FILES = {"spec": "--spec", "srdf": "--srdf", "scene": "--scene"}
_INPUT_DIRS = {"decomposition_dir": "--decomposition-dir"}


def _missing_input(args: argparse.Namespace) -> str | None:
    """The message for an input option that names nothing (a usage error: exit 2), or None."""
    import os

    if args.command == "audit":  # its SRDF is the positional SRDF_OR_PACKAGE, checked by the command
        return None
    for attr, flag in {**_INPUT_FILES, **_INPUT_DIRS}.items():
        value = getattr(args, attr, None)
        if not isinstance(value, str) or not value:
            continue
        if attr == "decomposition_dir" and getattr(args, "geometry", None) != "decomposed":
            continue  # the command says it is only used with --geometry decomposed
        want_dir = attr in _INPUT_DIRS
        if not os.path.exists(value):
            return f"{value}: {flag}: {'directory' if want_dir else 'file'} not found"
        if want_dir != os.path.isdir(value):
            return f"{value}: {flag}: {'not a directory' if want_dir else 'is a directory, not a file'}"
    return None


def _interrupted(e: KeyboardInterrupt) -> int:
    """One line, no traceback; later signals are ignored while Python shuts down."""
    quiet_shutdown()
    print(f"terminated ({e.args[0]})" if isinstance(e, Terminated) else "interrupted", file=sys.stderr)
    return EXIT_INTERRUPTED


def _internal(e: BaseException, verbose: int) -> int:
    print(f"internal error: {type(e).__name__}: {e}", file=sys.stderr)
    if verbose:
        traceback.print_exc()
    else:
        print("(run with -v for a traceback; please report this as a bug)", file=sys.stderr)
    return EXIT_INTERNAL


def entrypoint() -> None:
    """Console-script entry point."""
    code = main()
    quiet_shutdown()  # a late Ctrl-C during interpreter shutdown must not turn into a traceback
    sys.exit(code)


if __name__ == "__main__":
    entrypoint()
