"""Trajectory execution through the package's controllers, as MoveIt and ros2_control would do it.

:func:`read_execution_config` builds the simulated controllers from ``moveit_controllers.yaml``
(``moveit_simple_controller_manager``: names, type, ``action_ns``, joints; ``trajectory_execution``
settings) and ``ros2_controllers.yaml`` (controller types, ``command_interfaces`` /
``state_interfaces``, ``constraints``, ``update_rate``), plus the hardware interfaces the
controller manager gets: the ``<ros2_control>`` blocks of the expanded robot description, traced
to the file and line they are written in (:mod:`setup_assist.runtime.ros2_control`).

:func:`check_execution` finds what makes MoveIt's execution fail before anything moves (every id
is an error with file and line):

- ``execution-joint-unowned``: a group joint no controller owns ("Unable to identify any set of
  controllers that can actuate the specified joints");
- ``execution-joint-owned-twice``: two controllers claim a joint (ros2_control refuses to activate
  the second: both claim its command interface);
- ``execution-action-ns``: ``action_ns`` is not the action the ros2 controller serves
  (``follow_joint_trajectory`` for JointTrajectoryController, ``gripper_cmd`` for
  GripperActionController), so MoveIt waits for an action server that never appears;
- ``execution-controller-type``: the MoveIt handle type does not match the ros2 controller type;
- ``execution-interface-missing``: a controller's command/state interface is not declared for the
  joint in the description's ``<ros2_control>`` blocks (the controller fails to activate); the
  finding points at the joint in the block's own file (however deep the include);
- ``execution-partial-goal``: MoveIt would send a controller a subset of its joints while
  ``allow_partial_joints_goal`` is false (the goal is rejected);
- ``execution-duration-scaling``: ``allowed_execution_duration_scaling`` < 1 or a negative
  ``allowed_goal_duration_margin``: MoveIt aborts every trajectory that runs its nominal time.

:func:`simulate_execution` runs a trajectory through the controllers: the controller samples it
at its update rate (linear interpolation between points, as a first approximation of the JTC's
spline), a first-order joint model follows the command (``q̇ = (q_cmd − q)/τ``), the path and
goal tolerances of ``constraints`` are checked as the JTC checks them, and MoveIt's duration
monitoring aborts execution after ``duration × allowed_execution_duration_scaling +
allowed_goal_duration_margin``. The result reports the tracking error per joint.
"""

from __future__ import annotations

from pathlib import Path

from setup_assist.errors import Diagnostic
from setup_assist.runtime.execution_sim import ExecutionResult, simulate_execution
from setup_assist.runtime.execution_types import (
    DEFAULT_MARGIN,
    DEFAULT_SCALING,
    DEFAULT_START_TOLERANCE,
    GRIPPER_INTERFACES,
    ROS2_ACTION,
    Controller,
    ExecutionConfig,
)
from setup_assist.runtime.ros2_control import package_interfaces, read_ros2_control_interfaces


