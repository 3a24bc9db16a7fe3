"""Static checks of a MoveIt config package: files, schemas, names, bounds, collisions of poses.

:class:`Context` collects findings (``Diagnostic`` with a registered check id) and records which
stages could run; each ``check_*`` function covers one file or one concern.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from setup_assist.errors import Diagnostic, SetupAssistError
from setup_assist.runtime.ompl_planners import CONTEXT_KEYS, MOVEIT_PLANNER_TYPES, PLANNERS, check_config, type_name
from setup_assist.runtime.package import PackageLayout
from setup_assist.runtime.robot import GROUP_KEYS, OMPL_DEFAULTS, PIPELINE_KEYS
from setup_assist.runtime.yamlsrc import YamlDoc
from setup_assist.srdf import KNOWN_ELEMENTS
from setup_assist.validate.checks import (
    CHAIN_SOLVERS,
    CHECKS,
    KNOWN_CONTROLLER_MANAGERS,
    KNOWN_CONTROLLER_TYPES,
    KNOWN_KINEMATICS_PLUGINS,
)

log = logging.getLogger(__name__)

_SRDF_TAGS = (*sorted(KNOWN_ELEMENTS), "chain", "joint", "link")


@dataclass
class Context:
    """State shared by the checks of one validation run."""

    layout: PackageLayout
    findings: list[Diagnostic] = field(default_factory=list)
    stages: set[str] = field(default_factory=lambda: {"files"})
    model: object = None
    srdf: object = None
    pm: object = None
    validity: object = None
    moveit_controllers: dict = field(default_factory=dict)

    def add(
        self,
        code: str,
        message: str,
        path: str | Path | None = None,
        line: int | None = None,
        severity: str | None = None,
    ) -> None:
        """Record a finding with check id ``code`` (its registered severity unless given)."""
        info = CHECKS[code]
        self.findings.append(
            Diagnostic(severity or info.severity, code, message, str(path) if path is not None else None, line)
        )

    def extend(self, diags) -> None:
        """Record findings made by the runtime's readers (ids are shared with the registry)."""
        for d in diags:
            if d.code not in CHECKS:
                raise KeyError(f"finding with unregistered check id {d.code!r}: {d}")
            self.findings.append(d)


