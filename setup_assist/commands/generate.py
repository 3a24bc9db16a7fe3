"""``setup-assist generate``: a complete MoveIt 2 config package from a URDF/xacro, regenerable."""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack

from setup_assist.choices import ROS_DISTROS
from setup_assist.commands._common import (
    add_model_arguments,
    add_report_argument,
    emit_json,
    load_robot_from_args,
    show_progress,
    to_stdout,
    write_report_from_args,
)
from setup_assist.commands.collisions import (
    add_decision_geometry_arguments,
    add_policy_arguments,
    decision_geometry_from_args,
    stage_progress,
)
from setup_assist.executors import add_executor_arguments, executor_from_args

NAME = "generate"
HELP = "generate a MoveIt 2 config package (SRDF with ACM, kinematics, limits, OMPL, controllers, launch files)"
EXAMPLES = """\
  setup-assist generate robots/demo_arm/urdf/demo_arm.urdf.xacro -o out/demo_arm_moveit_config
  setup-assist generate robot.urdf.xacro -o ws/src/robot_moveit_config --spec robot_spec.yaml --ros-distro humble
  setup-assist generate panda.urdf --package-path SHARE -o panda_moveit_config --samples 20000 --seed 1 --json report.json
  setup-assist generate panda.urdf --package-path example-robot-data=DIR -o panda_moveit_config
  setup-assist generate ~/Downloads/robot.urdf -o ws/src/robot_moveit_config          # copies it in: --vendor-description
  setup-assist generate robot.urdf.xacro --description-package my_robot_description=ws/src/my_robot_description -o pkg
  setup-assist generate robot.urdf.xacro -o robot_moveit_config --report robot_moveit_config/collision_report.html
  setup-assist generate robot.urdf -o pkg --force      # regenerate, replacing files you edited
  setup-assist generate robot.urdf -o pkg --no-falsify --default-hide-limit 1   # MoveIt's plain ACM rules

The ACM follows the collisions command's safety policy (docs/collisions.md): Never on convex
hulls after the targeted search found no collision, Default and Always on the meshes, and a
Default pair that also collides in at least --default-hide-limit of random configurations stays
enabled. When that leaves MoveIt's default state in collision, the inferred 'home' pose (and
initial_positions.yaml) moves to the closest collision-free configuration found (an info
line says so); a pose you give in the spec is never moved.
"""


def _positive_int(s: str) -> int:
    v = int(s)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def _nonneg_int(s: str) -> int:
    v = int(s)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {s}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``generate``'s options."""
    add_model_arguments(parser)
    parser.add_argument(
        "-o", "--output", required=True, metavar="PKG_DIR", help="package directory (created, or regenerated in place)"
    )
    parser.add_argument(
        "--spec",
        metavar="SPEC.yaml",
        help="spec file: groups, poses, controllers, ... to override or add (docs/spec.md)",
    )
    parser.add_argument(
        "--ros-distro",
        choices=ROS_DISTROS,
        default=None,
        help="ROS 2 distribution the files are written for (default: the spec's, else jazzy)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="overwrite files you edited since they were generated (default: write FILE.new)",
    )
    parser.add_argument("--json", metavar="REPORT", help="write a JSON report of what was done ('-' for stdout)")
    add_report_argument(parser)
    d = parser.add_argument_group(
        "robot description in the package (no absolute path is ever written; see docs/generate.md)"
    ).add_mutually_exclusive_group()
    d.add_argument(
        "--description-package",
        metavar="NAME[=DIR]",
        help="refer to the robot file through ROS package NAME (at DIR; default: the package holding the file). "
        "Default without this: the package holding the file, by the name ROS resolves it by",
    )
    d.add_argument(
        "--vendor-description",
        action="store_true",
        help="copy the expanded URDF and its meshes into the package (description/) and refer to them there; "
        "the default for a file that is not inside a ROS package",
    )
    parser.add_argument(
        "--no-self-check",
        action="store_true",
        help="do not load the written package back as MoveIt will (default: load it, and exit 1 when it does not load)",
    )
    g = parser.add_argument_group("collision matrix (ACM)")
    g.add_argument(
        "--samples",
        type=_nonneg_int,
        default=100_000,
        metavar="N",
        help="random samples for Never pairs (default 100000)",
    )
    g.add_argument(
        "--seed",
        type=_nonneg_int,
        default=0,
        metavar="S",
        help="sampling seed (default 0); same inputs + seed = same package",
    )
    add_decision_geometry_arguments(g, parser)
    g.add_argument(
        "--min-collision-fraction",
        type=float,
        default=0.95,
        metavar="F",
        help="Always threshold per 200-sample batch (default 0.95)",
    )
    g.add_argument(
        "--jobs", "-j", type=_positive_int, default=None, metavar="J", help="worker processes (default: all cores)"
    )
    add_policy_arguments(g)
    add_executor_arguments(g)


