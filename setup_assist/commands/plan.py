"""``setup-assist plan``: plan a motion with a MoveIt config package, without ROS."""

from __future__ import annotations

import argparse
import sys

from setup_assist.commands._common import emit_json, to_stdout
from setup_assist.commands._sensing import add_pointcloud_arguments, describe_octomap, octomap_from_args

NAME = "plan"
HELP = "plan a collision-free, time-parameterized motion with a MoveIt config package (OMPL, no ROS)"
EXAMPLES = """\
  setup-assist plan out/demo_arm_moveit_config --package-path robots --group arm --start home --goal-joints joint_1=1.0,joint_2=0.3
  setup-assist plan panda_moveit_config --group arm --start ready --goal extended --planner RRTConnect --json plan.json
  setup-assist plan panda_moveit_config --group arm --start ready --goal-pose 0.4,0.2,0.5,1,0,0,0 --scene table.scene
  setup-assist plan panda_moveit_config --group arm --start ready --goal-pose 0.3,0,0.5,1,0,0,0 --cartesian --eef-step 0.005
  setup-assist plan panda_moveit_config --group arm --start ready --goal left --scene pick.yaml --attach box --attach tool:panda_hand
  setup-assist plan PKG --group arm --start ready --goal extended --package-path example-robot-data=/path/to/share/example-robot-data
  setup-assist plan panda_moveit_config --group arm --start ready --goal extended --pipeline pilz --planner PTP --execute
  setup-assist plan panda_moveit_config --group arm --start ready --goal-pose 0.3,0.2,0.5,1,0,0,0 --pipeline pilz --planner LIN
  setup-assist plan panda_moveit_config --group arm --start ready --goal-pose 0.3,0.2,0.5,1,0,0,0 --pipeline pilz --planner CIRC --via-pose 0.35,0.1,0.55
  setup-assist plan panda_moveit_config --group arm --start ready --goal extended --time-parameterization toppra
  setup-assist plan dual_arm_panda_moveit_config --group left_panda_arm --goal ready --urdf config/panda.urdf.xacro --srdf config/panda.srdf
  setup-assist plan panda_moveit_config --sequence lin_corners.yaml --json sequence.json
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``plan``'s options."""
    parser.add_argument("package", metavar="PKG", help="MoveIt config package directory")
    parser.add_argument("--group", "-g", help="planning group (SRDF); required unless --request or --sequence gives it")
    s = parser.add_mutually_exclusive_group()
    s.add_argument(
        "--start",
        metavar="POSE",
        help="start at this named pose (SRDF group_state); default: the package's initial positions "
        "(ros2_control initial_value / initial_positions.yaml), else MoveIt's default state",
    )
    s.add_argument("--start-joints", metavar="J=V,...", help="start joint values (others: the default start state)")
    gl = parser.add_mutually_exclusive_group()
    gl.add_argument("--goal", metavar="POSE", help="goal named pose")
    gl.add_argument("--goal-joints", metavar="J=V,...", help="goal joint values (others: as in the start)")
    gl.add_argument(
        "--goal-pose", metavar="x,y,z,qx,qy,qz,qw", help="goal pose of the group's tip link in the planning frame (IK)"
    )
    p = parser.add_argument_group("planning")
    p.add_argument(
        "--planner",
        metavar="NAME",
        help="planner config (ompl_planning.yaml) or type; default: the group's default_planner_config",
    )
    p.add_argument("--time", type=float, default=5.0, metavar="T", help="allowed planning time [s] (default 5)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    p.add_argument("--ik-link", metavar="LINK", help="link placed by --goal-pose (default: the group's tip)")
    p.add_argument("--velocity-scaling", type=float, metavar="F", help="override default_velocity_scaling_factor")
    p.add_argument(
        "--acceleration-scaling", type=float, metavar="F", help="override default_acceleration_scaling_factor"
    )
    p.add_argument("--no-time-parameterization", action="store_true", help="return the geometric path only")
    p.add_argument(
        "--pipeline",
        choices=("ompl", "pilz"),
        default="ompl",
        help="planning pipeline: ompl (sampling-based) or pilz (PTP/LIN/CIRC via --planner); default ompl",
    )
    p.add_argument(
        "--time-parameterization",
        choices=("totg", "toppra"),
        help="time-optimal step of the adapter chain: totg (MoveIt's, default) or toppra",
    )
    cv = p.add_mutually_exclusive_group()
    cv.add_argument("--via-pose", metavar="x,y,z[,qx,qy,qz,qw]", help="Pilz CIRC: a point the arc passes through")
    cv.add_argument("--center-pose", metavar="x,y,z[,qx,qy,qz,qw]", help="Pilz CIRC: the center of the arc")
    p.add_argument(
        "--execute",
        action="store_true",
        help="send the trajectory to simulated controllers built from moveit_controllers.yaml and ros2_controllers.yaml",
    )
    c = parser.add_argument_group("cartesian")
    c.add_argument("--cartesian", action="store_true", help="move the tip in a straight line to --goal-pose")
    c.add_argument("--eef-step", type=float, default=0.01, metavar="M", help="Cartesian step [m] (default 0.01)")
    c.add_argument(
        "--jump-threshold",
        type=float,
        default=2.0,
        metavar="R",
        help="relative joint-space jump threshold (default 2.0; 0 is refused)",
    )
    w = parser.add_argument_group("world")
    w.add_argument("--scene", metavar="FILE", help="collision objects: MoveIt .scene file or YAML list")
    w.add_argument(
        "--padding", type=float, default=0.0, metavar="M", help="clearance [m] kept from world objects (default 0)"
    )
    add_attach_argument(w)
    w.add_argument(
        "--geometry",
        choices=("mesh", "hull", "decomposed"),
        default="mesh",
        help="robot collision geometry (default mesh, as MoveIt)",
    )
    add_pointcloud_arguments(parser)  # 22b: --pointcloud, --sensor-origin, --sensor-frame
    add_request_arguments(parser)
    _add_sequence_arguments(parser)
    _add_mobile_base_arguments(parser)
    o = parser.add_argument_group("output")
    o.add_argument("--json", metavar="OUT", help="write the trajectory JSON here ('-' for stdout)")
    add_package_model_arguments(parser)


# --- request files (--request) ------------------------------------------------------------------


def add_request_arguments(parser: argparse.ArgumentParser) -> None:
    """``--request FILE.yaml``: a moveit_msgs/MotionPlanRequest as ``ros2 action send_goal`` takes it."""
    r = parser.add_argument_group("request file")
    r.add_argument(
        "--request",
        metavar="FILE.yaml",
        help="plan a moveit_msgs/MotionPlanRequest (or a MoveGroup goal {request: ...}) in ros2 action send_goal's "
        "YAML form: its group, start state, goal and path constraints, pipeline, planner, time and scaling factors "
        "(instead of --group/--start/--goal/--planner/--pipeline/--time/--*-scaling)",
    )


def _check_goal_arguments(args: argparse.Namespace, UsageError) -> None:  # noqa: N803 - the error class
    """Without --request: --group and one goal are required; with it, the file gives them."""
    goal_given = bool(args.goal or args.goal_joints or args.goal_pose)
    if not getattr(args, "request", None):
        if not args.group:
            raise UsageError("the following arguments are required: --group/-g (or give --request or --sequence FILE.yaml)")
        if not goal_given:
            raise UsageError("one of the arguments --goal --goal-joints --goal-pose is required (or give --request or --sequence FILE.yaml)")
        return
    clash = [f for f, v in (("--start", args.start), ("--start-joints", args.start_joints), ("--goal", args.goal),
                            ("--goal-joints", args.goal_joints), ("--goal-pose", args.goal_pose), ("--planner", args.planner),
                            ("--via-pose", args.via_pose), ("--center-pose", args.center_pose)) if v]
    if clash:
        raise UsageError(f"--request gives the start, goal and planner: leave out {', '.join(clash)}")
    if args.pipeline != "ompl" or args.velocity_scaling is not None or args.acceleration_scaling is not None or args.time != 5.0:
        raise UsageError("--request gives the pipeline, planning time and scaling factors: leave out --pipeline, --time, --velocity-scaling, --acceleration-scaling")


def _request_spec(args: argparse.Namespace, pm):
    """The request file resolved against the package (group checked against --group)."""
    from dataclasses import replace

    from setup_assist.errors import UsageError
    from setup_assist.runtime.request_msg import read_request_file, to_plan_spec

    spec = to_plan_spec(pm, read_request_file(args.request))
    req = spec.request
    if args.group and args.group != req.group:
        raise UsageError(f"--group {args.group} but the request file plans group_name '{req.group}'")
    if args.ik_link:
        req = replace(req, ik_link=args.ik_link)
    if args.cartesian:
        if req.goal_pose is None:
            raise UsageError("--cartesian with --request needs a pose goal (a position and an orientation constraint)")
        if spec.pipeline != "ompl":
            raise UsageError("--cartesian plans a Cartesian path: the request's pipeline_id must be empty or ompl")
        req = replace(req, cartesian=True, eef_step=args.eef_step, jump_threshold=args.jump_threshold)
    args.group = req.group
    return replace(spec, request=req)


def add_package_model_arguments(parser: argparse.ArgumentParser) -> None:
    """The "robot model" group of commands that read a config package (plan, validate)."""
    m = parser.add_argument_group("robot model")
    m.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="xacro argument (repeatable; overrides .setup_assistant's)",
    )
    m.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="NAME=DIR|DIR",
        help="where a ROS package lives, or a directory to scan (repeatable); the config package's siblings are found automatically",
    )
    add_file_override_arguments(m)


