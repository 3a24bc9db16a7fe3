"""Contexts of the planning files: ``kinematics.yaml``, ``joint_limits.yaml``, ``ompl_planning.yaml``."""

from __future__ import annotations

from typing import Any

from setup_assist.emit.inputs import PackageInputs
from setup_assist.emit.semantics import KDL
from setup_assist.emit.spec import OMPL_PLANNERS
from setup_assist.emit.yamlfmt import yaml_float, yaml_scalar
from setup_assist.errors import SpecError

DEFAULT_SEARCH_RESOLUTION = 0.005
DEFAULT_IK_TIMEOUT = 0.005
DEFAULT_VELOCITY_SCALING = 0.1
DEFAULT_ACCELERATION_SCALING = 0.1
#: Default acceleration limit = max_velocity / this time [s] (full speed after one second).
DEFAULT_ACCELERATION_TIME = 1.0
#: Velocity limit written for joints whose URDF velocity is 0 or absent (MSA writes
#: ``has_velocity_limits: false``, and such a joint cannot be time-parameterized) [rad/s], [m/s].
FALLBACK_VELOCITY = {"revolute": 1.0, "continuous": 1.0, "prismatic": 0.1}
DEFAULT_PLANNER = "RRTConnect"
LONGEST_VALID_SEGMENT_FRACTION = 0.005


# ---------------------------------------------------------------------------------------------
# config/kinematics.yaml


def kinematics_context(inp: PackageInputs) -> dict[str, Any]:
    """One entry per group with a solver, sorted by group name (MSA's std::map order)."""
    specs = {k.group: k for k in inp.spec.kinematics}
    for g in specs:
        if g not in inp.semantics.groups:
            raise SpecError(
                f"kinematics: unknown group '{g}'; valid: {', '.join(inp.semantics.groups)}",
                path=inp.spec.path,
                line=specs[g].line,
            )
    entries = []
    for name in sorted(inp.semantics.groups):
        info = inp.semantics.groups[name]
        ks = specs.get(name)
        solver = (
            ks.solver
            if ks is not None
            else (KDL if info.is_chain and not info.is_end_effector and info.variables else None)
        )
        if not solver or solver == "None":
            continue
        entries.append(
            {
                "name": name,
                "solver": solver,
                "search_resolution": yaml_float(
                    ks.search_resolution if ks and ks.search_resolution else DEFAULT_SEARCH_RESOLUTION
                ),
                "timeout": yaml_float(ks.timeout if ks and ks.timeout else DEFAULT_IK_TIMEOUT),
                "attempts": ks.attempts if ks else None,
                "parameters": [(k, yaml_scalar(v)) for k, v in (ks.parameters if ks else ())],
            }
        )
    return {"groups": entries}


# ---------------------------------------------------------------------------------------------
# config/joint_limits.yaml


def joint_limits_context(inp: PackageInputs) -> dict[str, Any]:
    """Every single-variable joint of every group (incl. mimic, passive), sorted by name."""
    model, spec = inp.model, inp.spec
    names = sorted({j for g in inp.semantics.groups.values() for j in g.single_dof})
    planar = _planar_variables(inp)
    names = sorted({*names, *planar})
    acc = dict(spec.max_acceleration)
    vel = dict(spec.max_velocity)
    for kind, d in (("max_acceleration", acc), ("max_velocity", vel)):
        for j in d:
            if j not in names:
                raise SpecError(
                    f"joint_limits.{kind}: '{j}' is not a moving joint of any group; valid: {', '.join(names)}",
                    path=spec.path,
                )
    joints = []
    any_default = any_default_velocity = False
    for n in names:
        if n in planar:  # MoveIt gives a planar joint's variables no velocity bounds
            jtype, urdf_v = planar[n], float("inf")
        else:
            j = model.joint(n)
            jtype = j.type
            urdf_v = j.limit.velocity if j.limit is not None else float("inf")
        v = vel.get(n, urdf_v)
        v_note = ""
        if not (v == v and 0.0 < v < float("inf")):  # 0, missing (inf) or NaN
            v = FALLBACK_VELOCITY[jtype]
            v_note = (
                "  # a planar virtual joint has no velocity limit in MoveIt: default, put your base's limit here"
                if n in planar
                else "  # no velocity limit in the URDF: default, see above"
            )
            any_default_velocity = True
        if n in acc:
            a, note = acc[n], ""
        elif spec.default_max_acceleration is not None:
            a, note = spec.default_max_acceleration, "  # spec default_max_acceleration"
        else:
            a = v / DEFAULT_ACCELERATION_TIME
            note = "  # default, see above: replace with the real limit"
            any_default = True
        joints.append(
            {
                "name": n,
                "has_velocity_limits": "true",
                "max_velocity": yaml_float(v),
                "max_acceleration": yaml_float(a),
                "note": note,
                "velocity_note": v_note,
            }
        )
    return {
        "velocity_scaling": yaml_float(spec.velocity_scaling or DEFAULT_VELOCITY_SCALING),
        "acceleration_scaling": yaml_float(spec.acceleration_scaling or DEFAULT_ACCELERATION_SCALING),
        "joints": joints,
        "any_default": any_default,
        "any_default_velocity": any_default_velocity,
        "fallback_velocity": {k: yaml_float(v) for k, v in FALLBACK_VELOCITY.items()},
        "acceleration_time": yaml_float(DEFAULT_ACCELERATION_TIME),
    }