def _num(v, default):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def read_execution_config(layout, model=None) -> ExecutionConfig:
    """The controllers MoveIt would use (see the module doc); findings for unreadable structure.

    ``model``: the package's robot as loaded (expanded): its ``<ros2_control>`` blocks are the
    hardware interfaces (:mod:`setup_assist.runtime.ros2_control`); None reads the package's
    ``config/*.ros2_control.xacro`` and the description file as raw XML.
    """
    diags: list[Diagnostic] = []
    doc = layout.yaml.get("controllers")
    rdoc = layout.yaml.get("ros2_controllers")
    mp = str(doc.path) if doc is not None else None
    rp = str(rdoc.path) if rdoc is not None else None
    data = doc.data if doc is not None and isinstance(doc.data, dict) else {}
    te = data.get("trajectory_execution") if isinstance(data.get("trajectory_execution"), dict) else {}
    scaling = _num(te.get("allowed_execution_duration_scaling"), DEFAULT_SCALING)
    margin = _num(te.get("allowed_goal_duration_margin"), DEFAULT_MARGIN)
    start_tol = _num(te.get("allowed_start_tolerance"), DEFAULT_START_TOLERANCE)
    monitoring = te.get("execution_duration_monitoring", True) is not False
    block, prefix = (
        (data["moveit_simple_controller_manager"], ("moveit_simple_controller_manager",))
        if isinstance(data.get("moveit_simple_controller_manager"), dict)
        else (data, ())
    )
    names = block.get("controller_names") if isinstance(block.get("controller_names"), list) else []
    # ros2 side
    rdata = rdoc.data if rdoc is not None and isinstance(rdoc.data, dict) else {}
    cm = (
        ((rdata.get("controller_manager") or {}).get("ros__parameters") or {})
        if isinstance(rdata.get("controller_manager"), dict)
        else {}
    )
    cm = cm if isinstance(cm, dict) else {}
    update_rate = _num(cm.get("update_rate"), 100.0)
    ctrls: dict[str, Controller] = {}
    for n in names:
        if not isinstance(n, str):
            continue
        ent = block.get(n) if isinstance(block.get(n), dict) else {}
        joints = (
            tuple(j for j in (ent.get("joints") or []) if isinstance(j, str))
            if isinstance(ent.get("joints"), list)
            else ()
        )
        r_ent = cm.get(n) if isinstance(cm.get(n), dict) else None
        params = (rdata.get(n) or {}).get("ros__parameters") if isinstance(rdata.get(n), dict) else None
        params = params if isinstance(params, dict) else {}
        cons = params.get("constraints") if isinstance(params.get("constraints"), dict) else {}
        ptol, gtol = {}, {}
        for j, c in cons.items():
            if isinstance(c, dict):
                if _num(c.get("trajectory"), 0.0) > 0:
                    ptol[j] = float(c["trajectory"])
                if _num(c.get("goal"), 0.0) > 0:
                    gtol[j] = float(c["goal"])
        ci = params.get("command_interfaces")
        si = params.get("state_interfaces")
        ctrls[n] = Controller(
            name=n,
            moveit_type=ent.get("type") if isinstance(ent.get("type"), str) else None,
            action_ns=ent.get("action_ns") if isinstance(ent.get("action_ns"), str) else None,
            joints=joints,
            line=doc.line(*prefix, n) if doc is not None else None,
            ros2_type=r_ent.get("type") if r_ent is not None and isinstance(r_ent.get("type"), str) else None,
            ros2_line=rdoc.line("controller_manager", "ros__parameters", n)
            if rdoc is not None and r_ent is not None
            else None,
            command_interfaces=tuple(x for x in ci if isinstance(x, str)) if isinstance(ci, list) else (),
            state_interfaces=tuple(x for x in si if isinstance(x, str)) if isinstance(si, list) else (),
            params_line=rdoc.line(n, "ros__parameters") if rdoc is not None and params else None,
            allow_partial=params.get("allow_partial_joints_goal") is True,
            allow_nonzero_end_velocity=params.get("allow_nonzero_velocity_at_trajectory_end") is True,
            stopped_velocity_tolerance=_num(cons.get("stopped_velocity_tolerance"), 0.01),
            goal_time=_num(cons.get("goal_time"), 0.0),
            path_tolerance=ptol,
            goal_tolerance=gtol,
        )
    return ExecutionConfig(
        controllers=ctrls,
        scaling=scaling,
        margin=margin,
        start_tolerance=start_tol,
        monitoring=monitoring,
        update_rate=update_rate if update_rate > 0 else 100.0,
        interfaces=package_interfaces(layout, model),
        moveit_path=mp,
        ros2_path=rp,
        manager=data.get("moveit_controller_manager")
        if isinstance(data.get("moveit_controller_manager"), str)
        else None,
        names_line=doc.line(*prefix, "controller_names") if doc is not None else None,
        diagnostics=tuple(diags),
    )


def _te_line(layout, key: str) -> int | None:
    doc = layout.yaml.get("controllers")
    return doc.line("trajectory_execution", key) if doc is not None else None