def add_file_override_arguments(group) -> None:
    """``--urdf``, ``--srdf``, ``--controllers``: files to use instead of what discovery finds (validate, plan)."""
    group.add_argument(
        "--urdf", metavar="FILE", help="robot description to use instead of the one MoveIt's rules find (URDF or xacro)"
    )
    group.add_argument("--srdf", metavar="FILE", help="SRDF (or .srdf.xacro) to use instead of the package's")
    group.add_argument(
        "--controllers", metavar="FILE", help="moveit_controllers.yaml to use instead of the package's"
    )


def package_options_from_args(args: argparse.Namespace):
    """:class:`~setup_assist.runtime.package.PackageOptions` from ``--package-path``/``--xacro-arg``/overrides."""
    from setup_assist.model import parse_xacro_args
    from setup_assist.runtime.package import PackageOptions

    return PackageOptions(
        package_paths=tuple(args.package_path),
        xacro_args=parse_xacro_args(args.xacro_arg),
        urdf=getattr(args, "urdf", None),
        srdf=getattr(args, "srdf", None),
        controllers=getattr(args, "controllers", None),
    )


def run(args: argparse.Namespace) -> int:
    """Plan; exit 0 on success, 1 when no plan was found or the request was refused."""
    import numpy as np

    from setup_assist.errors import UsageError
    from setup_assist.runtime import (
        PlanOptions,
        PlanRequest,
        StateValidity,
        ValidityOptions,
        load_planning_model,
        run_request,
    )
    from setup_assist.runtime.adapters import read_adapter_chain
    from setup_assist.runtime.request import parse_joint_values, parse_pose
    from setup_assist.runtime.scene import load_scene, resolve_frames

    if args.padding < 0:
        raise UsageError(f"--padding must be >= 0, got {args.padding}")
    if args.sequence:
        if args.request:
            raise UsageError("--sequence and --request are two kinds of request: give one")
        return _run_sequence(args)
    _check_goal_arguments(args, UsageError)
    if args.cartesian and not args.goal_pose and not args.request:
        raise UsageError("--cartesian needs --goal-pose")
    aux, aux_kind = _aux_point(args, UsageError)
    start = parse_joint_values(args.start_joints, "--start-joints") if args.start_joints else args.start
    goal = parse_joint_values(args.goal_joints, "--goal-joints") if args.goal_joints else args.goal
    goal_pose = parse_pose(args.goal_pose) if args.goal_pose else None
    pm = load_planning_model(args.package, package_options_from_args(args))
    for what, line, why in getattr(pm.srdf, "skipped", ()):  # srdfdom skips these too; plan with the rest
        loc = f"{pm.srdf.path}:{line}" if line else str(pm.srdf.path)
        sys.stderr.write(f"{loc}: warning: {what} is skipped: {why}\n")
    spec = _request_spec(args, pm) if args.request else None
    if spec is not None:
        start = spec.request.start
    world = []
    if args.attach and not args.scene:
        raise UsageError("--attach needs --scene: the objects it attaches are world objects of the scene file")
    if args.scene:
        from setup_assist.runtime.robot import state_from

        q0 = state_from(pm, args.group, start, pm.start_state())
        frames = tuple({v.parent_frame for v in pm.srdf.virtual_joints} | {pm.model.root_link, "world"})
        world = resolve_frames(load_scene(args.scene), pm.model, q0, frames)
        world = attach_from_args(pm, args, world, q0)
    world, octomap = _sensed_world(args, pm, start, world)  # 22b
    validity = StateValidity(pm, world, ValidityOptions(geometry=args.geometry, padding=args.padding))
    options = PlanOptions(
        planner=args.planner,
        time=args.time,
        seed=args.seed,
        velocity_scaling=args.velocity_scaling,
        acceleration_scaling=args.acceleration_scaling,
        parameterize=not args.no_time_parameterization,
        time_parameterization=args.time_parameterization,
        adapters=read_adapter_chain(pm.layout, "ompl" if (spec.pipeline if spec else args.pipeline) == "ompl" else "pilz_industrial_motion_planner"),
        pipeline=args.pipeline,
        workspace=_workspace(args),
    )
    req = PlanRequest(
        group=args.group,
        start=start,
        goal=goal,
        goal_pose=goal_pose,
        ik_link=args.ik_link,
        cartesian=args.cartesian,
        eef_step=args.eef_step,
        jump_threshold=args.jump_threshold,
        aux_point=aux,
        aux_kind=aux_kind,
    )
    if spec is not None:
        from setup_assist.runtime.request import plan_spec

        res = plan_spec(pm, spec, validity, options)
    else:
        res = run_request(pm, req, validity, options)
    out = res.to_dict()
    initial = getattr(pm.initial, "source", "MoveIt's default state")
    if spec is not None:
        start_src = f"--request {args.request} over {initial}"
    else:
        start_src = "--start" if args.start else ("--start-joints over " if args.start_joints else "") + initial
    if isinstance(out, dict):
        out["start_state_source"] = start_src
        out["attached_objects"] = attached_summary(validity.scene)
        if octomap is not None:  # 22b
            out["octomap"] = octomap.to_dict()
    if octomap is not None and not args.quiet and not to_stdout(args.json):  # 22b
        sys.stdout.write(describe_octomap(octomap) + "\n")
    exe_ok = True
    if args.execute:
        exe_ok, exe = _execute(pm, args.group, res)
        out["execution"] = exe
    if args.json:
        emit_json(out, args.json)
    if hasattr(res, "fraction"):
        if not args.quiet and not to_stdout(args.json):
            n = len(res.path)
            dur = f", {res.trajectory.duration:.3f} s" if res.trajectory is not None else ""
            sys.stdout.write(f"cartesian path: {res.fraction * 100:.1f}% achieved, {n} waypoints{dur}")
            sys.stdout.write(f" ({res.message})\n" if res.message else "\n")
            if args.execute and "execution" in out:
                _print_execution(out["execution"])
        return 0 if res.fraction >= 1.0 - 1e-9 and exe_ok else 1
    ok = res.success and exe_ok
    if not args.quiet and not to_stdout(args.json):
        if res.success:
            t = res.trajectory
            dur = f", duration {t.duration:.3f} s, {len(t.time_from_start)} points" if t is not None else ""
            kind = f"geometric::{res.planner_type}" if res.pipeline == "ompl" else res.planner_type
            check = f"; dense re-check of {res.dense_states} states passed" if res.pipeline == "ompl" else ""
            sys.stdout.write(
                f"planned {res.group} with {res.planner} ({kind}) in {res.planning_time_s * 1000:.1f} ms: "
                f"{len(res.path)} waypoints{dur}{check}\n"
                f"  start state: {start_src}\n"
            )
            steps = res.facts.get("time_parameterization")
            if steps is not None or res.adapters:
                sys.stdout.write(
                    f"  adapters: {', '.join(res.adapters) or '(none)'}; timing: {', '.join(steps) if steps else 'untimed' if res.pipeline == 'ompl' else 'pilz'}\n"
                )
            pcm = res.facts.get("path_constraints")
            if pcm:
                how = "OMPL's ProjectedStateSpace" if pcm == "projected" else "rejection in joint space"
                sys.stdout.write(f"  path constraints: met by every dense re-check state ({how})\n")
            for n in res.facts.get("notes", []):
                sys.stdout.write(f"  note: {n}\n")
            for a in validity.scene.attached:
                sys.stdout.write(f"  attached: {a.name} on {a.link} (touch links: {', '.join(a.touch_links)})\n")
            if t is not None:
                v = np.max(np.abs(t.velocities), axis=0)
                sys.stdout.write(
                    "  peak |velocity| per joint: " + ", ".join(f"{n}={x:.3g}" for n, x in zip(t.joint_names, v)) + "\n"
                )
        else:
            sys.stdout.write(f"planning failed ({res.status}): {res.message}\n")
        if args.execute and "execution" in out:
            _print_execution(out["execution"])
    return 0 if ok else 1