def _planar_variables(inp: PackageInputs) -> dict[str, str]:
    """``{variable: revolute|prismatic}`` of the planar virtual joints some group moves (a mobile
    base): ``J/x``, ``J/y``, ``J/theta``, as MoveIt names them. MoveIt's planar joint has no
    velocity bounds, so time parameterization (TOTG) refuses every plan of the group unless
    joint_limits.yaml gives them; they get the fallback velocity like a URDF joint without one."""
    planar = {v.name for v in inp.semantics.srdf.virtual_joints if v.type == "planar"}
    out: dict[str, str] = {}
    for g in inp.semantics.groups.values():
        for vj in g.virtual_joints:
            if vj in planar:
                out.update({f"{vj}/x": "prismatic", f"{vj}/y": "prismatic", f"{vj}/theta": "revolute"})
    return out


# ---------------------------------------------------------------------------------------------
# config/ompl_planning.yaml

#: ``moveit_configs_utils/default_configs/ompl_defaults.yaml`` parameters per planner, as
#: YAML text that PyYAML reads as numbers (10e-10 → 1.0e-09, 1e300 → 1.0e+300).
PLANNER_PARAMS: dict[str, tuple[tuple[str, str], ...]] = {
    "AnytimePathShortening": (
        ("shortcut", "1"),
        ("hybridize", "1"),
        ("max_hybrid_paths", "24"),
        ("num_planners", "4"),
        ("planners", '""'),
    ),
    "SBL": (("range", "0.0"),),
    "EST": (("range", "0.0"), ("goal_bias", "0.05")),
    "LBKPIECE": (("range", "0.0"), ("border_fraction", "0.9"), ("min_valid_path_fraction", "0.5")),
    "BKPIECE": (
        ("range", "0.0"),
        ("border_fraction", "0.9"),
        ("failed_expansion_score_factor", "0.5"),
        ("min_valid_path_fraction", "0.5"),
    ),
    "KPIECE": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("border_fraction", "0.9"),
        ("failed_expansion_score_factor", "0.5"),
        ("min_valid_path_fraction", "0.5"),
    ),
    "RRT": (("range", "0.0"), ("goal_bias", "0.05")),
    "RRTConnect": (("range", "0.0"),),
    "RRTstar": (("range", "0.0"), ("goal_bias", "0.05"), ("delay_collision_checking", "1")),
    "TRRT": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("max_states_failed", "10"),
        ("temp_change_factor", "2.0"),
        ("min_temperature", "1.0e-09"),
        ("init_temperature", "1.0e-05"),
        ("frountier_threshold", "0.0"),
        ("frountierNodeRatio", "0.1"),
        ("k_constant", "0.0"),
    ),
    "PRM": (("max_nearest_neighbors", "10"),),
    "PRMstar": (),
    "FMT": (
        ("num_samples", "1000"),
        ("radius_multiplier", "1.1"),
        ("nearest_k", "1"),
        ("cache_cc", "1"),
        ("heuristics", "0"),
        ("extended_fmt", "1"),
    ),
    "BFMT": (
        ("num_samples", "1000"),
        ("radius_multiplier", "1.0"),
        ("nearest_k", "1"),
        ("balanced", "0"),
        ("optimality", "1"),
        ("heuristics", "1"),
        ("cache_cc", "1"),
        ("extended_fmt", "1"),
    ),
    "PDST": (),
    "STRIDE": (
        ("range", "0.0"),
        ("goal_bias", "0.05"),
        ("use_projected_distance", "0"),
        ("degree", "16"),
        ("max_degree", "18"),
        ("min_degree", "12"),
        ("max_pts_per_leaf", "6"),
        ("estimated_dimension", "0.0"),
        ("min_valid_path_fraction", "0.2"),
    ),
    "BiTRRT": (
        ("range", "0.0"),
        ("temp_change_factor", "0.1"),
        ("init_temperature", "100"),
        ("frountier_threshold", "0.0"),
        ("frountier_node_ratio", "0.1"),
        ("cost_threshold", "1.0e+300"),
    ),
    "LBTRRT": (("range", "0.0"), ("goal_bias", "0.05"), ("epsilon", "0.4")),
    "BiEST": (("range", "0.0"),),
    "ProjEST": (("range", "0.0"), ("goal_bias", "0.05")),
    "LazyPRM": (("range", "0.0"),),
    "LazyPRMstar": (),
    "SPARS": (
        ("stretch_factor", "3.0"),
        ("sparse_delta_fraction", "0.25"),
        ("dense_delta_fraction", "0.001"),
        ("max_failures", "1000"),
    ),
    "SPARStwo": (
        ("stretch_factor", "3.0"),
        ("sparse_delta_fraction", "0.25"),
        ("dense_delta_fraction", "0.001"),
        ("max_failures", "5000"),
    ),
}
assert tuple(PLANNER_PARAMS) == OMPL_PLANNERS

