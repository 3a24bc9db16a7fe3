"""Checks of ompl_planning.yaml: planner types and parameters, config references, pipeline block."""

from __future__ import annotations

import logging

from setup_assist.runtime.ompl_planners import CONTEXT_KEYS, MOVEIT_PLANNER_TYPES, PLANNERS, check_config, type_name
from setup_assist.runtime.robot import GROUP_KEYS, OMPL_DEFAULTS, PIPELINE_KEYS
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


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
            default = name in used or name.removesuffix("kConfigDefault") in used
            consequence = (
                "it is a group's default_planner_config, so every default request of that group fails"
                if default
                else "no group uses it by default, so only a request that selects it fails (a leftover, e.g. TrajOpt?)"
            )
            ctx.add(
                "ompl-planner-unknown",
                f"planner config '{name}': type '{ent['type']}' is not a planner MoveIt registers; MoveIt reports "
                f"'Unknown planner' and {consequence}. Known: {', '.join('geometric::' + x for x in MOVEIT_PLANNER_TYPES)}",
                doc.path,
                line,
                severity="error" if default else "warning",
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
                        f"{key}.planner_configs lists '{n}', which planner_configs does not define "
                        "(only a request that selects it fails)",
                        doc.path,
                        doc.line(key, "planner_configs", i),
                        severity="warning",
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