# --- attached objects (--attach) -------------------------------------------------------------


def add_attach_argument(group) -> None:
    """``--attach OBJECT[:LINK]`` (repeatable)."""
    group.add_argument(
        "--attach",
        action="append",
        default=[],
        metavar="OBJECT[:LINK]",
        help="attach this --scene object to LINK at the start state before planning (repeatable); LINK defaults "
        "to the parent link of the group's end effector (SRDF); touch links: the end effector group's links",
    )


def attach_from_args(pm, args: argparse.Namespace, world, q0):
    """The :class:`~setup_assist.runtime.scene.PlanningScene` of ``world`` with ``--attach`` applied at ``q0``."""
    from setup_assist.errors import PlanningError, UsageError
    from setup_assist.runtime.scene import PlanningScene, end_effector_of

    scene = PlanningScene.of(world, pm)
    for spec in args.attach:
        obj, sep, link = spec.rpartition(":")
        if not sep:
            obj, link = spec, ""
        if not obj:
            raise UsageError(f"--attach {spec!r}: expected OBJECT or OBJECT:LINK")
        if not link:
            ee = end_effector_of(pm, args.group)
            if ee is None:
                names = ", ".join(f"{e.name} (group {e.group}, parent_link {e.parent_link})" for e in pm.srdf.end_effectors)
                raise PlanningError(
                    f"--attach {obj}: group '{args.group}' has no end effector in the SRDF, so there is no default link; "
                    f"give one: --attach {obj}:LINK (end effectors: {names or 'none'})",
                    path=pm.layout.srdf_path,
                )
            link = ee.parent_link
        scene = scene.attach(pm, obj, link, q0)
    return scene


