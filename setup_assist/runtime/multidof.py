"""Planar and floating joints in planning groups (mobile bases), as MoveIt plans them.

A planning group that names an SRDF ``virtual_joint`` of type ``planar`` or ``floating`` (or
contains a URDF joint of those types) moves it: the planning model then expands the joint into
single-DOF variables named as MoveIt's (:mod:`setup_assist.model.multidof`): ``J/x``, ``J/y``,
``J/theta`` for SE(2); ``J/trans_x..z`` and three rotations for SE(3). Robots without such a group
are loaded exactly as before.

Bounds: MoveIt's planar/floating translations are unbounded (``±inf``); OMPL's state space takes
them from the request's ``workspace_parameters`` (``setPlanningVolume``). Here: a
``joint_limits.yaml`` entry for the variable (``virtual_joint/x: {has_position_limits: true,
min_position, max_position}``) bounds it, else the workspace (``--workspace``), else
:data:`DEFAULT_WORKSPACE` (RViz's MotionPlanning default, a 2 m cube around the planning frame's
origin). The rotation angles (theta, yaw, roll) are bounded by ±2π, so that a path can cross
±π: the goal angle is taken 2π-nearest to the start, and the planner turns the short way, as
MoveIt's SE(2) interpolation does; pitch is ``[-π/2, π/2]``.

Velocity and acceleration limits: MoveIt's planar/floating variables have none, so TOTG refuses
them unless ``joint_limits.yaml`` gives ``virtual_joint/x`` etc. (the same keys, read as for any
joint); the refusal here names the variables.

Output: ``--json`` carries the multi-DOF joints in ``multi_dof_joint_trajectory`` (as
``moveit_msgs/RobotTrajectory``): per point a ``transforms`` entry (translation, rotation
quaternion) and ``velocities`` / ``accelerations`` twists; ``joint_trajectory``-style
``joint_names``/``points`` keep the single-DOF joints only.
"""

from __future__ import annotations

import numpy as np

#: Workspace when neither the request nor joint_limits.yaml bounds a translation: (min x, y, z, max x, y, z).
DEFAULT_WORKSPACE = (-1.0, -1.0, -1.0, 1.0, 1.0, 1.0)


def multi_dof_to_expand(model, srdf) -> list[tuple[str, str, str, str]]:
    """``(name, type, parent, child)`` of the planar/floating joints some group moves."""
    from setup_assist.runtime.groups import resolve_group

    vj = {v.name: v for v in srdf.virtual_joints if v.type in ("planar", "floating")}
    out: dict[str, tuple[str, str, str, str]] = {}
    for g in srdf.groups:
        for jn in g.joints:
            if jn in vj and not model.has_joint(jn):
                v = vj[jn]
                out.setdefault(jn, (jn, v.type, v.parent_frame, v.child_link))
        info, _ = resolve_group(model, srdf, g.name)
        for jn in info.joints if info is not None else ():
            j = model.joint(jn)
            if j.type in ("planar", "floating"):
                out.setdefault(jn, (jn, j.type, j.parent, j.child))
    return list(out.values())


def expand_for_groups(model, srdf):
    """The model with the group-moved planar/floating joints expanded (``model`` itself if none)."""
    from setup_assist.errors import PlanningError
    from setup_assist.model.multidof import expand_multi_dof

    todo = multi_dof_to_expand(model, srdf)
    if not todo:
        return model
    try:
        return expand_multi_dof(model, todo)
    except ValueError as e:
        raise PlanningError(str(e), path=srdf.path) from None


#: Bounds of the rotation angles (theta; yaw, roll): two turns, so a path may cross ±π.
ANGLE_BOUND = 2 * np.pi


def angle_variables(mj) -> tuple[str, ...]:
    """The variables of ``mj`` that turn about a full circle (planar theta; floating yaw and roll)."""
    return mj.variables[2:3] if mj.type == "planar" else (mj.variables[3], mj.variables[5])


def bound_translations(model, limits, workspace=None):
    """``limits`` with the unbounded translation variables bounded by ``workspace`` (or the default),
    and the rotation angles by ±:data:`ANGLE_BOUND`."""
    from dataclasses import replace

    if not model.multi_dof:
        return limits
    ws = tuple(workspace) if workspace is not None else DEFAULT_WORKSPACE
    pos = limits.position.copy()
    names = limits.joint_names
    for mj in model.multi_dof:
        for axis, vn in enumerate(mj.translation):
            i = names.index(vn)
            if not np.isfinite(pos[i, 0]):
                pos[i, 0] = ws[axis]
            if not np.isfinite(pos[i, 1]):
                pos[i, 1] = ws[3 + axis]
        for vn in angle_variables(mj):
            pos[names.index(vn)] = (-ANGLE_BOUND, ANGLE_BOUND)
    return replace(limits, position=pos)


def group_multi_dof(pm, group: str) -> tuple:
    """The :class:`~setup_assist.model.multidof.MultiDofJoint` s whose variables ``group`` plans."""
    g = pm.group(group)
    return tuple(mj for mj in getattr(pm.model, "multi_dof", ()) if set(mj.variables) <= set(g.variables))


