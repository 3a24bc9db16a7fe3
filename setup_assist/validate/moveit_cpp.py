"""Checks of ``config/moveit_cpp.yaml``, the parameters ``moveit_py.MoveItPy`` (MoveItCpp) reads.

``MoveItConfigsBuilder(...).moveit_cpp(file_path=...)`` loads the file (default
``config/moveit_cpp.yaml``) and passes its top-level keys as the node's parameters. MoveItCpp
then reads ``planning_scene_monitor_options`` (every key has a default),
``planning_pipelines.pipeline_names`` (without it no pipeline loads and MoveItPy raises) and, for
``PlanningComponent.plan()``, ``plan_request_params`` (or the namespace a script names, as the
moveit2 tutorials do with ``ompl_rrtc:`` / ``pilz_lin:`` blocks): ``planning_pipeline``,
``planner_id``, ``planning_attempts``, ``planning_time``, the two scaling factors.

A pipeline exists when the package has ``config/<name>_planning.yaml``, when moveit_configs_utils
brings it (chomp, ompl, pilz_industrial_motion_planner, stomp; unless a launch file's
``planning_pipelines(pipelines=[...])`` limits the list), or when moveit_cpp.yaml itself defines
it. A planner id exists when the OMPL pipeline has that planner config (ompl_planning.yaml, else
moveit_configs_utils' ompl_defaults.yaml) or, for Pilz, is PTP, LIN or CIRC.
"""

from __future__ import annotations

from pathlib import Path

from setup_assist.errors import SetupAssistError

ROWS = [
    ("moveit-cpp-missing", "info", "files", "no config/moveit_cpp.yaml: a moveit_py script must bring its own MoveItPy parameters"),
    ("moveit-cpp-schema", "error", "files", "moveit_cpp.yaml lacks planning_pipelines.pipeline_names or a section has the wrong type"),
    ("moveit-cpp-unknown-pipeline", "error", "files", "moveit_cpp.yaml names a planning pipeline the package does not have"),
    ("moveit-cpp-unknown-planner", "warning", "files", "a plan_request_params planner_id the pipeline does not have (error for Pilz)"),
    ("moveit-cpp-unknown-group", "warning", "srdf", "a pipeline block in moveit_cpp.yaml configures a group the SRDF does not define"),
]

#: Pipelines moveit_configs_utils brings from its default_configs (jazzy; humble lacks stomp).
DEFAULT_PIPELINES = ("chomp", "ompl", "pilz_industrial_motion_planner", "stomp")
PILZ_PLANNERS = ("PTP", "LIN", "CIRC")
_REQUEST_KEYS = {
    "planning_pipeline": str,
    "planner_id": str,
    "planning_attempts": int,
    "planning_time": float,  # rclcpp reads a double and refuses an integer (no int -> double conversion)
    "max_velocity_scaling_factor": float,
    "max_acceleration_scaling_factor": float,
}


def moveit_cpp_path(layout) -> Path:
    """A launch chain's ``moveit_cpp(file_path=...)``, else ``config/moveit_cpp.yaml``."""
    for call in getattr(layout, "launch_calls", ()):
        rel = call.files.get("moveit_cpp")
        if rel and not rel[0].startswith("package://"):
            return Path(layout.root) / rel[0]
    return Path(layout.root) / "config" / "moveit_cpp.yaml"


def _pipelines(layout, data: dict) -> set[str]:
    limited = next((c.pipelines for c in getattr(layout, "launch_calls", ()) if c.pipelines), None)
    have = set(limited) if limited else set(layout.planning_pipelines) | set(DEFAULT_PIPELINES)
    for k, v in data.items():  # a pipeline defined in moveit_cpp.yaml itself
        if isinstance(v, dict) and ("planning_plugins" in v or "planning_plugin" in v):
            have.add(k)
    return have


def _ompl_configs(layout, data: dict) -> set[str]:
    from setup_assist.runtime.ompl_config import OMPL_DEFAULTS

    doc = layout.yaml.get("ompl_planning")
    pcs = doc.get("planner_configs") if doc is not None else None
    names = set(pcs) if isinstance(pcs, dict) else set(OMPL_DEFAULTS)
    own = data.get("ompl", {}).get("planner_configs") if isinstance(data.get("ompl"), dict) else None
    return names | (set(own) if isinstance(own, dict) else set())