def check_execution(cfg: ExecutionConfig, pm, groups: tuple[str, ...] | None = None) -> list[Diagnostic]:
    """Every mismatch that makes MoveIt's execution fail (see the module doc).

    ``groups``: only these groups and the controllers owning their joints (None: everything).
    """
    out: list[Diagnostic] = []
    mp, rp = cfg.moveit_path, cfg.ros2_path
    if cfg.manager == "moveit_ros_control_interface/Ros2ControlManager":
        return out  # controllers come from the running controller manager
    if cfg.scaling < 1.0:
        out.append(
            Diagnostic(
                "error",
                "execution-duration-scaling",
                f"trajectory_execution.allowed_execution_duration_scaling is {cfg.scaling:g} < 1: MoveIt aborts a trajectory "
                "that takes its nominal duration once the margin is used up (TIMED_OUT); use >= 1 (MoveIt's default is 1.1)",
                mp,
                _te_line(pm.layout, "allowed_execution_duration_scaling"),
            )
        )
    if cfg.margin < 0:
        out.append(
            Diagnostic(
                "error",
                "execution-duration-scaling",
                f"trajectory_execution.allowed_goal_duration_margin is {cfg.margin:g} < 0: MoveIt aborts trajectories before they end",
                mp,
                _te_line(pm.layout, "allowed_goal_duration_margin"),
            )
        )
    owners: dict[str, list[str]] = {}
    for c in cfg.controllers.values():
        for j in c.joints:
            owners.setdefault(j, []).append(c.name)
    passive = {p.name for p in pm.srdf.passive_joints}
    mimic = {j.name for j in pm.model.mimic_joints}
    sel = {k: v for k, v in pm.groups.items() if groups is None or k in groups}
    mine = {j for g in sel.values() for j in g.variables}
    # a planar/floating joint is one joint (multi_dof_joint_trajectory) to MoveIt's execution
    multi = {v: mj for mj in getattr(pm.model, "multi_dof", ()) for v in mj.variables}
    for gname, g in sel.items():
        told: set[str] = set()
        for j in g.variables:
            if j in passive or j in mimic:
                continue
            own = owners.get(j, []) or (owners.get(multi[j].name, []) if j in multi else [])
            if not own and j in multi:
                mj = multi[j]
                if mj.name not in told:
                    told.add(mj.name)
                    out.append(
                        Diagnostic(
                            "error",
                            "execution-joint-unowned",
                            f"group '{gname}': {mj.type} joint {mj.name} is owned by no controller in moveit_controllers.yaml; "
                            "MoveIt cannot execute the group's trajectories (Unable to identify any set of controllers): "
                            "only a controller that takes its multi_dof_joint_trajectory (a mobile base's) executes it",
                            mp,
                            cfg.names_line,
                        )
                    )
                continue
            if not own:
                out.append(
                    Diagnostic(
                        "error",
                        "execution-joint-unowned",
                        f"group '{gname}': joint {j} is owned by no controller in moveit_controllers.yaml; MoveIt cannot "
                        "execute the group's trajectories (Unable to identify any set of controllers)",
                        mp,
                        cfg.names_line,
                    )
                )
    for j, own in owners.items():
        if len(own) > 1 and (groups is None or j in mine):
            c = cfg.controllers[own[1]]
            out.append(
                Diagnostic(
                    "error",
                    "execution-joint-owned-twice",
                    f"joint {j} is owned by controllers {', '.join(own)}: both claim its command interface, so ros2_control "
                    "cannot activate them together and MoveIt's controller choice is ambiguous",
                    mp,
                    c.line,
                )
            )
    for c in cfg.controllers.values():
        if groups is not None and not set(c.joints) & mine:
            continue
        exp = ROS2_ACTION.get(c.ros2_type or "")
        if exp is not None:
            mtype, ns = exp
            if c.moveit_type is not None and c.moveit_type != mtype:
                # MoveIt's own assistant writes GripperCommand for the Jazzy parallel gripper controller:
                # reported, but not as a failure of the package (it is what MSA generates)
                msa = c.moveit_type == "GripperCommand" and mtype == "ParallelGripperCommand"
                out.append(
                    Diagnostic(
                        "info" if msa else "error",
                        "execution-controller-type",
                        f"controller '{c.name}' is type {c.moveit_type} in moveit_controllers.yaml but runs {c.ros2_type}, "
                        f"which MoveIt talks to as {mtype}"
                        + (" (MoveIt Setup Assistant writes this pairing; the action types differ)" if msa else ""),
                        mp,
                        c.line,
                    )
                )
            if c.action_ns is not None and c.action_ns.strip("/") != ns:
                out.append(
                    Diagnostic(
                        "error",
                        "execution-action-ns",
                        f"controller '{c.name}': action_ns '{c.action_ns}' makes MoveIt connect to /{c.name}/{c.action_ns.strip('/')}, "
                        f"but {c.ros2_type} serves /{c.name}/{ns}; execution waits for a server that never appears",
                        mp,
                        c.line,
                    )
                )
        out += _interface_findings(cfg, c, pm)
        for gname, g in sel.items():
            send = [j for j in c.joints if j in g.variables]
            if send and len(send) < len(c.joints) and not c.allow_partial and c.moveit_type == "FollowJointTrajectory":
                rest = [j for j in c.joints if j not in g.variables and j not in passive and j not in mimic]
                if rest and set(g.variables) <= set(owners):
                    out.append(
                        Diagnostic(
                            "warning",
                            "execution-partial-goal",
                            f"group '{gname}' moves only {len(send)} of controller '{c.name}''s joints (not {', '.join(rest)}); "
                            "the JointTrajectoryController rejects partial goals unless allow_partial_joints_goal: true",
                            rp or mp,
                            c.params_line or c.line,
                        )
                    )
    return out


