"""Checks of moveit_controllers.yaml and its consistency with ros2_controllers.yaml."""

from __future__ import annotations

import logging

from setup_assist.runtime.yamlsrc import YamlDoc
from setup_assist.validate.checks import (
    KNOWN_CONTROLLER_MANAGERS,
    KNOWN_CONTROLLER_TYPES,
)
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


def _controllers_block(doc: YamlDoc) -> tuple[dict, tuple]:
    d = doc.data if isinstance(doc.data, dict) else {}
    if isinstance(d.get("moveit_simple_controller_manager"), dict):
        return d["moveit_simple_controller_manager"], ("moveit_simple_controller_manager",)
    return d, ()


def _ros2_controllers(ctx: Context) -> tuple[dict[str, dict], YamlDoc | None]:
    doc = ctx.layout.yaml.get("ros2_controllers")
    if doc is None or not isinstance(doc.data, dict):
        return {}, doc
    cm = doc.get("controller_manager", "ros__parameters")
    out: dict[str, dict] = {}
    if not isinstance(cm, dict):
        ctx.add(
            "ros2-controllers-schema",
            "ros2_controllers.yaml needs controller_manager: ros__parameters: {<controller>: {type: ...}}",
            doc.path,
            doc.line("controller_manager"),
        )
        return out, doc
    for name, ent in cm.items():
        if name in ("update_rate",) or not isinstance(ent, dict):
            continue
        if not isinstance(ent.get("type"), str):
            ctx.add(
                "ros2-controllers-schema",
                f"controller '{name}' has no type",
                doc.path,
                doc.line("controller_manager", "ros__parameters", name),
            )
        params = doc.get(name, "ros__parameters", default={})
        joints = params.get("joints") if isinstance(params, dict) else None
        if joints is None and isinstance(params, dict) and isinstance(params.get("joint"), str):
            joints = [params["joint"]]
        out[name] = {
            "type": ent.get("type"),
            "joints": joints,
            "line": doc.line("controller_manager", "ros__parameters", name),
        }
    if not any(
        isinstance(v.get("type"), str) and v["type"].startswith("joint_state_broadcaster/") for v in out.values()
    ):
        ctx.add(
            "ros2-joint-state-broadcaster",
            "no joint_state_broadcaster: MoveIt gets no /joint_states from ros2_control",
            doc.path,
            doc.line("controller_manager"),
        )
    return out, doc


def check_controllers_file(ctx: Context) -> None:
    """moveit_controllers.yaml structure, types, and consistency with ros2_controllers.yaml."""
    doc = ctx.layout.yaml.get("controllers")
    if doc is None or ctx.layout.paths.get("controllers") == ctx.layout.root / "config" / "ros2_controllers.yaml":
        return
    ctx.moveit_controllers = {}
    data = doc.data if isinstance(doc.data, dict) else None
    if data is None:
        ctx.add("controllers-schema", "moveit_controllers.yaml must be a mapping", doc.path, 1)
        return
    mgr = data.get("moveit_controller_manager")
    if mgr is None:
        ctx.add(
            "controllers-manager",
            "moveit_controller_manager is not set; MoveIt starts without a controller manager",
            doc.path,
            1,
        )
    elif mgr not in KNOWN_CONTROLLER_MANAGERS:
        ctx.add(
            "controllers-manager",
            f"moveit_controller_manager '{mgr}' is not a known manager ({', '.join(KNOWN_CONTROLLER_MANAGERS)})",
            doc.path,
            doc.line("moveit_controller_manager"),
        )
    if mgr == "moveit_ros_control_interface/Ros2ControlManager":
        return  # controllers come from ros2_control at run time
    block, prefix = _controllers_block(doc)
    names = block.get("controller_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        ctx.add(
            "controllers-schema",
            "moveit_simple_controller_manager.controller_names must be a list of names",
            doc.path,
            doc.line(*prefix, "controller_names") or 1,
        )
        return
    ctrls: dict[str, dict] = {}
    for i, n in enumerate(names):
        ent = block.get(n)
        line = doc.line(*prefix, "controller_names", i)
        if not isinstance(ent, dict):
            ctx.add(
                "controller-missing-entry",
                f"controller '{n}' is listed in controller_names but has no configuration block",
                doc.path,
                line,
            )
            continue
        ln = doc.line(*prefix, n)
        t = ent.get("type")
        if t not in KNOWN_CONTROLLER_TYPES:
            ctx.add(
                "controller-type",
                f"controller '{n}': type {t!r} is not one of {', '.join(KNOWN_CONTROLLER_TYPES)}",
                doc.path,
                doc.line(*prefix, n, "type") or ln,
            )
        if "action_ns" not in ent:
            ctx.add(
                "controller-action-ns-missing",
                f"controller '{n}' has no action_ns (moveit/moveit2#3566); MoveIt cannot reach its action server",
                doc.path,
                ln,
            )
        joints = ent.get("joints")
        if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
            ctx.add(
                "controllers-schema",
                f"controller '{n}': joints must be a non-empty list of joint names",
                doc.path,
                doc.line(*prefix, n, "joints") or ln,
            )
            joints = []
        ctrls[n] = {"joints": joints, "line": ln}
    for k, v in block.items():
        if k != "controller_names" and isinstance(v, dict) and "joints" in v and k not in names:
            ctx.add(
                "controller-missing-entry",
                f"controller '{k}' has a configuration block but is not in controller_names (MoveIt ignores it)",
                doc.path,
                doc.line(*prefix, k),
                severity="warning",
            )
    ctx.moveit_controllers = ctrls
    ros2, rdoc = _ros2_controllers(ctx)
    if rdoc is None:
        if ctrls:
            ctx.add(
                "ros2-controllers-missing",
                "config/ros2_controllers.yaml is missing: MoveIt does not read it, but the Setup Assistant's demo launch "
                "spawns the controllers from it (fine if your ros2_control bringup lives in another package)",
                ctx.layout.root / "config",
            )
        return
    for n, c in ctrls.items():
        if n not in ros2:
            ctx.add(
                "controller-name-mismatch",
                f"MoveIt controller '{n}' is not defined in ros2_controllers.yaml (defined: {', '.join(sorted(ros2)) or 'none'}); spawning it fails",
                doc.path,
                c["line"],
            )
            continue
        rj = ros2[n]["joints"]
        if (
            isinstance(rj, list)
            and c["joints"]
            and list(rj) != list(c["joints"])
            and not (len(rj) == 1 and rj[0] in c["joints"])
        ):
            ctx.add(
                "controller-joints-mismatch",
                f"controller '{n}' commands {c['joints']} in moveit_controllers.yaml but {rj} in ros2_controllers.yaml",
                doc.path,
                c["line"],
            )