def _summary(res, out, args) -> None:
    w = res.write
    acm = res.acm
    out.write(f"package {res.package_name} ({res.ros_distro}) in {res.root}\n")
    reasons = ", ".join(f"{n} {r or 'no reason'}" for r, n in acm.counts.items())
    if acm.source == "reused":
        out.write(f"ACM: reused from the existing SRDF (robot and ACM options unchanged): {reasons}\n")
    else:
        from setup_assist.commands.collisions import geometry_text, kept_lines

        m = acm.matrix
        extra = f", {acm.kept_user} User entries kept" if acm.kept_user else ""
        out.write(
            f"ACM: computed from {m.samples} samples (seed {m.seed}, geometry {geometry_text(m)}) in {m.elapsed_s:.1f} s: "
            f"{reasons}{extra}\n"
        )
        for line in kept_lines(m):
            out.write(f"  {line}\n")
    groups = ", ".join(f"{n} ({len(g.variables)} joints)" for n, g in res.semantics.groups.items())
    out.write(f"groups: {groups or '(none)'}\n")
    for note in res.semantics.kept:
        out.write(f"SRDF: {note}\n")
    labels = {
        "created": "wrote",
        "updated": "updated",
        "merged": "updated (merged with its hand-added content)",
        "overwritten": "overwrote (edited, --force)",
        "removed": "removed (no longer generated)",
        "stale": "kept (edited, no longer generated)",
    }
    hand_added = bool(res.semantics.kept) or bool(getattr(acm, "kept_user", 0))
    meshes = "description/meshes/"
    for action in ("created", "updated", "removed"):
        n = sum(1 for a in w.actions if a.action == action and a.path.startswith(meshes))
        if n:
            out.write(f"  {labels[action]} {n} mesh file(s) in {meshes} (the vendored description)\n")
    for a in w.actions:
        if a.path.startswith(meshes) and a.action in ("created", "updated", "removed"):
            continue
        if a.action == "merged" and not hand_added:
            out.write(f"  updated {a.path}\n")
        elif a.action == "kept":
            out.write(f"  kept {a.path}: you edited it; the new version is in {a.new_path} (--force to overwrite)\n")
        elif a.action in labels:
            out.write(f"  {labels[a.action]} {a.path}\n")
    n_same = len(w.by_action("unchanged"))
    if n_same:
        out.write(f"  {n_same} file(s) unchanged\n")
    for d in res.diagnostics:
        if d.severity != "info" or d.code == "home-pose-moved":
            out.write(f"{d}\n")
    flags = "".join(f" --package-path {p}" for p in res.check_package_paths)
    loads = "loads as MoveIt will load it; " if not args.no_self_check else ""
    out.write(f"{loads}check it with: setup-assist validate {res.root}{flags}\n")
    out.write(f"done in {res.elapsed_s:.1f} s\n")


def run(args: argparse.Namespace) -> int:
    """Generate; exit 0 on success."""
    from pathlib import Path

    from setup_assist.emit import DescriptionOptions, GenerateOptions, empty_spec, generate_package, load_spec
    from setup_assist.progress import progress_bar

    decision_geometry = decision_geometry_from_args(args)
    executor = executor_from_args(args)
    description = DescriptionOptions.parse(args.description_package, vendor=args.vendor_description)
    if description.package_dir is not None:  # the robot's package:// URIs may name it too
        args.package_path = [*args.package_path, f"{description.package}={description.package_dir}"]
    spec = load_spec(args.spec) if args.spec else empty_spec()
    model = load_robot_from_args(args)
    opts = GenerateOptions(
        output_dir=Path(args.output),
        spec=spec,
        ros_distro=args.ros_distro,
        samples=args.samples,
        seed=args.seed,
        geometry=args.geometry,
        backend=args.backend,
        jobs=args.jobs,
        min_collision_fraction=args.min_collision_fraction,
        decision_geometry=decision_geometry,
        falsify=args.falsify,
        falsify_restarts=args.falsify_restarts,
        default_hide_limit=args.default_hide_limit,
        force=args.force,
        decomposition_dir=Path(args.decomposition_dir) if args.decomposition_dir else None,
        executor=executor,
        package_paths=tuple(args.package_path),
        description=description,
        verify=not args.no_self_check,
    )
    with ExitStack() as stack:
        stack.enter_context(executor)
        cb = stack.enter_context(progress_bar("collision samples", enabled=show_progress(args), unit="sample"))
        on_stage = stage_progress(stack, args)
        res = generate_package(model, opts, on_progress=cb, on_stage=on_stage)
    if args.json:
        emit_json(res.to_dict(), args.json)
    if not args.quiet and not to_stdout(args.json):
        _summary(res, sys.stdout, args)
    if args.report:
        from setup_assist.srdf import parse_srdf

        srdf_rel = next(p for p in res.files if p.startswith("config/") and p.endswith(".srdf"))
        srdf = parse_srdf(res.root / srdf_rel)  # what is on disk (the report shows the package as written)
        matrix = res.acm.matrix if res.acm.source != "reused" else None
        write_report_from_args(args, model, srdf=srdf, acm=matrix)
    return 0
