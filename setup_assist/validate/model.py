"""Cross-checks of URDF, SRDF and YAML files (names, bounds, chains, controllers) and named-pose collisions."""

from __future__ import annotations

import logging

import numpy as np

from setup_assist.errors import SetupAssistError
from setup_assist.validate.checks import (
    CHAIN_SOLVERS,
)
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


def check_model(ctx: Context) -> None:
    """Cross-checks of URDF, SRDF and the YAML files (names, bounds, chains, controllers)."""
    model, s, pm = ctx.model, ctx.srdf, ctx.pm
    p = s.path
    if s.robot_name != model.name:
        ctx.add("srdf-robot-name", f"SRDF robot name '{s.robot_name}' differs from the URDF's '{model.name}'", p, 1)
    # names the SRDF refers to
    refs: list[tuple[str, str, int | None, str]] = []  # (kind, name, line, where)
    for g in s.groups:
        refs += [("link", x, g.line, f"group '{g.name}'") for x in g.links]
        refs += [("joint", x, g.line, f"group '{g.name}'") for x in g.joints]
        for b, t in g.chains:
            refs += [("link", b, g.line, f"group '{g.name}' chain"), ("link", t, g.line, f"group '{g.name}' chain")]
    for e in s.end_effectors:
        refs.append(("link", e.parent_link, e.line, f"end_effector '{e.name}'"))
    for v in s.virtual_joints:
        refs.append(("link", v.child_link, v.line, f"virtual_joint '{v.name}'"))
    for pj in s.passive_joints:
        refs.append(("joint", pj.name, pj.line, "passive_joint"))
    acm_refs = [(x, d.line) for d in (*s.disabled, *s.enabled) for x in (d.link1, d.link2)]
    vj_names = {v.name for v in s.virtual_joints}
    unknown = 0
    total = len(refs) + len(acm_refs)
    for kind, name, line, where in refs:
        ok = model.has_link(name) if kind == "link" else (model.has_joint(name) or name in vj_names)
        if not ok:
            unknown += 1
            if not where.startswith("group"):  # group members are reported by group resolution
                ctx.add(f"srdf-unknown-{kind}", f"{where} names {kind} '{name}', which the URDF does not have", p, line)
    bad_acm = 0
    for name, line in acm_refs:
        if not model.has_link(name):
            bad_acm += 1
            unknown += 1
            ctx.add(
                "acm-unknown-link", f"disable_collisions names link '{name}', which the URDF does not have", p, line
            )
        elif not model.link(name).has_collision:
            ctx.add(
                "acm-link-no-geometry",
                f"disable_collisions names link '{name}', which has no collision geometry (stale entry, or an SRDF for another URDF)",
                p,
                line,
            )
    if total >= 3 and unknown / total > 0.5:
        ctx.add(
            "srdf-other-robot",
            f"{unknown} of {total} link/joint names in the SRDF are not in the URDF '{model.name}': this SRDF was made for another robot",
            p,
            1,
        )
    for v in s.virtual_joints:
        if model.has_link(v.child_link) and v.child_link != model.root_link:
            ctx.add(
                "virtual-joint-child",
                f"virtual_joint '{v.name}' attaches '{v.child_link}', but the URDF's root link is '{model.root_link}'; "
                "MoveIt skips the virtual joint (the robot is fixed at its root link)",
                p,
                v.line,
            )
    for e in s.end_effectors:
        if e.group in pm.groups and e.parent_link in pm.groups[e.group].links:
            ctx.add(
                "end-effector-parent",
                f"end_effector '{e.name}': parent link '{e.parent_link}' is part of its own group '{e.group}'",
                p,
                e.line,
            )
    mimic = {j.name for j in model.mimic_joints}
    for pj in s.passive_joints:
        if model.has_joint(pj.name) and pj.name not in mimic:
            ctx.add(
                "passive-joint-mimic",
                f"passive joint '{pj.name}' is not a mimic joint; MoveIt will not plan for it",
                p,
                pj.line,
            )
    # ACM sanity
    coll = model.collision_links
    if len(coll) >= 2 and not s.disabled:
        ctx.add(
            "acm-empty",
            "the SRDF has no disable_collisions entries: every link pair is checked, adjacent links usually touch (run setup-assist collisions)",
            p,
            1,
        )
    else:
        for j in model.joints:
            a, b = j.parent, j.child
            if model.has_link(a) and model.has_link(b) and model.link(a).has_collision and model.link(b).has_collision:
                key = (a, b) if a <= b else (b, a)
                if key not in pm.allowed:
                    ctx.add(
                        "acm-adjacent-enabled",
                        f"links {a} and {b} are joined by joint '{j.name}' but their collisions are not disabled (reason Adjacent)",
                        p,
                        1,
                    )
    # named poses
    names = pm.limits.joint_names  # pm.model's columns (a group's planar/floating joint adds variables)
    lim = pm.limits
    for gs in s.group_states:
        g = pm.groups.get(gs.group)
        if g is None:
            continue
        vals = gs.as_dict()
        for j in vals:
            if any(mj.name == j and set(mj.variables) <= set(g.variables) for mj in getattr(pm.model, "multi_dof", ())):
                continue  # a planar/floating joint the group moves: the values are its variables, as MoveIt reads them
            if not model.has_joint(j):
                ctx.add(
                    "srdf-unknown-joint",
                    f"group_state '{gs.name}' sets joint '{j}', which the URDF does not have",
                    p,
                    gs.line,
                )
            elif j not in g.joints:
                ctx.add(
                    "pose-unknown-joint",
                    f"group_state '{gs.name}' sets joint '{j}', which is not in group '{gs.group}' (MoveIt rejects the state)",
                    p,
                    gs.line,
                )
        named = {j for j, _ in gs.values}  # a planar/floating joint's entry sets all its variables
        multi = {v for mj in getattr(pm.model, "multi_dof", ()) if mj.name in named for v in mj.variables}
        missing = [v for v in g.variables if v not in vals and v not in multi]
        if missing:
            ctx.add(
                "pose-incomplete",
                f"group_state '{gs.name}' of '{gs.group}' does not set {', '.join(missing)}",
                p,
                gs.line,
            )
        for j, v in vals.items():
            if j in names and model.has_joint(j) and model.joint(j).type != "continuous":
                i = names.index(j)
                lo, hi = lim.position[i]
                if not (lo - 1e-6 <= v <= hi + 1e-6):
                    ctx.add(
                        "pose-out-of-bounds",
                        f"group_state '{gs.name}': {j} = {v:g} is outside its bounds [{lo:g}, {hi:g}]",
                        p,
                        gs.line,
                    )
    # kinematics.yaml vs groups
    kdoc = ctx.layout.yaml.get("kinematics")
    for gname, ks in pm.kinematics.items():
        line = kdoc.line(gname) if kdoc else None
        if gname not in pm.groups and gname not in {g.name for g in s.groups}:
            ctx.add(
                "kinematics-unknown-group",
                f"kinematics.yaml configures group '{gname}', which the SRDF does not define (groups: {', '.join(pm.groups)})",
                kdoc.path if kdoc else None,
                line,
            )
            continue
        g = pm.groups.get(gname)
        if g is not None and ks.solver in CHAIN_SOLVERS and not _is_serial(model, g):
            ctx.add(
                "kinematics-group-not-chain",
                f"group '{gname}' is not a single serial chain; {ks.solver} needs one (use a chain group or a different solver)",
                kdoc.path if kdoc else None,
                line,
            )
    for gname, g in pm.groups.items():
        sg = s.group(gname)
        if gname not in pm.kinematics and sg.chains and len(g.variables) >= 2:
            ctx.add(
                "kinematics-missing-for-arm",
                f"chain group '{gname}' has no kinematics solver: pose goals and Cartesian paths are impossible",
                p,
                g.line,
            )
    # ompl: projection evaluators name group joints
    odoc = ctx.layout.yaml.get("ompl_planning")
    for gname, gp in pm.group_planners.items():
        pe = gp.projection_evaluator
        if pe and pe.strip().startswith("joints(") and gname in pm.groups:
            js = [x.strip() for x in pe.strip()[len("joints(") : -1].split(",") if x.strip()]
            bad = [j for j in js if j not in pm.groups[gname].variables]
            if bad:
                cfg = pm.planner_configs.get(gp.default_planner_config or "", {})
                needs = str(cfg.get("type", "")).split("::")[-1] in _PROJECTION_PLANNERS
                ctx.add(
                    "projection-evaluator-joint",
                    f"{gname}.projection_evaluator {pe} names {', '.join(bad)}, not joints of the group"
                    + ("; the group's default planner needs the projection" if needs else "; only planners that use a projection (KPIECE, SBL, EST, ...) fail"),
                    odoc.path if odoc else None,
                    odoc.line(gname, "projection_evaluator") if odoc else None,
                    severity="error" if needs else "warning",
                )
    # controllers cover groups
    ctrls = ctx.moveit_controllers
    if ctrls:
        covered = {j for c in ctrls.values() for j in c["joints"]}
        for gname, g in pm.groups.items():
            miss = [v for v in g.variables if v not in covered]
            # a planar/floating joint is one joint to MoveIt's execution (multi_dof_joint_trajectory)
            base = [mj for mj in getattr(pm.model, "multi_dof", ()) if set(mj.variables) & set(miss)]
            names = [mj.name for mj in base] + [v for v in miss if not any(v in mj.variables for mj in base)]
            if miss:
                ctx.add(
                    "group-not-controlled",
                    f"group '{gname}': no controller commands {', '.join(names)}; MoveIt cannot execute its trajectories"
                    + (
                        f" ({', '.join(f'{mj.name} is a {mj.type} joint' for mj in base)}: only a controller that "
                        "takes its multi_dof_joint_trajectory, such as a mobile base's, executes it; the group "
                        "plans, and a group without it executes the other joints)"
                        if base
                        else ""
                    ),
                    ctx.layout.paths.get("controllers"),
                    None,
                )
    # velocity limits usable
    jl = ctx.layout.yaml.get("joint_limits")
    for i, n in enumerate(lim.joint_names):
        if not (np.isfinite(lim.velocity[i]) and lim.velocity[i] > 0):
            if any(n in g.variables for g in pm.groups.values()):
                ctx.add(
                    "velocity-limit-urdf-zero",
                    f"joint {n} has velocity limit {lim.velocity[i]:g} (URDF, not overridden in joint_limits.yaml): trajectories cannot move it",
                    jl.path if jl else model.source_path,
                    jl.line("joint_limits", n) if jl else None,
                )


