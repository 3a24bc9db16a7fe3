"""Checks of the package's files: discovery findings, YAML duplicates, package.xml, CMake, jump thresholds, Pilz."""

from __future__ import annotations

import logging
import re
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.readers import read_text_lenient
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


def check_files(ctx: Context) -> None:
    """Discovery findings, YAML duplicates, package.xml / CMakeLists, jump thresholds, Pilz."""
    lay = ctx.layout
    ctx.extend(lay.diagnostics)
    for doc in lay.yaml.values():
        for keys, line in doc.duplicates:
            ctx.add(
                "yaml-duplicate-key",
                f"key '{'.'.join(str(k) for k in keys)}' appears twice; the last value wins",
                doc.path,
                line,
            )
    root = lay.root
    if not (root / "package.xml").is_file():
        ctx.add("package-xml-missing", "package.xml is missing: colcon cannot build or install this package", root)
    else:
        text = read_text_lenient(root / "package.xml", "xml") or ""
        # blank out comments (keeping line numbers): a commented-out dependency is not one
        live = re.sub(r"<!--.*?-->", lambda c: re.sub(r"[^\n]", " ", c.group(0)), text, flags=re.S)
        m = re.search(r"<(?:exec_)?depend>\s*warehouse_ros_mongo\s*</", live)
        if m:
            ctx.add(
                "warehouse-dependency",
                "depends on warehouse_ros_mongo, which is not released for several distros (moveit/moveit2#2079)",
                root / "package.xml",
                text[: m.start()].count("\n") + 1,
            )
    cm = root / "CMakeLists.txt"
    if cm.is_file():
        text = read_text_lenient(cm) or ""
        missing = [x for x in ("config", ".setup_assistant") if x not in text]
        if missing:
            ctx.add(
                "cmake-install-incomplete",
                f"CMakeLists.txt does not install {', '.join(missing)} into share/${{PROJECT_NAME}}"
                + (
                    ": MoveIt reads config/ from the installed share directory and fails at launch"
                    if "config" in missing
                    else ": moveit_configs_utils falls back to config/<robot>.urdf/.srdf"
                ),
                cm,
                severity="error" if "config" in missing else "warning",
            )
    if len(lay.controllers_candidates) > 1:
        chosen = lay.paths.get("controllers")
        for c in lay.controllers_candidates:
            p = root / "config" / f"{c}_controllers.yaml"
            if chosen is not None and p != chosen and c != "ros2":
                why = lay.sources.get("controllers") or "precedence moveit > moveit2 > <robot>"
                if why.startswith("*_controllers.yaml precedence"):
                    why = "precedence moveit > moveit2 > <robot>"
                ctx.add(
                    "controllers-ignored-file",
                    f"{p.name} is ignored: MoveIt loads {chosen.name} ({why})",
                    p,
                )
    cfg = root / "config"
    for p in sorted(cfg.rglob("*.yaml")) if cfg.is_dir() else []:
        doc = next((d for d in lay.yaml.values() if Path(d.path) == p), None)
        if doc is None:
            try:
                from setup_assist.runtime.yamlsrc import read_yaml

                doc = read_yaml(p)
            except SetupAssistError:
                continue
            for keys, line in doc.duplicates:  # files MoveIt or the demo launch may read (initial positions, sensors, ...)
                ctx.add(
                    "yaml-duplicate-key",
                    f"key '{'.'.join(str(k) for k in keys)}' appears twice; the last value wins",
                    doc.path,
                    line,
                )
        for keys, line in doc.lines.items():
            if keys and isinstance(keys[-1], str) and "jump_threshold" in keys[-1]:
                v = doc.get(*keys)
                if isinstance(v, (int, float)) and not isinstance(v, bool) and v == 0:
                    ctx.add(
                        "jump-threshold-zero",
                        f"{'.'.join(str(k) for k in keys)} is 0, which disables the joint-space jump check: the arm may "
                        "flip between IK branches at full speed; use e.g. 2.0 (relative)",
                        p,
                        line,
                    )
    pilz = lay.yaml.get("pilz_cartesian_limits")
    if pilz is not None:
        cl = pilz.get("cartesian_limits")
        if not isinstance(cl, dict):
            ctx.add("pilz-schema", "pilz_cartesian_limits.yaml needs a 'cartesian_limits' mapping", pilz.path, 1)
        else:
            for k, sign in (("max_trans_vel", 1), ("max_trans_acc", 1), ("max_trans_dec", -1), ("max_rot_vel", 1)):
                v = cl.get(k)
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    ctx.add(
                        "pilz-schema",
                        f"cartesian_limits.{k} is missing or not a number",
                        pilz.path,
                        pilz.line("cartesian_limits", k),
                    )
                elif v * sign <= 0:
                    want = "negative" if sign < 0 else "positive"
                    ctx.add(
                        "pilz-schema",
                        f"cartesian_limits.{k} must be {want}, got {v}",
                        pilz.path,
                        pilz.line("cartesian_limits", k),
                    )
