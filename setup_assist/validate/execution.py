"""Checks of what move_group does with the package beyond planning: the adapter chains and execution.

- every ``config/*_planning.yaml``'s adapters (:mod:`setup_assist.runtime.adapters`);
- the controllers' ability to execute the groups' trajectories (:mod:`setup_assist.runtime.execution`);
- a dynamic check: for each group, a time-parameterized motion between two of its named poses
  (TOTG under joint_limits.yaml, as the package's adapters time it) is sent to the simulated
  controllers; a failure (path/goal tolerance, MoveIt's duration monitoring) is an error.
"""

from __future__ import annotations

import numpy as np

from setup_assist.errors import SetupAssistError

#: ``(id, severity, stage, title)`` rows registered in :data:`setup_assist.validate.checks.CHECKS`.
ROWS = [
    ("adapter-unknown", "error", "files", "a planning pipeline lists an adapter MoveIt does not have (the pipeline does not load)"),
    ("adapter-unsupported", "warning", "files", "a MoveIt adapter the bundled runtime does not implement"),
    ("adapter-schema", "error", "files", "request_adapters/response_adapters or adapter parameters have the wrong type"),
    ("execution-joint-unowned", "error", "model", "a group joint no controller owns: MoveIt cannot execute the group"),
    ("execution-joint-owned-twice", "error", "model", "a joint owned by two controllers (ros2_control cannot activate both)"),
    ("execution-action-ns", "error", "files", "action_ns is not the action the ros2 controller serves"),
    ("execution-controller-type", "error", "files", "the MoveIt controller type does not match the ros2 controller type"),
    ("execution-interface-missing", "error", "model", "a controller interface the ros2_control xacro does not declare"),
    ("execution-partial-goal", "warning", "model", "a group sends a controller only part of its joints (rejected unless allow_partial_joints_goal)"),
    ("execution-duration-scaling", "error", "files", "allowed_execution_duration_scaling < 1 or a negative goal duration margin"),
    ("execution-simulation", "error", "dynamic", "a trajectory sent to the simulated controllers fails (tolerances, MoveIt's duration monitoring)"),
]


def check_adapters(ctx) -> None:
    """Findings of every pipeline's adapter chain."""
    from setup_assist.runtime.adapters import read_adapter_chain

    for pl in ctx.layout.planning_pipelines:
        ctx.extend(read_adapter_chain(ctx.layout, pl).diagnostics)


def check_execution_static(ctx) -> None:
    """Controller ownership, action namespaces, types, interfaces, duration monitoring settings."""
    from setup_assist.runtime.execution import check_execution, read_execution_config

    if ctx.pm is None or ctx.layout.yaml.get("controllers") is None:
        return
    ctx.extend(check_execution(read_execution_config(ctx.layout), ctx.pm))


def check_execution_dynamic(ctx) -> None:
    """Send each group's motion between two named poses through the simulated controllers."""
    from setup_assist.runtime.adapters import read_adapter_chain, time_path
    from setup_assist.runtime.execution import read_execution_config, simulate_execution

    pm = ctx.pm
    if pm is None or ctx.layout.yaml.get("controllers") is None:
        return
    cfg = read_execution_config(ctx.layout)
    if cfg.manager == "moveit_ros_control_interface/Ros2ControlManager":
        return
    chain = read_adapter_chain(ctx.layout, "ompl")
    owned = {j for c in cfg.controllers.values() for j in c.joints}
    for gname, g in sorted(pm.groups.items()):
        poses = pm.poses_of(gname)
        if not g.variables or not set(g.variables) <= owned or not poses:
            continue
        try:
            a = pm.named_state(gname, poses[0])
            b = pm.named_state(gname, poses[1]) if len(poses) > 1 else pm.model.default_configuration()
            to = poses[1] if len(poses) > 1 else "default"
            if np.max(np.abs(b[g.indices] - a[g.indices])) < 1e-3:
                # one pose only: a motion of a quarter of each joint's range (collisions do not
                # matter to the controllers' timing)
                lo, hi = pm.limits.position[g.indices, 0], pm.limits.position[g.indices, 1]
                step = np.minimum(0.25 * (hi - lo), 1.0)
                x = a[g.indices]
                b = a.copy()
                b[g.indices] = np.where(x + step <= hi, x + step, x - step)
                to = "a quarter of each joint's range"
            W = np.stack([a[g.indices], b[g.indices]])
            traj, _, _ = time_path(chain if chain.style != "none" else None, pm, gname, W)
        except SetupAssistError:
            continue  # limits problems are reported by their own checks
        if traj is None:
            continue
        res = simulate_execution(cfg, traj)
        if not res.success:
            worst = max(res.max_tracking_error.items(), key=lambda kv: kv[1], default=("", 0.0))
            ctx.add(
                "execution-simulation",
                f"group '{gname}': the motion {poses[0]} -> {to} fails on the "
                f"controllers: {res.status}: {res.message} (max tracking error {worst[1]:.3g} on {worst[0]})",
                cfg.ros2_path if "TOLERANCE" in res.status and cfg.ros2_path else cfg.moveit_path,
                None,
            )
