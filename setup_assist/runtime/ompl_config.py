"""ompl_planning.yaml: planner configurations and per-group planner settings."""

from __future__ import annotations

from dataclasses import dataclass, field

from setup_assist.errors import Diagnostic
from setup_assist.runtime.limits import _num
from setup_assist.runtime.yamlsrc import YamlDoc

#: MoveIt's default ``longest_valid_segment_fraction`` (ompl_interface).
DEFAULT_LVSF = 0.005


@dataclass(frozen=True)
class GroupPlannerSettings:
    """A group's entry of ompl_planning.yaml."""

    default_planner_config: str | None = None
    planner_configs: tuple[str, ...] = ()
    projection_evaluator: str | None = None
    longest_valid_segment_fraction: float = DEFAULT_LVSF
    extra: dict = field(default_factory=dict)


#: ``moveit_configs_utils/default_configs/ompl_defaults.yaml``: merged when a package's
#: ompl_planning.yaml has no ``planner_configs``.
OMPL_DEFAULTS: dict[str, dict] = {
    "AnytimePathShortening": {
        "type": "geometric::AnytimePathShortening",
        "shortcut": 1,
        "hybridize": 1,
        "max_hybrid_paths": 24,
        "num_planners": 4,
        "planners": "",
    },
    "SBL": {"type": "geometric::SBL", "range": 0.0},
    "EST": {"type": "geometric::EST", "range": 0.0, "goal_bias": 0.05},
    "LBKPIECE": {"type": "geometric::LBKPIECE", "range": 0.0, "border_fraction": 0.9, "min_valid_path_fraction": 0.5},
    "BKPIECE": {
        "type": "geometric::BKPIECE",
        "range": 0.0,
        "border_fraction": 0.9,
        "failed_expansion_score_factor": 0.5,
        "min_valid_path_fraction": 0.5,
    },
    "KPIECE": {
        "type": "geometric::KPIECE",
        "range": 0.0,
        "goal_bias": 0.05,
        "border_fraction": 0.9,
        "failed_expansion_score_factor": 0.5,
        "min_valid_path_fraction": 0.5,
    },
    "RRT": {"type": "geometric::RRT", "range": 0.0, "goal_bias": 0.05},
    "RRTConnect": {"type": "geometric::RRTConnect", "range": 0.0},
    "RRTstar": {"type": "geometric::RRTstar", "range": 0.0, "goal_bias": 0.05, "delay_collision_checking": 1},
    "TRRT": {
        "type": "geometric::TRRT",
        "range": 0.0,
        "goal_bias": 0.05,
        "max_states_failed": 10,
        "temp_change_factor": 2.0,
        "min_temperature": 10e-10,
        "init_temperature": 10e-6,
        "frountier_threshold": 0.0,
        "frountierNodeRatio": 0.1,
        "k_constant": 0.0,
    },
    "PRM": {"type": "geometric::PRM", "max_nearest_neighbors": 10},
    "PRMstar": {"type": "geometric::PRMstar"},
    "FMT": {
        "type": "geometric::FMT",
        "num_samples": 1000,
        "radius_multiplier": 1.1,
        "nearest_k": 1,
        "cache_cc": 1,
        "heuristics": 0,
        "extended_fmt": 1,
    },
    "BFMT": {
        "type": "geometric::BFMT",
        "num_samples": 1000,
        "radius_multiplier": 1.0,
        "nearest_k": 1,
        "balanced": 0,
        "optimality": 1,
        "heuristics": 1,
        "cache_cc": 1,
        "extended_fmt": 1,
    },
    "PDST": {"type": "geometric::PDST"},
    "STRIDE": {
        "type": "geometric::STRIDE",
        "range": 0.0,
        "goal_bias": 0.05,
        "use_projected_distance": 0,
        "degree": 16,
        "max_degree": 18,
        "min_degree": 12,
        "max_pts_per_leaf": 6,
        "estimated_dimension": 0.0,
        "min_valid_path_fraction": 0.2,
    },
    "BiTRRT": {
        "type": "geometric::BiTRRT",
        "range": 0.0,
        "temp_change_factor": 0.1,
        "init_temperature": 100,
        "frountier_threshold": 0.0,
        "frountier_node_ratio": 0.1,
        "cost_threshold": 1e300,
    },
    "LBTRRT": {"type": "geometric::LBTRRT", "range": 0.0, "goal_bias": 0.05, "epsilon": 0.4},
    "BiEST": {"type": "geometric::BiEST", "range": 0.0},
    "ProjEST": {"type": "geometric::ProjEST", "range": 0.0, "goal_bias": 0.05},
    "LazyPRM": {"type": "geometric::LazyPRM", "range": 0.0},
    "LazyPRMstar": {"type": "geometric::LazyPRMstar"},
    "SPARS": {
        "type": "geometric::SPARS",
        "stretch_factor": 3.0,
        "sparse_delta_fraction": 0.25,
        "dense_delta_fraction": 0.001,
        "max_failures": 1000,
    },
    "SPARStwo": {
        "type": "geometric::SPARStwo",
        "stretch_factor": 3.0,
        "sparse_delta_fraction": 0.25,
        "dense_delta_fraction": 0.001,
        "max_failures": 5000,
    },
}