# ---------------------------------------------------------------------------------------------
# files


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
        text = (root / "package.xml").read_text(encoding="utf-8", errors="replace")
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
        text = cm.read_text(encoding="utf-8", errors="replace")
        missing = [x for x in ("config", ".setup_assistant") if x not in text]
        if missing:
            ctx.add(
                "cmake-install-incomplete",
                f"CMakeLists.txt does not install {', '.join(missing)} into share/${{PROJECT_NAME}}",
                cm,
            )
    if len(lay.controllers_candidates) > 1:
        chosen = lay.paths.get("controllers")
        for c in lay.controllers_candidates:
            p = root / "config" / f"{c}_controllers.yaml"
            if chosen is not None and p != chosen and c != "ros2":
                ctx.add(
                    "controllers-ignored-file",
                    f"{p.name} is ignored: MoveIt loads {chosen.name} (precedence moveit > moveit2 > <robot>)",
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


def check_kinematics_file(ctx: Context) -> None:
    """kinematics.yaml types, solver names and timeouts."""
    from setup_assist.runtime.robot import read_kinematics

    doc = ctx.layout.yaml.get("kinematics")
    if doc is None:
        return
    kin, diags = read_kinematics(doc)
    ctx.extend(diags)
    for g, ks in kin.items():
        line = doc.line(g, "kinematics_solver") or doc.line(g)
        if ks.solver == "None":
            ctx.add(
                "kinematics-solver-none",
                f"group '{g}': kinematics_solver is 'None' (MSA's unset default); pick e.g. kdl_kinematics_plugin/KDLKinematicsPlugin",
                doc.path,
                line,
            )
        elif ks.solver not in KNOWN_KINEMATICS_PLUGINS and "ikfast" not in ks.solver.lower():
            ctx.add(
                "kinematics-solver-unknown",
                f"group '{g}': kinematics_solver '{ks.solver}' is not a known plugin (known: {', '.join(KNOWN_KINEMATICS_PLUGINS)}, *_ikfast_plugin/...)",
                doc.path,
                line,
            )
        if ks.timeout < 0.001 or ks.timeout > 5.0:
            ctx.add(
                "kinematics-timeout",
                f"group '{g}': kinematics_solver_timeout {ks.timeout:g} s is implausible (typical 0.005-0.1)",
                doc.path,
                doc.line(g, "kinematics_solver_timeout"),
            )


def check_ompl_file(ctx: Context) -> None:
    """Planner types and parameters, config references, pipeline block."""
    doc = ctx.layout.yaml.get("ompl_planning")
    if doc is None or not isinstance(doc.data, dict):
        return
    data = doc.data
    configs = data.get("planner_configs") if isinstance(data.get("planner_configs"), dict) else None
    merged = dict(configs) if configs is not None else dict(OMPL_DEFAULTS)
    used = {
        ent.get("default_planner_config")
        for key, ent in data.items()
        if key not in PIPELINE_KEYS and isinstance(ent, dict) and isinstance(ent.get("default_planner_config"), str)
    }
    unsupported: list[str] = []
    for name, ent in (configs or {}).items():
        if not isinstance(ent, dict) or not isinstance(ent.get("type"), str):
            continue  # reported as ompl-schema by the reader
        line = doc.line("planner_configs", name, "type") or doc.line("planner_configs", name)
        t = type_name(ent["type"])
        if not ent["type"].startswith("geometric::") or t not in MOVEIT_PLANNER_TYPES:
            ctx.add(
                "ompl-planner-unknown",
                f"planner config '{name}': type '{ent['type']}' is not a planner MoveIt registers; MoveIt reports "
                f"'Unknown planner'. Known: {', '.join('geometric::' + x for x in MOVEIT_PLANNER_TYPES)}",
                doc.path,
                line,
            )
            continue
        if t in PLANNERS:
            table = PLANNERS[t][1]
            for k in ent:
                if k not in CONTEXT_KEYS and k not in table:
                    ctx.add(
                        "ompl-param-unknown",
                        f"planner config '{name}' ({t}): '{k}' is not a known parameter of {t}; MoveIt silently ignores "
                        f"unknown parameters and the bundled runtime refuses them. Known: {', '.join(sorted(table)) or '(none)'}",
                        doc.path,
                        doc.line("planner_configs", name, k),
                    )
        problems = [p for p in check_config(name, ent) if "unknown parameter" not in p]
        if not problems:
            continue
        if name in used or name.removesuffix("kConfigDefault") in used:
            for p in problems:
                ctx.add(
                    "ompl-planner-unsupported",
                    f"{p}; it is a group's default_planner_config, so the dynamic checks cannot plan with it",
                    doc.path,
                    line,
                )
        else:
            unsupported.append(name)
    if unsupported:
        ctx.add(
            "ompl-planner-unsupported",
            f"{len(unsupported)} planner config(s) MoveIt can run but the bundled runtime (PyPI ompl) cannot: "
            f"{', '.join(unsupported)}; none is a group default, so only --planner requests are affected",
            doc.path,
            doc.line("planner_configs"),
            severity="info",
        )
    groups = {g.name for g in ctx.srdf.groups} if ctx.srdf is not None else None
    for key, ent in data.items():
        if key in PIPELINE_KEYS or not isinstance(ent, dict):
            continue
        if groups is not None and key not in groups:
            ctx.add(
                "ompl-unknown-group",
                f"'{key}' is not a planning group of the SRDF; MoveIt ignores these settings (groups: {', '.join(sorted(groups))})",
                doc.path,
                doc.line(key),
            )
        dpc = ent.get("default_planner_config")
        if isinstance(dpc, str) and dpc not in merged and dpc.removesuffix("kConfigDefault") not in merged:
            ctx.add(
                "ompl-config-missing",
                f"{key}.default_planner_config '{dpc}' is not defined in planner_configs (defined: {', '.join(merged)})",
                doc.path,
                doc.line(key, "default_planner_config"),
            )
        lst = ent.get("planner_configs")
        if isinstance(lst, list):
            for i, n in enumerate(lst):
                if isinstance(n, str) and n not in merged:
                    ctx.add(
                        "ompl-config-missing",
                        f"{key}.planner_configs lists '{n}', which planner_configs does not define",
                        doc.path,
                        doc.line(key, "planner_configs", i),
                    )
        for k in ent:
            if k not in GROUP_KEYS and groups is not None and key in groups:
                pass  # reported by the reader as ompl-unknown-key
    has_jazzy = "planning_plugins" in data or "response_adapters" in data
    has_humble = "planning_plugin" in data
    if not has_jazzy and not has_humble:
        ctx.add(
            "ompl-pipeline",
            "no planning_plugins (Jazzy) or planning_plugin (Humble): moveit_configs_utils' defaults supply the plugin",
            doc.path,
            1,
        )
    elif has_jazzy and has_humble:
        ctx.add(
            "ompl-pipeline",
            "both planning_plugin (Humble schema) and planning_plugins (Jazzy schema) are set",
            doc.path,
            doc.line("planning_plugin"),
        )
    ra = data.get("request_adapters")
    if has_jazzy and isinstance(ra, str):
        ctx.add(
            "ompl-pipeline",
            "request_adapters is a Humble-style string; Jazzy expects a list of default_planning_request_adapters/...",
            doc.path,
            doc.line("request_adapters"),
        )
    elif isinstance(ra, list) and any(
        isinstance(x, str) and x.startswith("default_planner_request_adapters/") for x in ra
    ):
        ctx.add(
            "ompl-pipeline",
            "request_adapters lists Humble adapter names (default_planner_request_adapters/...) in the Jazzy list schema",
            doc.path,
            doc.line("request_adapters"),
        )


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
            )
    ctx.moveit_controllers = ctrls
    ros2, rdoc = _ros2_controllers(ctx)
    if rdoc is None:
        if ctrls:
            ctx.add(
                "ros2-controllers-missing",
                "config/ros2_controllers.yaml is missing: the demo launch cannot spawn these controllers",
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


# ---------------------------------------------------------------------------------------------
# robot, SRDF, cross-file names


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
                "resource_retriever, which needs package:// or file:// URIs (write package://<package>/...)",
                model.source_path,
                None,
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


def check_srdf_alone(ctx: Context) -> None:
    """Unknown elements, duplicates, references between groups, virtual joint types."""
    s = ctx.srdf
    p = s.path
    for tag, line in s.unknown_elements:
        base = tag.split("/")[-1]
        close = _closest(base, _SRDF_TAGS)
        if close:
            ctx.add(
                "srdf-unknown-element",
                f"<{tag}> is not an SRDF element; did you mean <{close}>? srdfdom ignores it, so its content is lost",
                p,
                line,
                severity="error",
            )
        else:
            ctx.add("srdf-unknown-element", f"<{tag}> is not an SRDF element MoveIt reads; it is ignored", p, line)
    seen: dict[str, int | None] = {}
    for g in s.groups:
        if g.name in seen:
            ctx.add(
                "srdf-duplicate-group", f"group '{g.name}' is defined twice (first at line {seen[g.name]})", p, g.line
            )
        seen.setdefault(g.name, g.line)
    names = set(seen)
    for g in s.groups:
        for sub in g.subgroups:
            if sub not in names:
                ctx.add(
                    "srdf-unknown-group", f"group '{g.name}' includes subgroup '{sub}', which is not defined", p, g.line
                )
    st: dict[tuple[str, str], int | None] = {}
    for gs in s.group_states:
        if gs.group not in names:
            ctx.add(
                "srdf-unknown-group",
                f"group_state '{gs.name}' is for group '{gs.group}', which is not defined",
                p,
                gs.line,
            )
        key = (gs.group, gs.name)
        if key in st:
            ctx.add(
                "srdf-duplicate-state",
                f"group_state '{gs.name}' of group '{gs.group}' is defined twice (first at line {st[key]})",
                p,
                gs.line,
            )
        st.setdefault(key, gs.line)
    for e in s.end_effectors:
        for gname in (e.group, e.parent_group):
            if gname and gname not in names:
                ctx.add(
                    "srdf-unknown-group",
                    f"end_effector '{e.name}' names group '{gname}', which is not defined",
                    p,
                    e.line,
                )
    for v in s.virtual_joints:
        if v.type not in ("fixed", "floating", "planar"):
            ctx.add(
                "virtual-joint-type",
                f"virtual_joint '{v.name}' has type '{v.type}'; MoveIt knows fixed, floating, planar",
                p,
                v.line,
            )


def _closest(word: str, vocab) -> str | None:
    best, bd = None, 3
    for v in vocab:
        d = _edit_distance(word, v)
        if d < bd and d > 0:
            best, bd = v, d
    return best if bd <= 2 else None


def _edit_distance(a: str, b: str) -> int:
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1]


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
                f"virtual_joint '{v.name}' attaches '{v.child_link}', but the URDF's root link is '{model.root_link}'",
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
    names = model.active_joint_names
    lim = pm.limits
    for gs in s.group_states:
        g = pm.groups.get(gs.group)
        if g is None:
            continue
        vals = gs.as_dict()
        for j in vals:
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
        missing = [v for v in g.variables if v not in vals]
        if missing:
            ctx.add(
                "pose-incomplete",
                f"group_state '{gs.name}' of '{gs.group}' does not set {', '.join(missing)}",
                p,
                gs.line,
            )
        for j, v in vals.items():
            if j in names and model.joint(j).type != "continuous":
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
                ctx.add(
                    "projection-evaluator-joint",
                    f"{gname}.projection_evaluator {pe} names {', '.join(bad)}, not joints of the group",
                    odoc.path if odoc else None,
                    odoc.line(gname, "projection_evaluator") if odoc else None,
                )
    # controllers cover groups
    ctrls = ctx.moveit_controllers
    if ctrls:
        covered = {j for c in ctrls.values() for j in c["joints"]}
        for gname, g in pm.groups.items():
            miss = [v for v in g.variables if v not in covered]
            if miss:
                ctx.add(
                    "group-not-controlled",
                    f"group '{gname}': no controller commands {', '.join(miss)}; MoveIt cannot execute its trajectories",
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
                f"group_state '{gs.name}' of '{gs.group}' is in collision: {val.explain(q)}",
                ctx.srdf.path,
                gs.line,
            )
