"""Write docs/cli.md from the CLI's own --help texts: ``python scripts/gen_cli_docs.py``."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

os.environ["COLUMNS"] = "100"

from setup_assist.cli import COMMANDS, build_parser  # noqa: E402


def _help(argv: list[str]) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.suppress(SystemExit):
        build_parser().parse_args(argv)
    return buf.getvalue().rstrip()


def render() -> str:
    """The text of docs/cli.md."""
    out = [
        "# CLI reference",
        "",
        "Generated from `setup-assist --help` by `scripts/gen_cli_docs.py`; every command also",
        "takes `-v/--verbose` and `-q/--quiet`. Exit codes: 0 ok, 1 findings or an error in the input,",
        "2 usage error or unreadable input, 3 internal error, 130 interrupted.",
        "",
        "```text",
        _help(["--help"]),
        "```",
    ]
    for name in COMMANDS:
        out += ["", f"## `setup-assist {name}`", "", "```text", _help([name, "--help"]), "```"]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    Path(__file__).resolve().parents[1].joinpath("docs", "cli.md").write_text(render())