def attached_summary(scene) -> list[dict]:
    """``--json``'s ``attached_objects``: name, link, touch links, shapes (pose in the link frame)."""
    from setup_assist.runtime.scene import pose_xyzq

    return [
        {
            "name": a.name,
            "link": a.link,
            "touch_links": list(a.touch_links),
            "shapes": [{"name": o.name, "type": o.kind, "size": list(o.size), "pose": pose_xyzq(o.pose)} for o in a.shapes],
        }
        for a in scene.attached
    ]


def _sensed_world(args: argparse.Namespace, pm, start, world):
    """22b: ``(world with the --pointcloud octomap, octomap)``; ``(world, None)`` without a cloud."""
    if not args.pointcloud:
        octomap_from_args(args, pm, None)  # refuses --sensor-origin/--sensor-frame alone
        return world, None
    from dataclasses import replace

    from setup_assist.runtime.robot import state_from
    from setup_assist.runtime.scene import PlanningScene

    q0 = state_from(pm, args.group, start, pm.start_state())
    scene = PlanningScene.of(world, pm)
    om = octomap_from_args(args, pm, q0, scene)
    return replace(scene, octomap=om), om


def _aux_point(args: argparse.Namespace, UsageError):  # noqa: N803 - the error class
    """CIRC's interim/center point from ``--via-pose`` / ``--center-pose`` (position only)."""
    import numpy as np

    text, kind = (args.via_pose, "interim") if args.via_pose else (args.center_pose, "center")
    if text is None:
        if args.pipeline == "pilz" and (args.planner or "").upper() == "CIRC":
            raise UsageError("--planner CIRC needs --via-pose or --center-pose")
        return None, "interim"
    if args.pipeline != "pilz":
        raise UsageError("--via-pose / --center-pose are for --pipeline pilz --planner CIRC")
    try:
        vals = [float(x) for x in text.replace(" ", ",").split(",") if x]
    except ValueError:
        vals = []
    if len(vals) not in (3, 7):
        flag = "--via-pose" if kind == "interim" else "--center-pose"
        raise UsageError(f"{flag} {text!r}: expected x,y,z or x,y,z,qx,qy,qz,qw")
    return np.array(vals[:3]), kind