def check_moveit_cpp(ctx) -> None:
    """Findings of moveit_cpp.yaml against the package (pipelines, planner ids, groups)."""
    from setup_assist.runtime.yamlsrc import read_yaml

    lay = ctx.layout
    p = moveit_cpp_path(lay)
    if not p.is_file():
        rel = p.relative_to(lay.root) if p.is_relative_to(lay.root) else p
        ctx.add(
            "moveit-cpp-missing",
            f"no {rel}: MoveItPy (moveit_py) needs planning_pipelines and plan_request_params; "
            "`setup-assist generate` writes one (see docs/generate.md)",
            p,
        )
        return
    try:
        doc = read_yaml(p)
    except SetupAssistError:
        return  # yaml-parse reports it (every config/*.yaml is parsed by check_files)
    data = doc.data
    if not isinstance(data, dict):
        ctx.add("moveit-cpp-schema", "moveit_cpp.yaml must be a mapping of parameter namespaces", p, 1)
        return
    psm = data.get("planning_scene_monitor_options")
    if psm is not None and not isinstance(psm, dict):
        ctx.add("moveit-cpp-schema", "planning_scene_monitor_options must be a mapping", p, doc.line("planning_scene_monitor_options"))
    elif psm is not None:
        w = psm.get("wait_for_initial_state_timeout")
        if w is not None and (isinstance(w, bool) or not isinstance(w, float)):
            ctx.add(
                "moveit-cpp-schema",
                f"planning_scene_monitor_options.wait_for_initial_state_timeout must be a YAML float such as 10.0, got {w!r}: "
                "MoveItCpp reads a double and rclcpp refuses any other type (InvalidParameterTypeException)",
                p,
                doc.line("planning_scene_monitor_options", "wait_for_initial_state_timeout"),
            )
    pp = data.get("planning_pipelines")
    names = pp.get("pipeline_names") if isinstance(pp, dict) else None
    have = _pipelines(lay, data)
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        ctx.add(
            "moveit-cpp-schema",
            "planning_pipelines.pipeline_names must be a non-empty list of pipeline names; without it MoveItCpp loads "
            "no pipeline and MoveItPy raises",
            p,
            doc.line("planning_pipelines", "pipeline_names"),
        )
        names = []
    for i, n in enumerate(names):
        if n not in have:
            ctx.add("moveit-cpp-unknown-pipeline", _unknown_pipeline(n, have), p, doc.line("planning_pipelines", "pipeline_names", i))
    ompl = None
    for ns, body in [("", data)] + [(k, v) for k, v in data.items() if isinstance(v, dict) and "plan_request_params" in v]:
        req = body.get("plan_request_params")
        keys = (ns, "plan_request_params") if ns else ("plan_request_params",)
        if req is None:
            continue
        where = ".".join(keys)
        if not isinstance(req, dict):
            ctx.add("moveit-cpp-schema", f"{where} must be a mapping", p, doc.line(*keys))
            continue
        for k, typ in _REQUEST_KEYS.items():
            v = req.get(k)
            if k not in req or (isinstance(v, typ) and not isinstance(v, bool)):
                continue
            if typ is float and isinstance(v, int) and not isinstance(v, bool):
                msg = (f"{where}.{k} is the integer {v}: write {v}.0. PlanRequestParameters reads a double, and rclcpp "
                       "refuses an integer (InvalidParameterTypeException): MoveItPy raises when it loads the request")
            else:
                msg = f"{where}.{k} has the wrong type ({v!r})"
            ctx.add("moveit-cpp-schema", msg, p, doc.line(*keys, k))
        pl = req.get("planning_pipeline")
        if isinstance(pl, str) and pl not in have:
            ctx.add("moveit-cpp-unknown-pipeline", f"{where}.planning_pipeline: " + _unknown_pipeline(pl, have), p, doc.line(*keys, "planning_pipeline"))
            continue
        if isinstance(pl, str) and names and pl not in names:
            ctx.add("moveit-cpp-unknown-pipeline", f"{where}.planning_pipeline '{pl}' is not in planning_pipelines.pipeline_names "
                    f"({', '.join(names)}): MoveItCpp does not load it", p, doc.line(*keys, "planning_pipeline"))
            continue
        pid = req.get("planner_id")
        if not isinstance(pid, str) or not pid:
            continue
        if pl == "ompl":
            ompl = _ompl_configs(lay, data) if ompl is None else ompl
            if pid not in ompl:
                ctx.add("moveit-cpp-unknown-planner",
                        f"{where}.planner_id '{pid}' is not a planner config of the ompl pipeline ({', '.join(sorted(ompl))}); "
                        "MoveIt logs an error and plans with the group's default planner instead", p, doc.line(*keys, "planner_id"))
        elif pl == "pilz_industrial_motion_planner" and pid not in PILZ_PLANNERS:
            ctx.add("moveit-cpp-unknown-planner",
                    f"{where}.planner_id '{pid}' is not a Pilz planner ({', '.join(PILZ_PLANNERS)}): every request with it fails",
                    p, doc.line(*keys, "planner_id"), severity="error")
    if ctx.srdf is not None:
        groups = {g.name for g in ctx.srdf.groups}
        for pl in sorted(have & set(data)):
            block = data[pl]
            for g, v in block.items() if isinstance(block, dict) else ():
                if isinstance(v, dict) and ({"planner_configs", "default_planner_config"} & set(v)) and g not in groups:
                    ctx.add("moveit-cpp-unknown-group", f"{pl}.{g}: '{g}' is not a group of the SRDF ({', '.join(sorted(groups))}); "
                            "these settings never apply", p, doc.line(pl, g))


def _unknown_pipeline(name: str, have: set[str]) -> str:
    return (f"pipeline '{name}' does not exist: neither config/{name}_planning.yaml nor a moveit_configs_utils default "
            f"(known: {', '.join(sorted(have))})")


__all__ = ["ROWS", "check_moveit_cpp", "moveit_cpp_path"]
