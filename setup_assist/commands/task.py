"""``setup-assist task``: plan a pick and place with a MoveIt config package, in MTC's demo shape."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import emit_json, to_stdout

NAME = "task"
HELP = "plan a pick-and-place task (MoveIt Task Constructor's demo stages) with a MoveIt config package"
EXAMPLES = """\
  setup-assist task panda_moveit_config --scene table.yaml --pick box --place 0.5,0.3,0.42
  setup-assist task panda_moveit_config --task pick_place.yaml --json solution.json
  setup-assist task out/demo_arm_moveit_config --package-path robots --scene table.yaml --pick box --place 0.5,-0.3,0.02 --start ready
  setup-assist task PKG --scene s.yaml --pick can --place 0.4,0,0.1 --open-pose open --close-pose close --angle-step 15
  setup-assist task PKG --task pick_place.yaml --seed 3 --time 2 --planner RRTConnect
exit codes: 0 solved, 1 a stage failed (the message names the stage, what was tried and what to look at), 2 usage error
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``task``'s options."""
    from setup_assist.commands.plan import add_package_model_arguments

    parser.add_argument("package", metavar="PKG", help="MoveIt config package directory")
    t = parser.add_argument_group("task (a --task file, or the flags; flags override the file)")
    t.add_argument("--task", metavar="FILE", help="task YAML file (same keys as these flags; see docs/planning.md)")
    t.add_argument("--scene", metavar="FILE", help="world: MoveIt .scene file or YAML list (must hold the object to pick)")
    t.add_argument("--pick", metavar="OBJECT", help="id of the scene object to pick (a box, cylinder or sphere)")
    t.add_argument("--place", metavar="x,y,z[,qx,qy,qz,qw]", help="where the object goes (its pose in the planning frame)")
    t.add_argument("--group", "-g", metavar="G", help="arm group (default: the SRDF end effector's parent_group)")
    t.add_argument("--start", metavar="POSE", help="named pose of the arm to start from (default: the package's start state)")
    t.add_argument("--home", metavar="POSE", help="named pose to return to (default: the start)")
    h = parser.add_argument_group("hand (default: from the SRDF; see docs/planning.md, 'Pick and place')")
    h.add_argument("--eef", metavar="NAME", help="SRDF end effector (default: the one whose parent_group is the arm)")
    h.add_argument("--open-pose", metavar="POSE", help="hand group state used as open (default: the one named open)")
    h.add_argument("--close-pose", metavar="POSE", help="hand group state used as closed (default: the one named close)")
    h.add_argument("--ik-link", metavar="LINK", help="IK frame and attach link (default: the end effector's parent_link)")
    h.add_argument("--grasp-link", metavar="LINK", help="the object's centre goes to this link's origin (default: from the fingers' geometry)")
    h.add_argument("--approach-axis", metavar="x,y,z", help="approach axis in the IK link's frame (default: palm to fingers)")
    h.add_argument("--angle-step", type=float, metavar="DEG", help="grasp sampling step about the vertical [deg] (default 30)")
    d = parser.add_argument_group("distances [m] as min,max (default 0.05,0.12)")
    for name in ("approach", "lift", "lower", "retreat"):
        d.add_argument(f"--{name}", metavar="MIN,MAX", help=f"{name} distance range")
    d.add_argument("--support", action="append", metavar="OBJECT", help="object the object rests on (repeatable; default: those it touches)")
    p = parser.add_argument_group("planning")
    p.add_argument("--time", type=float, metavar="T", help="OMPL planning time per Connect stage [s] (default 5)")
    p.add_argument("--planner", metavar="NAME", help="planner config (default: the arm group's default_planner_config)")
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default 0)")
    p.add_argument("--geometry", choices=("mesh", "hull", "decomposed"), help="robot collision geometry (default mesh, as MoveIt)")
    o = parser.add_argument_group("output")
    o.add_argument("--json", metavar="OUT", help="write the whole solution (every stage's trajectory) here ('-' for stdout)")
    add_package_model_arguments(parser)


def spec_from_args(args: argparse.Namespace):
    """The :class:`~setup_assist.runtime.task.TaskSpec` from ``--task`` and the flags."""
    from setup_assist.errors import UsageError
    from setup_assist.runtime.task.spec import TaskSpec, load_task_file, parse_numbers

    ov: dict = {}
    for k in ("scene", "pick", "group", "start", "home", "eef", "open_pose", "close_pose", "ik_link", "grasp_link", "time", "planner", "seed", "geometry", "angle_step"):
        v = getattr(args, k, None)
        if v is not None:
            ov[k] = v
    if args.place is not None:
        ov["place"] = parse_numbers(args.place, "--place", (3, 7))
    if args.approach_axis is not None:
        ov["approach_axis"] = parse_numbers(args.approach_axis, "--approach-axis", (3,))
    for k in ("approach", "lift", "lower", "retreat"):
        v = getattr(args, k)
        if v is not None:
            ov[k] = parse_numbers(v, f"--{k}", (2,))
    if args.support:
        ov["support"] = tuple(args.support)
    if args.task:
        return load_task_file(args.task, **ov)
    missing = [f"--{k}" for k in ("scene", "pick", "place") if k not in ov]
    if missing:
        raise UsageError(f"give --task FILE, or {', '.join(missing)}")
    return TaskSpec(**ov)


def run(args: argparse.Namespace) -> int:
    """Solve the task; 0 solved, 1 a stage failed."""
    from setup_assist.commands.plan import package_options_from_args
    from setup_assist.runtime import load_planning_model
    from setup_assist.runtime.task import solve_task
    from setup_assist.runtime.task.solve import task_world

    spec = spec_from_args(args)
    pm = load_planning_model(args.package, package_options_from_args(args))
    world = task_world(pm, spec)
    sol = solve_task(pm, spec, world)
    if args.json:
        emit_json(sol.to_dict(pm), args.json)
    if not args.quiet and not to_stdout(args.json):
        sys.stdout.write(format_solution(sol))
    return 0 if sol.success else 1


def format_solution(sol) -> str:
    """The text report: the hand's choices, one line per stage, the failure."""
    out = []
    h = sol.hand
    if h is not None:
        out.append(f"arm '{h.arm}', end effector '{h.eef}' (hand group '{h.hand_group}', IK frame and attach link {h.ik_link})")
        out.append(f"  open pose '{h.open_pose}': {h.open_reason}; close pose '{h.close_pose}': {h.close_reason}")
        for n in h.notes:
            out.append(f"  {n}")
    for i, s in enumerate(sol.stages, 1):
        dur = f"{s.trajectory.duration:6.2f} s" if s.trajectory is not None else " " * 8
        extra = s.facts.get("change") or s.facts.get("grasp") or (f"{s.facts['distance_m'] * 100:.1f} cm" if "distance_m" in s.facts else "")
        out.append(f"  {i:2d} {s.name:34s} {s.kind:19s} {s.planner:24s} {s.time_s * 1000:8.1f} ms {dur}  {extra}".rstrip())
    if sol.success:
        out.append(f"solved in {sol.time_s:.2f} s with grasp {sol.grasp.label}; {len(sol.stages)} stages")
    else:
        out.append(sol.failure.summary() if sol.failure else "failed")
    return "\n".join(out) + "\n"