#: OMPL planners that need a projection evaluator.
_PROJECTION_PLANNERS = frozenset({"KPIECE", "BKPIECE", "LBKPIECE", "SBL", "EST", "ProjEST", "PDST", "STRIDE"})


def _is_serial(model, g) -> bool:
    """Whether a group's variables all lie on one root-to-tip path."""
    if not g.variables:
        return True
    deepest = max((model.joint(v).child for v in g.variables), key=lambda ln: len(model.ancestors(ln)))
    path = set(model.ancestors(deepest))
    return all(model.joint(v).child in path for v in g.variables)


def check_pose_collisions(ctx: Context) -> None:
    """Every named pose is collision-free (ACM-enabled pairs)."""
    pm, val = ctx.pm, ctx.validity
    for gs in ctx.srdf.group_states:
        if gs.group not in pm.groups:
            continue
        try:
            q = pm.named_state(gs.group, gs.name)
        except SetupAssistError:
            continue
        if not bool(val.in_bounds(q[None])[0]):
            continue  # reported as pose-out-of-bounds
        if not bool(val.valid(q[None])[0]):
            ctx.add(
                "pose-in-collision",
                f"group_state '{gs.name}' of '{gs.group}' is in collision: {val.explain(q)} "
                f"(joints outside the state at {start_source(pm)})",
                ctx.srdf.path,
                gs.line,
            )


def start_source(pm) -> str:
    """Where joints a named pose does not set come from (for messages)."""
    return getattr(pm.initial, "source", None) or "MoveIt's default state"