HUMBLE_REQUEST_ADAPTERS = (
    "default_planner_request_adapters/AddTimeOptimalParameterization",
    "default_planner_request_adapters/ResolveConstraintFrames",
    "default_planner_request_adapters/FixWorkspaceBounds",
    "default_planner_request_adapters/FixStartStateBounds",
    "default_planner_request_adapters/FixStartStateCollision",
    "default_planner_request_adapters/FixStartStatePathConstraints",
)
JAZZY_REQUEST_ADAPTERS = (
    "default_planning_request_adapters/ResolveConstraintFrames",
    "default_planning_request_adapters/ValidateWorkspaceBounds",
    "default_planning_request_adapters/CheckStartStateBounds",
    "default_planning_request_adapters/CheckStartStateCollision",
)
JAZZY_RESPONSE_ADAPTERS = (
    "default_planning_response_adapters/AddTimeOptimalParameterization",
    "default_planning_response_adapters/ValidateSolution",
    "default_planning_response_adapters/DisplayMotionPath",
)


def ompl_context(inp: PackageInputs) -> dict[str, Any]:
    """Pipeline block for the distro, every planner config, and per-group settings."""
    spec = inp.spec
    planners = spec.planners or OMPL_PLANNERS
    pg = {p.group: p for p in spec.planner_groups}
    for g, p in pg.items():
        if g not in inp.semantics.groups:
            raise SpecError(
                f"planning.groups: unknown group '{g}'; valid: {', '.join(inp.semantics.groups)}",
                path=spec.path,
                line=p.line,
            )
    groups = []
    for name, info in inp.semantics.groups.items():
        if not info.variables:
            continue
        p = pg.get(name)
        default = (p.default_planner if p and p.default_planner else None) or spec.default_planner or DEFAULT_PLANNER
        listed = (p.planners if p and p.planners else None) or planners
        if default not in listed:
            listed = (default, *listed)
        # joints(a,b) is split on ',' and ')': only joints whose names survive that
        usable = [v for v in info.variables if not any(c in v for c in ",() ")] or list(info.variables)
        proj = p.projection_evaluator if p and p.projection_evaluator else f"joints({','.join(usable[:2])})"
        lvsf = (
            p.longest_valid_segment_fraction
            if p and p.longest_valid_segment_fraction
            else LONGEST_VALID_SEGMENT_FRACTION
        )
        groups.append(
            {
                "name": name,
                "default_planner": default,
                "planners": list(listed),
                "projection_evaluator": yaml_scalar(proj),
                "longest_valid_segment_fraction": yaml_float(lvsf),
            }
        )
    return {
        "distro": inp.ros_distro,
        "humble_request_adapters": HUMBLE_REQUEST_ADAPTERS,
        "request_adapters": JAZZY_REQUEST_ADAPTERS,
        "response_adapters": JAZZY_RESPONSE_ADAPTERS,
        "planner_configs": [(n, PLANNER_PARAMS[n]) for n in OMPL_PLANNERS],
        "groups": groups,
    }


# ---------------------------------------------------------------------------------------------
# config/moveit_cpp.yaml

#: Pipelines moveit_cpp.yaml lists: the package's OMPL, and Pilz (moveit_configs_utils' default
#: pilz_industrial_motion_planner_planning.yaml, with the package's pilz_cartesian_limits.yaml).
MOVEIT_CPP_PIPELINES = ("ompl", "pilz_industrial_motion_planner")
#: Planning time of the per-pipeline requests [s] (the moveit2 tutorial's order of magnitude).
MOVEIT_CPP_PLANNING_TIME = 1.0


def moveit_cpp_context(inp: PackageInputs) -> dict[str, Any]:
    """``moveit_py``'s parameters: scene monitor, pipelines, the default and per-pipeline requests."""
    spec = inp.spec
    planner = spec.default_planner or DEFAULT_PLANNER
    vel = yaml_float(spec.velocity_scaling or DEFAULT_VELOCITY_SCALING)
    acc = yaml_float(spec.acceleration_scaling or DEFAULT_ACCELERATION_SCALING)
    t = yaml_float(MOVEIT_CPP_PLANNING_TIME)

    def req(ns: str, pipeline: str, planner_id: str) -> dict[str, Any]:
        return {"namespace": ns, "pipeline": pipeline, "planner_id": planner_id, "time": t}

    return {
        "distro": inp.ros_distro,
        "robot": inp.robot_name,
        "pipelines": list(MOVEIT_CPP_PIPELINES),
        "planner_id": planner,
        "velocity_scaling": vel,
        "acceleration_scaling": acc,
        "planning_time": t,
        "requests": [
            req(f"ompl_{planner.lower()}", "ompl", planner),
            req("pilz_ptp", "pilz_industrial_motion_planner", "PTP"),
            req("pilz_lin", "pilz_industrial_motion_planner", "LIN"),
        ],
    }