#: Keys of ompl_planning.yaml that are pipeline settings, not groups.
PIPELINE_KEYS = {
    "planning_plugin",
    "planning_plugins",
    "request_adapters",
    "response_adapters",
    "start_state_max_bounds_error",
    "jiggle_fraction",
    "planner_configs",
    "default_planner_request_adapters",
}

#: Per-group keys MoveIt's ompl_interface reads.
GROUP_KEYS = {
    "default_planner_config",
    "planner_configs",
    "projection_evaluator",
    "longest_valid_segment_fraction",
    "maximum_waypoint_distance",
    "enforce_joint_model_state_space",
    "enforce_constrained_state_space",
}


def read_ompl(
    doc: YamlDoc | None, group_names: tuple[str, ...]
) -> tuple[dict[str, dict], dict[str, GroupPlannerSettings], list[Diagnostic]]:
    """Planner configs and per-group settings from ompl_planning.yaml (defaults when absent)."""
    diags: list[Diagnostic] = []
    groups: dict[str, GroupPlannerSettings] = {g: GroupPlannerSettings() for g in group_names}
    if doc is None or doc.data is None:
        return dict(OMPL_DEFAULTS), groups, diags
    p = doc.path
    data = doc.data
    if not isinstance(data, dict):
        diags.append(Diagnostic("error", "ompl-schema", "ompl_planning.yaml must be a mapping", p, 1))
        return dict(OMPL_DEFAULTS), groups, diags
    pcs = data.get("planner_configs")
    if pcs is None:
        configs = dict(OMPL_DEFAULTS)
    elif not isinstance(pcs, dict):
        diags.append(
            Diagnostic(
                "error",
                "ompl-schema",
                "'planner_configs' must map config name -> {type: geometric::NAME, ...}",
                p,
                doc.line("planner_configs"),
            )
        )
        configs = dict(OMPL_DEFAULTS)
    else:
        configs = {}
        for name, ent in pcs.items():
            ln = doc.line("planner_configs", name)
            if not isinstance(ent, dict) or not isinstance(ent.get("type"), str):
                diags.append(
                    Diagnostic(
                        "error",
                        "ompl-schema",
                        f"planner config '{name}' needs a string 'type' (geometric::NAME)",
                        p,
                        ln,
                    )
                )
                continue
            configs[str(name)] = dict(ent)
    for g in group_names:
        ent = data.get(g)
        if ent is None:
            continue
        ln = doc.line(g)
        if not isinstance(ent, dict):
            diags.append(Diagnostic("error", "ompl-schema", f"group entry '{g}' must be a mapping", p, ln))
            continue
        dpc = ent.get("default_planner_config")
        if dpc is not None and not isinstance(dpc, str):
            diags.append(
                Diagnostic(
                    "error",
                    "ompl-schema",
                    f"{g}.default_planner_config must be a string",
                    p,
                    doc.line(g, "default_planner_config"),
                )
            )
            dpc = None
        lst = ent.get("planner_configs", [])
        if not isinstance(lst, list) or not all(isinstance(x, str) for x in lst):
            diags.append(
                Diagnostic(
                    "error",
                    "ompl-schema",
                    f"{g}.planner_configs must be a list of config names",
                    p,
                    doc.line(g, "planner_configs"),
                )
            )
            lst = []
        lvsf = ent.get("longest_valid_segment_fraction", DEFAULT_LVSF)
        if _num(lvsf) is None or not (0.0 < float(lvsf) < 1.0):
            diags.append(
                Diagnostic(
                    "error",
                    "ompl-schema",
                    f"{g}.longest_valid_segment_fraction must be a number in (0, 1), got {lvsf!r}",
                    p,
                    doc.line(g, "longest_valid_segment_fraction"),
                )
            )
            lvsf = DEFAULT_LVSF
        pe = ent.get("projection_evaluator")
        if pe is not None and not isinstance(pe, str):
            diags.append(
                Diagnostic(
                    "error",
                    "ompl-schema",
                    f"{g}.projection_evaluator must be a string such as joints(j1,j2)",
                    p,
                    doc.line(g, "projection_evaluator"),
                )
            )
            pe = None
        for k in ent:
            if k not in GROUP_KEYS:
                diags.append(
                    Diagnostic(
                        "warning",
                        "ompl-unknown-key",
                        f"{g}: unknown key '{k}' (known: {', '.join(sorted(GROUP_KEYS))})",
                        p,
                        doc.line(g, k),
                    )
                )
        groups[g] = GroupPlannerSettings(
            default_planner_config=dpc,
            planner_configs=tuple(lst),
            projection_evaluator=pe,
            longest_valid_segment_fraction=float(lvsf),
            extra={
                k: v
                for k, v in ent.items()
                if k
                not in (
                    "default_planner_config",
                    "planner_configs",
                    "projection_evaluator",
                    "longest_valid_segment_fraction",
                )
            },
        )
    return configs, groups, diags