def _interface_findings(cfg: ExecutionConfig, c: Controller, pm) -> list[Diagnostic]:
    out: list[Diagnostic] = []
    if not cfg.interfaces or c.ros2_type is None:
        return out
    if c.ros2_type == "joint_trajectory_controller/JointTrajectoryController":
        cmd_req, st_req = c.command_interfaces, c.state_interfaces
    elif c.ros2_type in GRIPPER_INTERFACES:
        cmd_req, st_req = GRIPPER_INTERFACES[c.ros2_type]
    else:
        return out
    joints = c.joints
    if c.ros2_type in GRIPPER_INTERFACES:
        joints = c.joints[:1]
    for j in joints:
        if pm.model.has_joint(j) and pm.model.joint(j).mimic is not None:
            continue
        have = cfg.interfaces.get(j)
        if have is None:
            out.append(
                Diagnostic(
                    "error",
                    "execution-interface-missing",
                    f"controller '{c.name}' commands joint {j}, which no <ros2_control> block of the robot description "
                    "(after xacro) or of the package's config/*.ros2_control.xacro declares; the controller fails to activate",
                    cfg.ros2_path,
                    c.params_line or c.ros2_line,
                )
            )
            continue
        cline = c.params_line or c.ros2_line
        cfile = Path(cfg.ros2_path).name if cfg.ros2_path else "ros2_controllers.yaml"
        ctl = f"{cfile} line {cline}" if cline else cfile
        block = f' of <ros2_control name="{have.block}">' if have.block else " of a <ros2_control> block"
        if have.line is None:
            block += f" (in {Path(have.path).name} after xacro; not found in the files it includes)"
        elif have.block_line:
            block += f" (the block is at line {have.block_line})"
        for kind, req, got in (("command", cmd_req, have.command), ("state", st_req, have.state)):
            for iface in req:
                if iface not in got:
                    out.append(
                        Diagnostic(
                            "error",
                            "execution-interface-missing",
                            f"controller '{c.name}' ({ctl}) needs the {kind} interface {j}/{iface}, but joint {j}{block} "
                            f"declares {'only ' + ', '.join(sorted(got)) if got else f'no {kind} interface'}; the controller fails to activate. "
                            f'Add <{kind}_interface name="{iface}"/> to that joint, or drop {iface} from the '
                            f"controller's {kind}_interfaces",
                            have.path if have.line else cfg.ros2_path,
                            have.line if have.line else cline,
                        )
                    )
    return out

__all__ = [
    "DEFAULT_MARGIN",
    "DEFAULT_SCALING",
    "DEFAULT_START_TOLERANCE",
    "GRIPPER_INTERFACES",
    "ROS2_ACTION",
    "Controller",
    "ExecutionConfig",
    "ExecutionResult",
    "check_execution",
    "read_execution_config",
    "read_ros2_control_interfaces",
    "simulate_execution",
]