def _vec(v) -> dict:
    return {"x": round(float(v[0]), 9), "y": round(float(v[1]), 9), "z": round(float(v[2]), 9)}


def _twists(mj, rows: np.ndarray) -> list[dict]:
    """Twists ``{linear, angular}`` of the variables' derivatives (planar: vx, vy, wz; floating: v, Euler rates)."""
    out = []
    for r in rows:
        if mj.type == "planar":
            out.append({"linear": _vec((r[0], r[1], 0.0)), "angular": _vec((0.0, 0.0, r[2]))})
        else:
            out.append({"linear": _vec(r[:3]), "angular": _vec((r[5], r[4], r[3]))})  # roll, pitch, yaw rates
    return out


def split_trajectory_dict(out: dict, multi: tuple) -> dict:
    """Move the multi-DOF joints' columns of a JointTrajectory-shaped dict into ``multi_dof_joint_trajectory``."""
    from setup_assist.model.multidof import multi_dof_poses

    if not multi or "joint_names" not in out:
        return out
    names = list(out["joint_names"])
    pts = out.get("points", [])
    cols = {mj.name: [names.index(v) for v in mj.variables] for mj in multi}
    moved = {i for c in cols.values() for i in c}
    keep = [i for i in range(len(names)) if i not in moved]
    mpts = [{} for _ in pts]
    for mj in multi:
        c = cols[mj.name]
        for key in ("positions", "velocities", "accelerations"):
            if not pts or key not in pts[0]:
                continue
            rows = np.array([[p[key][i] for i in c] for p in pts], dtype=float)
            if key == "positions":
                T, Qt = multi_dof_poses(mj, rows)
                for k, (t, q) in enumerate(zip(T, Qt)):
                    mpts[k].setdefault("transforms", []).append(
                        {"translation": _vec(t), "rotation": {**_vec(q[:3]), "w": round(float(q[3]), 9)}}
                    )
            else:
                for k, tw in enumerate(_twists(mj, rows)):
                    mpts[k].setdefault(key, []).append(tw)
    for k, p in enumerate(pts):
        if "time_from_start" in p:
            mpts[k]["time_from_start"] = p["time_from_start"]
        for key in ("positions", "velocities", "accelerations"):
            if key in p:
                p[key] = [p[key][i] for i in keep]
    out["joint_names"] = [names[i] for i in keep]
    out["multi_dof_joint_trajectory"] = {"joint_names": [mj.name for mj in multi], "points": mpts}
    return out


def prepare_workspace(pm, group: str, start: np.ndarray, goal: np.ndarray, workspace=None):
    """``(pm, goal)`` for planning a group with planar/floating joints.

    ``pm`` gets the request's workspace on the translations (it overrides, as ``setPlanningVolume``);
    the goal's rotation angles (theta; yaw and roll) are moved by a multiple of 2π to the nearest
    value from the start and their bounds widened by π around both, so the planner's straight
    segment turns the short way (MoveIt's SE(2) interpolation) and can still search the whole circle.

    Raises:
        PlanningError: the start or goal of a translation the group plans is outside its bounds.
    """
    from dataclasses import replace

    from setup_assist.errors import PlanningError

    if workspace is not None:
        ws = tuple(float(x) for x in workspace)
        if len(ws) != 6 or any(ws[i] > ws[i + 3] for i in range(3)):
            raise PlanningError(f"workspace must be min x, y, z, max x, y, z with min <= max, got {workspace!r}")
        pos = pm.limits.position.copy()
        for mj in pm.model.multi_dof:
            for axis, vn in enumerate(mj.translation):
                pos[pm.limits.joint_names.index(vn)] = (ws[axis], ws[3 + axis])
        pm = replace(pm, limits=replace(pm.limits, position=pos))
    names = pm.limits.joint_names
    g = pm.group(group)
    for mj in group_multi_dof(pm, group):
        for vn in mj.translation:
            i = names.index(vn)
            lo, hi = pm.limits.position[i]
            for what, q in (("start", start), ("goal", goal)):
                if not (lo - 1e-9 <= q[i] <= hi + 1e-9):
                    raise PlanningError(
                        f"{what} {vn} = {q[i]:g} is outside the workspace [{lo:g}, {hi:g}] of group '{g.name}': "
                        "widen it (--workspace, or joint_limits.yaml position limits for the variable)"
                    )
    goal = np.array(goal, dtype=float)
    pos = None
    for mj in group_multi_dof(pm, group):
        for vn in angle_variables(mj):
            i = names.index(vn)
            d = (goal[i] - start[i] + np.pi) % (2 * np.pi) - np.pi
            if abs(start[i] + d) <= ANGLE_BOUND:
                goal[i] = start[i] + d
            pos = pm.limits.position.copy() if pos is None else pos
            lo, hi = min(start[i], goal[i]) - np.pi, max(start[i], goal[i]) + np.pi
            pos[i] = (max(lo, -ANGLE_BOUND), min(hi, ANGLE_BOUND))
    if pos is not None:
        pm = replace(pm, limits=replace(pm.limits, position=pos))
    return pm, goal