def _execute(pm, group: str, res) -> tuple[bool, dict]:
    """Controller checks for the group, then the simulated execution of the trajectory."""
    from setup_assist.runtime.execution import check_execution, read_execution_config, simulate_execution

    if pm.layout.yaml.get("controllers") is None:
        return False, {"success": False, "status": "CONTROL_FAILED", "message": "the package has no moveit_controllers.yaml"}
    cfg = read_execution_config(pm.layout, pm.model)
    pm.group(group)
    errs = [d for d in check_execution(cfg, pm, (group,)) if d.severity == "error"]
    if errs:
        return False, {
            "success": False,
            "status": "CONTROL_FAILED",
            "message": "; ".join(str(d) for d in errs),
            "findings": [{"code": d.code, "message": d.message, "path": d.path, "line": d.line} for d in errs],
        }
    traj = getattr(res, "trajectory", None)
    if traj is None:
        return False, {"success": False, "status": "CONTROL_FAILED", "message": "no timed trajectory to execute"}
    r = simulate_execution(cfg, traj)
    return r.success, r.to_dict()


def _print_execution(exe: dict) -> None:
    if exe.get("success"):
        err = exe.get("max_tracking_error", {})
        worst = max(err.items(), key=lambda kv: kv[1], default=("-", 0.0))
        sys.stdout.write(
            f"executed on {', '.join(exe['controllers'])}: {exe['status']} at {exe['finished_at_s']:.3f} s "
            f"(MoveIt allows {exe['allowed_s']:.3f} s); max tracking error {worst[1]:.4g} on {worst[0]}\n"
        )
    else:
        sys.stdout.write(f"execution failed ({exe.get('status')}): {exe.get('message')}\n")


