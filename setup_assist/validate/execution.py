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
    ("execution-interface-missing", "error", "model", "a controller interface no <ros2_control> block of the expanded description declares"),
    ("execution-partial-goal", "warning", "model", "a group sends a controller only part of its joints (rejected unless allow_partial_joints_goal)"),
    ("execution-duration-scaling", "error", "files", "allowed_execution_duration_scaling < 1 or a negative goal duration margin"),
    ("execution-simulation", "error", "dynamic", "a trajectory sent to the simulated controllers fails (tolerances, MoveIt's duration monitoring)"),
    ("pilz-lin-refused", "warning", "dynamic", "Pilz refuses every short LIN motion from a named pose (limits or pilz_cartesian_limits.yaml)"),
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
    ctx.extend(check_execution(read_execution_config(ctx.layout, ctx.pm.model), ctx.pm))


def check_execution_dynamic(ctx) -> None:
    """Send each group's motion between two named poses through the simulated controllers."""
    from setup_assist.runtime.adapters import read_adapter_chain, time_path
    from setup_assist.runtime.execution import read_execution_config, simulate_execution

    pm = ctx.pm
    if pm is None or ctx.layout.yaml.get("controllers") is None:
        return
    cfg = read_execution_config(ctx.layout, pm.model)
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
            b = pm.named_state(gname, poses[1]) if len(poses) > 1 else pm.start_state()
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


#: Directions and length of the probe motions of :func:`check_pilz_dynamic` [m].
PILZ_PROBES = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
PILZ_PROBE_LENGTH = 0.05


def check_pilz_dynamic(ctx) -> None:
    """Short Pilz LIN motions from each group's first named pose, at the default scaling factors.

    A group whose probes are all refused because of a limit (a joint limit, or an unusable
    pilz_cartesian_limits.yaml) cannot do LIN motions at all. Poses at a singularity and groups
    without IK are skipped; refusals for reachability or collisions do not count.
    """
    from setup_assist.runtime.ik import TipJacobian
    from setup_assist.runtime.pilz import PilzRequest, plan_pilz
    from setup_assist.runtime.pilz.generators import SINGULAR_SIGMA

    pm = ctx.pm
    if pm is None or ctx.layout.yaml.get("pilz_cartesian_limits") is None:
        return
    lim = pm.limits
    for gname, g in sorted(pm.groups.items()):
        poses = pm.poses_of(gname)
        if not g.variables or not poses or gname not in pm.kinematics or g.tip_link is None:
            continue
        try:
            tj = TipJacobian(pm, gname)
            q = pm.named_state(gname, poses[0])
            T, J = tj.pose_and_jacobian(q[None])
        except SetupAssistError:
            continue
        if len(g.variables) < 6 or float(np.linalg.svd(J[0], compute_uv=False).min()) < SINGULAR_SIGMA:
            continue  # LIN needs a 6-DOF pose; a singular pose says nothing about the limits
        reasons = []
        for d in PILZ_PROBES:
            goal = T[0].copy()
            goal[:3, 3] += PILZ_PROBE_LENGTH * np.asarray(d, dtype=float)
            req = PilzRequest("LIN", goal_pose=goal, velocity_scaling=lim.velocity_scaling, acceleration_scaling=lim.acceleration_scaling)
            try:
                r = plan_pilz(pm, gname, q, req, ctx.validity)
            except SetupAssistError as e:
                reasons.append(("limits-file", e.message, e.path, e.line))
                break
            if r.success:
                break
            reasons.append((r.status, r.message, None, None))
        else:
            if reasons and all(x[0] == "pilz-limit" for x in reasons):
                ctx.add(
                    "pilz-lin-refused",
                    f"group '{gname}': Pilz refuses every {PILZ_PROBE_LENGTH * 100:g} cm LIN motion from '{poses[0]}' at the "
                    f"default scaling factors ({reasons[0][1]}); lower max_trans_vel/max_trans_acc in "
                    "pilz_cartesian_limits.yaml or check the joint limits",
                    ctx.layout.paths.get("pilz_cartesian_limits"),
                    None,
                )
            continue
        if reasons and reasons[-1][0] == "limits-file":
            ctx.add("pilz-lin-refused", f"group '{gname}': Pilz LIN cannot run: {reasons[-1][1]}", reasons[-1][2], reasons[-1][3])
