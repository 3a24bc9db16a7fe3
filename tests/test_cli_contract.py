"""The CLI contract: every subcommand has --help with examples, -v/-q, and clean usage errors."""

from __future__ import annotations

import logging
import subprocess
import sys

import pytest

from setup_assist.cli import COMMANDS, build_parser, main


def test_every_command_is_registered():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(COMMANDS)


@pytest.mark.parametrize("name", COMMANDS)
def test_help_has_examples_and_common_flags(name, capsys):
    with pytest.raises(SystemExit) as e:
        main([name, "--help"])
    out = capsys.readouterr().out
    assert e.value.code == 0
    assert "examples:" in out and f"setup-assist {name}" in out
    assert "--verbose" in out and "--quiet" in out


def test_no_command_is_a_usage_error(capsys):
    assert main([]) == 2


def test_unknown_flag_is_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["inspect", "x.urdf", "--no-such-flag"])
    assert e.value.code == 2



def test_console_script_runs_without_traceback(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='hinge'/></robot>")
    r = subprocess.run([sys.executable, "-m", "setup_assist", "inspect", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and "hinge" in r.stderr and "Traceback" not in r.stderr


def test_parser_does_not_import_heavy_stages():
    code = (
        "import sys; from setup_assist.cli import build_parser; build_parser(); "
        "heavy = [m for m in ('trimesh', 'scipy', 'setup_assist.emit', 'ompl', 'pinocchio', 'matplotlib') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == ""


def test_cli_reference_lists_every_option():
    """docs/cli.md (scripts/gen_cli_docs.py) is in step with the parser."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        head = f"## `setup-assist {name}`"
        assert head in text, f"{name} missing from docs/cli.md: run scripts/gen_cli_docs.py"
        section = text.split(head, 1)[1].split("\n## ", 1)[0]
        for action in parser._actions:
            for opt in action.option_strings:
                assert opt in section, f"{name} {opt} missing from docs/cli.md: run scripts/gen_cli_docs.py"


@pytest.mark.parametrize("argv", [["inspect"], ["collisions"], ["generate", "-o", "OUT"], ["decompose", "-o", "OUT"]])
def test_missing_robot_file_is_exit_2(tmp_path, capsys, argv):
    missing = str(tmp_path / "nope.urdf")
    argv = [a.replace("OUT", str(tmp_path / "out")) for a in argv]
    rc = main([argv[0], missing, *argv[1:]])
    err = capsys.readouterr().err
    assert rc == 2 and "does not exist" in err and missing in err


def test_in_process_main_leaves_the_root_logger_as_it_found_it(tmp_path, capsys):
    # main() logs to the stderr of its call; that handler must go when it returns, or a record
    # logged later (another thread, another test) is written to a closed captured stream
    root = logging.getLogger()
    marker = logging.NullHandler()
    root.addHandler(marker)
    handlers, level = root.handlers[:], root.level
    try:
        assert main(["inspect", "-v", str(tmp_path / "nope.urdf")]) == 2
        capsys.readouterr()
        assert root.handlers == handlers and root.level == level
    finally:
        root.removeHandler(marker)
