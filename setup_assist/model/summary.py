"""A plain-data summary of a :class:`RobotModel` (what ``inspect`` prints)."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from setup_assist.model.types import RobotModel


def _num(x: float) -> float | str:
    return float(x) if np.isfinite(x) else ("inf" if x > 0 else "-inf")


def summarize(model: RobotModel) -> dict[str, Any]:
    """JSON-ready description of the model: links, joints, bounds, geometry, meshes, diagnostics."""
    bounds = model.bounds
    active = []
    for (lo, hi), j in zip(bounds, model.active_joints, strict=True):
        lim = j.limit
        active.append(
            {
                "name": j.name,
                "type": j.type,
                "lower": float(lo),
                "upper": float(hi),
                "velocity": _num(lim.velocity) if lim else "inf",
                "soft_limited": bool(lim and (lim.soft_lower is not None or lim.soft_upper is not None)),
            }
        )
    elements = Counter(c.kind for ln in model.links for c in ln.collisions)
    return {
        "robot_name": model.name,
        "source": model.source_path,
        "xacro_args": dict(model.xacro_args),
        "root_link": model.root_link,
        "links": list(model.link_names),
        "joints": [
            {
                "name": j.name,
                "type": j.type,
                "parent": j.parent,
                "child": j.child,
                **({"mimic": {"joint": j.mimic.joint, "multiplier": j.mimic.multiplier, "offset": j.mimic.offset}} if j.mimic else {}),
            }
            for j in model.joints
        ],
        "joints_by_type": dict(sorted(Counter(j.type for j in model.joints).items())),
        "active_joints": active,
        "mimic_joints": [j.name for j in model.mimic_joints],
        "collision_links": list(model.collision_links),
        "links_without_collision": [ln.name for ln in model.links if not ln.has_collision],
        "collision_elements": {
            ln.name: [
                {
                    "kind": c.kind,
                    **({"size": list(c.size)} if c.size else {}),
                    **({"mesh": c.mesh_uri, "path": c.mesh_path, "scale": list(c.scale)} if c.kind == "mesh" else {}),
                    **({"faces": c.mesh.n_faces} if c.mesh is not None else {}),
                }
                for c in ln.collisions
            ]
            for ln in model.links
            if ln.collisions
        },
        "collision_elements_by_type": dict(sorted(elements.items())),
        "meshes": [{"link": m.link, "kind": m.kind, "uri": m.uri, "path": m.path} for m in model.resolved_meshes],
        "diagnostics": [d.to_dict() for d in model.diagnostics],
    }


def format_summary(s: dict[str, Any]) -> str:
    """Human-readable text of :func:`summarize`'s output."""
    lines = [f"robot {s['robot_name']}  (root link {s['root_link']}, from {s['source']})"]
    if s["xacro_args"]:
        lines.append("xacro args: " + " ".join(f"{k}:={v}" for k, v in s["xacro_args"].items()))
    lines.append(f"links: {len(s['links'])}   joints: {len(s['joints'])}  " + ", ".join(f"{k} {v}" for k, v in s["joints_by_type"].items()))
    lines.append(f"active joints ({len(s['active_joints'])}):")
    w = max((len(a["name"]) for a in s["active_joints"]), default=4)
    for a in s["active_joints"]:
        soft = "  (soft limits)" if a["soft_limited"] else ""
        lines.append(f"  {a['name']:<{w}}  {a['type']:<10} [{a['lower']: .4f}, {a['upper']: .4f}]  vel {a['velocity']}{soft}")
    if s["mimic_joints"]:
        lines.append("mimic joints: " + ", ".join(s["mimic_joints"]))
    lines.append(f"links with collision geometry ({len(s['collision_links'])}): " + ", ".join(s["collision_links"]))
    lines.append(f"links without ({len(s['links_without_collision'])}): " + ", ".join(s["links_without_collision"]))
    lines.append("collision elements: " + (", ".join(f"{k} {v}" for k, v in s["collision_elements_by_type"].items()) or "none"))
    if s["meshes"]:
        lines.append(f"mesh files ({len(s['meshes'])}):")
        for m in s["meshes"]:
            lines.append(f"  {m['kind']:<9} {m['link']}: {m['uri']} -> {m['path']}")
    if s["diagnostics"]:
        lines.append(f"diagnostics ({len(s['diagnostics'])}):")
        for d in s["diagnostics"]:
            loc = f"{d['path']}:{d['line']}: " if d["line"] else ""
            lines.append(f"  {d['severity']}: [{d['code']}] {d['message']}" + (f"  ({loc.rstrip(': ')})" if loc else ""))
    return "\n".join(lines) + "\n"