# ---------------------------------------------------------------------------------------------
# --sequence (Pilz MotionSequenceRequest)

_SEQUENCE_CONFLICTS = (
    ("goal", "--goal"), ("goal_joints", "--goal-joints"), ("goal_pose", "--goal-pose"), ("cartesian", "--cartesian"),
    ("via_pose", "--via-pose"), ("center_pose", "--center-pose"), ("planner", "--planner"),
)  # fmt: skip


def _add_sequence_arguments(parser: argparse.ArgumentParser) -> None:
    q = parser.add_argument_group("pilz sequence")
    q.add_argument(
        "--sequence",
        metavar="FILE.yaml",
        help="plan a Pilz motion sequence (MoveGroupSequenceAction): PTP/LIN/CIRC items blended by their "
        "blend_radius, always with the Pilz pipeline; the file is a moveit_msgs/MotionSequenceRequest "
        "(items: [{req: MotionPlanRequest, blend_radius}]), a whole MoveGroupSequence goal, or items in a short "
        "form (docs/planning.md); --start/--start-joints set the first item's start",
    )


def _run_sequence(args: argparse.Namespace) -> int:
    """``--sequence``: plan the items with Pilz, blend them, print or write the trajectories."""
    from setup_assist.errors import UsageError
    from setup_assist.runtime import StateValidity, ValidityOptions, load_planning_model
    from setup_assist.runtime.pilz.sequence import plan_sequence
    from setup_assist.runtime.pilz.sequence_file import load_sequence
    from setup_assist.runtime.pilz.sequence_req import resolve_sequence
    from setup_assist.runtime.request import parse_joint_values
    from setup_assist.runtime.robot import state_from
    from setup_assist.runtime.scene import load_scene, resolve_frames

    for attr, flag in _SEQUENCE_CONFLICTS:
        if getattr(args, attr, None):
            raise UsageError(f"{flag} does not go with --sequence: each item of the file has its own goal and planner")
    if args.execute:
        raise UsageError("--execute does not go with --sequence yet: write the trajectories with --json")
    seq = load_sequence(args.sequence)
    pm = load_planning_model(args.package, package_options_from_args(args))
    seq = resolve_sequence(pm, seq)
    if args.group and any(it.group != args.group for it in seq.items):
        bad = next(it for it in seq.items if it.group != args.group)
        raise UsageError(f"--group {args.group}: item {bad.index} of {args.sequence} is for group '{bad.group}'")
    g0 = seq.items[0].group
    base = pm.start_state()
    if args.start_joints:
        start = state_from(pm, g0, parse_joint_values(args.start_joints, "--start-joints"), base)
    elif args.start:
        start = state_from(pm, g0, args.start, base)
    else:
        start = state_from(pm, g0, seq.items[0].start, base)
    world = []
    if args.scene:
        frames = tuple({v.parent_frame for v in pm.srdf.virtual_joints} | {pm.model.root_link, "world"})
        world = resolve_frames(load_scene(args.scene), pm.model, start, frames)
    validity = StateValidity(pm, world, ValidityOptions(geometry=args.geometry, padding=args.padding))
    res = plan_sequence(
        pm, seq, validity, start=start, velocity_scaling=args.velocity_scaling, acceleration_scaling=args.acceleration_scaling
    )
    out = res.to_dict()
    if args.json:
        emit_json(out, args.json)
    if not args.quiet and not to_stdout(args.json):
        if res.success:
            sys.stdout.write(
                f"planned a sequence of {len(seq.items)} items in {res.planning_time_s * 1000:.1f} ms: "
                + "; ".join(f"{g}: {len(t.time_from_start)} points, {t.duration:.3f} s" for g, t in res.trajectories)
                + "\n"
            )
            radii = res.facts.get("blend_radii", [])
            if any(radii):
                sys.stdout.write("  blended: " + ", ".join(f"item {i} r={r:g} m" for i, r in enumerate(radii) if r) + "\n")
        else:
            sys.stdout.write(f"sequence failed ({res.status}, {res.error_code}): {res.message}\n")
        for n in res.notes:
            sys.stdout.write(f"  note: {n}\n")
    return 0 if res.success else 1


# ---------------------------------------------------------------------------------------------
# planar / floating joints in groups (mobile bases)


def _add_mobile_base_arguments(parser: argparse.ArgumentParser) -> None:
    b = parser.add_argument_group("mobile base")
    b.add_argument(
        "--workspace",
        metavar="minx,miny,minz,maxx,maxy,maxz",
        help="bounds of planar/floating joints' translations (MotionPlanRequest workspace_parameters; "
        "default: joint_limits.yaml's, else a 2 m cube around the planning frame's origin)",
    )


def _workspace(args: argparse.Namespace):
    from setup_assist.errors import UsageError

    text = getattr(args, "workspace", None)
    if text is None:
        return None
    try:
        vals = tuple(float(x) for x in text.replace(" ", ",").split(",") if x)
    except ValueError:
        vals = ()
    if len(vals) != 6 or any(vals[i] > vals[i + 3] for i in range(3)):
        raise UsageError(f"--workspace {text!r}: expected minx,miny,minz,maxx,maxy,maxz with each min <= max")
    return vals
