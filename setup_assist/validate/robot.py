"""Checks of the robot description: mesh URIs, visual-only links, controller and initial-position joints."""

from __future__ import annotations

import logging

from setup_assist.errors import SetupAssistError
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


def check_urdf(ctx: Context) -> None:
    """Links without collision geometry; controller and initial-position joints."""
    model = ctx.model
    seen: set[str] = set()
    for m in model.resolved_meshes:
        if "://" not in m.uri and m.uri not in seen:
            seen.add(m.uri)
            ctx.add(
                "mesh-uri-relative",
                f"link '{m.link}' ({m.kind}) uses the relative mesh path '{m.uri}': MoveIt and RViz load meshes through "
                "resource_retriever, which needs package:// or file:// URIs (write package://<package>/...)"
                + ("; MoveIt loads the link without this collision shape, so its collisions go unchecked" if m.kind == "collision" else ""),
                model.source_path,
                None,
                severity="error" if m.kind == "collision" else "warning",
            )
    for ln in model.links:
        if ln.has_visual and not ln.has_collision:
            src = ln.source.path if ln.source else model.source_path
            line = ln.source.line if ln.source else None
            ctx.add(
                "link-visual-only",
                f"link '{ln.name}' has <visual> but no <collision>: MoveIt ignores it for collision checking (add a <collision> if it can hit things)",
                src,
                line,
            )
    doc = ctx.layout.yaml.get("controllers")
    ctrls = ctx.moveit_controllers
    mimic = {j.name for j in model.mimic_joints}
    for n, c in ctrls.items():
        for j in c["joints"]:
            if not model.has_joint(j):
                ctx.add(
                    "controller-unknown-joint",
                    f"controller '{n}' lists joint '{j}', which the URDF does not have",
                    doc.path if doc else None,
                    c["line"],
                )
            elif j in mimic:
                ctx.add(
                    "controller-mimic-joint",
                    f"controller '{n}' commands mimic joint '{j}'; mimic joints follow their master and cannot be commanded",
                    doc.path if doc else None,
                    c["line"],
                )
    ip = ctx.layout.root / "config" / "initial_positions.yaml"
    if ip.is_file():
        from setup_assist.runtime.yamlsrc import read_yaml

        try:
            d = read_yaml(ip)
        except SetupAssistError:
            return
        vals = d.get("initial_positions")
        if isinstance(vals, dict):
            names = model.active_joint_names
            b = model.bounds
            for j, v in vals.items():
                if not model.has_joint(j):
                    ctx.add(
                        "initial-positions",
                        f"initial_positions.yaml names joint '{j}', which the URDF does not have",
                        ip,
                        d.line("initial_positions", j),
                    )
                elif j in names and isinstance(v, (int, float)):
                    lo, hi = b[names.index(j)]
                    if model.joint(j).type != "continuous" and not (lo - 1e-6 <= v <= hi + 1e-6):
                        ctx.add(
                            "initial-positions",
                            f"initial position of {j} = {v:g} is outside [{lo:g}, {hi:g}]; ros2_control starts there",
                            ip,
                            d.line("initial_positions", j),
                        )
