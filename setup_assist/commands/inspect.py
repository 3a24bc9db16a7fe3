"""``setup-assist inspect``: load a robot description and show what MoveIt would see."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import add_model_arguments, emit_json, load_robot_from_args

NAME = "inspect"
HELP = "load a URDF/xacro and print its links, joints, bounds, collision geometry and diagnostics"
EXAMPLES = """\
  setup-assist inspect robots/demo_arm/urdf/demo_arm.urdf.xacro
  setup-assist inspect robots/demo_arm/urdf/demo_arm.urdf.xacro --xacro-arg with_gripper:=false --json
  setup-assist inspect panda.urdf --package-path example-robot-data=/path/to/share/example-robot-data
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``inspect``'s options."""
    add_model_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")


def run(args: argparse.Namespace) -> int:
    """Load and print; exit 0 on success."""
    from setup_assist.model.summary import format_summary, summarize

    model = load_robot_from_args(args)
    s = summarize(model)
    if args.json:
        emit_json(s, "-")
    elif not args.quiet:
        sys.stdout.write(format_summary(s))
    return 0
