"""An HTML page of a pick-and-place solution (``setup-assist task --json``): the stages, and
pictures of the robot, the world and the object at the key states.

Self-contained like the collision report (inline CSS, PNGs as data URIs); the pictures use the
collision geometry and the fixed camera of :mod:`setup_assist.report.pictures`, the hand in red,
the object in blue, the world in light brown, the rest of the robot translucent grey. The same
JSON gives the same bytes (no timestamp).
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np

from setup_assist.errors import UsageError
from setup_assist.report.pictures import (
    COLOR_1,
    COLOR_2,
    COLOR_OTHER,
    _cube_limits,
    _draw,
    _png,
    _shade,
    _transform,
    link_geometry,
)

#: The states pictured: ``(stage, which end, caption)``.
KEY_STATES = (
    ("current state", "end", "start"),
    ("approach object", "start", "pre-grasp"),
    ("close hand", "end", "grasped (hand closed)"),
    ("lift object", "end", "lifted"),
    ("lower object", "end", "placed"),
    ("retreat", "end", "retreated"),
    ("return home", "end", "home"),
)
COLOR_WORLD = (0.80, 0.68, 0.50)


def _shape_triangles(kind: str, size) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    if kind == "box":
        m = trimesh.creation.box(extents=size)
    elif kind == "cylinder":
        m = trimesh.creation.cylinder(radius=size[0], height=size[1], sections=24)
    else:
        m = trimesh.creation.icosphere(radius=size[0], subdivisions=2)
    return np.asarray(m.vertices), np.asarray(m.faces)


def _pose(v) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(4, 4)


def check_solution(sol, model, path: str) -> None:
    """Refuse a JSON that is not a task solution for this robot."""
    if not isinstance(sol, dict) or "stages" not in sol or "joint_names" not in sol:
        raise UsageError("not the JSON of 'setup-assist task --json' (no stages / joint_names)", path=path)
    names = set(model.active_joint_names)
    missing = [j for j in sol["joint_names"] if j not in names]
    if missing:
        raise UsageError(f"the solution is for another robot: joints {', '.join(missing[:5])} are not in '{model.name}'", path=path)


def render_state_png(model, geometry, q: dict, world: list[dict], held: tuple[str, np.ndarray, dict] | None, hand: set[str], obj_id: str | None, title: str) -> bytes:
    """One picture: the robot at ``q`` (full joint values), the world shapes, the held object
    (``(link, pose in the link, shape)``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from setup_assist.model import Kinematics

    kin = Kinematics.from_model(model)
    qv = np.array([q.get(j, 0.0) for j in model.active_joint_names])
    poses = kin.forward(qv[None])[0]
    index = {n: k for k, n in enumerate(kin.link_names)}
    tris_l, cols_l = [], []
    for name, (v, f) in geometry.meshes.items():
        tris = _transform(v, poses[index[name]])[f]
        tris_l.append(tris)
        cols_l.append(_shade(tris, COLOR_1, 1.0) if name in hand else _shade(tris, COLOR_OTHER, 0.35))
    shapes = [(o, _pose(o["pose"])) for o in world]
    if held is not None:
        link, rel, shape = held
        shapes.append((shape, poses[index[link]] @ rel))
    for o, T in shapes:
        v, f = _shape_triangles(o["kind"], o["size"])
        tris = _transform(v, T)[f]
        tris_l.append(tris)
        cols_l.append(_shade(tris, COLOR_2 if o["id"] == obj_id else COLOR_WORLD, 1.0 if o["id"] == obj_id else 0.6))
    tris = np.concatenate(tris_l)
    dpi = 100
    fig = Figure(figsize=(3.6, 3.4), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.92)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    c, h = _cube_limits(tris.reshape(-1, 3), 0.02)
    _draw(ax, tris, np.concatenate(cols_l), c, h, title)
    return _png(fig)


def render_task_page(model, sol: dict, *, title: str | None = None, pictures: bool = True) -> str:
    """The HTML text."""
    hand = sol.get("hand") or {}
    task = sol.get("task") or {}
    obj_id = task.get("pick")
    world0 = sol.get("world") or []
    obj = next((o for o in world0 if o["id"] == obj_id), None)
    rel = _pose(sol["held_pose_in_link"]) if sol.get("held_pose_in_link") else None
    hand_links = set(hand.get("finger_links", [])) | set(hand.get("hand_links", []))
    by = {s["name"]: s for s in sol["stages"]}
    names = [s["name"] for s in sol["stages"]]
    out = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title or 'Pick and place: ' + model.name)}</title>",
        "<style>body{font:14px system-ui,sans-serif;margin:24px;color:#222}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f3f3f3}"
        ".ok{color:#1a7f37}.bad{color:#b42318}figure{display:inline-block;margin:6px}figcaption{text-align:center}</style></head><body>",
        f"<h1>{html.escape(title or 'Pick and place: ' + model.name)}</h1>",
    ]
    ok = sol.get("success")
    out.append(f"<p class='{'ok' if ok else 'bad'}'><b>{'solved' if ok else 'failed'}</b> in {sol.get('time_s', 0):.2f} s"
               + (f" with grasp {html.escape(sol['grasp']['label'])}" if sol.get("grasp") else "") + "</p>")
    if hand:
        out.append(f"<p>arm <code>{html.escape(hand['arm_group'])}</code>, end effector <code>{html.escape(hand['end_effector'])}</code>"
                   f" (hand <code>{html.escape(hand['hand_group'])}</code>, IK frame <code>{html.escape(hand['ik_link'])}</code>); open pose "
                   f"<code>{html.escape(hand['open_pose'])}</code>: {html.escape(hand['open_pose_reason'])}; close pose <code>{html.escape(hand['close_pose'])}</code>: "
                   f"{html.escape(hand['close_pose_reason'])}</p>")
    f = sol.get("failure")
    if f:
        loc = f["look_at"]["path"] + (f":{f['look_at']['line']}" if f["look_at"].get("line") else "") if f.get("look_at") else ""
        out.append(f"<p class='bad'>stage <b>{html.escape(f['stage'])}</b> failed [<code>{html.escape(f['id'])}</code>]: {html.escape(f['message'])}"
                   + (f"<br>look at: <code>{html.escape(loc)}</code>" if loc else "") + (f"<br>hint: {html.escape(f['hint'])}" if f.get("hint") else "") + "</p>")
    out.append("<table><tr><th>#</th><th>stage</th><th>type</th><th>planner</th><th>time</th><th>duration</th><th>attached</th><th>details</th></tr>")
    for i, s in enumerate(sol["stages"], 1):
        dur = f"{s['duration_s']:.2f} s" if "duration_s" in s else ""
        facts = "; ".join(f"{k}: {v}" for k, v in (s.get("facts") or {}).items())
        out.append(f"<tr><td>{i}</td><td>{html.escape(s['name'])}</td><td>{s['stage_type']}</td><td>{html.escape(s['planner'])}</td>"
                   f"<td>{s['time_s'] * 1000:.1f} ms</td><td>{dur}</td><td>{', '.join(s['attached'])}</td><td>{html.escape(facts)}</td></tr>")
    out.append("</table>")
    if pictures and sol["stages"]:
        geometry = link_geometry(model)
        out.append("<h2>Key states</h2><div>")
        placed = None
        for stage, end, caption in KEY_STATES:
            if stage not in by:
                continue
            s = by[stage]
            q = s["end_state"] if end == "end" else s["start_state"]
            held = None
            world = [o for o in world0 if o["id"] != obj_id]
            idx = names.index(stage)
            attached_now = bool(s["attached"]) and not (stage == "close hand")
            if attached_now and rel is not None and obj is not None:
                held = (hand["ik_link"], rel, obj)
            elif obj is not None:
                if "detach object" in names and idx > names.index("detach object") and placed is not None:
                    world.append(placed)
                else:
                    world.append(obj)
            if stage == "lower object" and rel is not None:
                from setup_assist.model import Kinematics

                kin = Kinematics.from_model(model)
                qv = np.array([q.get(j, 0.0) for j in model.active_joint_names])
                T = kin.forward(qv[None])[0][kin.link_names.index(hand["ik_link"])] @ rel
                placed = {**obj, "pose": list(T.ravel())}
            png = render_state_png(model, geometry, q, world, held, hand_links, obj_id, caption)
            out.append(f"<figure><img alt='{html.escape(caption)}' src='data:image/png;base64,{base64.b64encode(png).decode()}'><figcaption>{html.escape(stage)}</figcaption></figure>")
        out.append("</div>")
    out.append("</body></html>\n")
    return "\n".join(out)


def write_task_page(path: str | Path, model, sol: dict, **kwargs) -> int:
    """Render and write; the size in bytes."""
    from setup_assist.fileio import write_output

    text = render_task_page(model, sol, **kwargs)
    write_output(path, text)
    return len(text.encode("utf-8"))
