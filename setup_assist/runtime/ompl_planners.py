"""OMPL planners from ompl_planning.yaml configs, for the PyPI ``ompl`` 2.x bindings.

The 2.x bindings expose no ``ParamSet`` (``planner.params()`` raises), so MoveIt's
``planner->params().setParams(config)`` cannot be copied: every parameter MoveIt's configs use
is mapped here to the planner's typed setter. A parameter that is not in the table, or a
planner type this OMPL build lacks, is refused with a message listing what is available.

Type names follow MoveIt (``geometric::KPIECE`` is OMPL's ``KPIECE1``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from setup_assist.errors import PlanningError

#: Planner types MoveIt 2's ompl_interface registers (``registerDefaultPlanners``).
MOVEIT_PLANNER_TYPES = (
    "AnytimePathShortening",
    "BFMT",
    "BiEST",
    "BiTRRT",
    "BKPIECE",
    "EST",
    "FMT",
    "KPIECE",
    "LazyPRM",
    "LazyPRMstar",
    "LazyRRT",
    "LBKPIECE",
    "LBTRRT",
    "PDST",
    "PRM",
    "PRMstar",
    "ProjEST",
    "RRT",
    "RRTConnect",
    "RRTstar",
    "SBL",
    "SPARS",
    "SPARStwo",
    "STRIDE",
    "TRRT",
)

#: Keys of a planner config that MoveIt consumes itself (never planner parameters).
CONTEXT_KEYS = frozenset(
    {
        "type",
        "projection_evaluator",
        "longest_valid_segment_fraction",
        "maximum_waypoint_distance",
        "enforce_joint_model_state_space",
        "enforce_constrained_state_space",
        "optimization_objective",
        "termination_condition",
        "multi_query_planning_enabled",
        "load_planner_data",
        "store_planner_data",
        "planner_data_path",
        "simplify_solutions",
        "interpolate",
        "hybridize",
    }
)


def _to_bool(v: Any) -> bool:
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)) and v in (0, 1):
        return bool(v)
    if isinstance(v, str) and v.strip().lower() in ("true", "false", "0", "1"):
        return v.strip().lower() in ("true", "1")
    raise ValueError(f"expected a boolean (true/false/0/1), got {v!r}")


def _to_float(v: Any) -> float:
    if isinstance(v, bool):
        raise ValueError(f"expected a number, got {v!r}")
    return float(v)


def _to_int(v: Any) -> int:
    f = _to_float(v)
    if not f.is_integer():
        raise ValueError(f"expected an integer, got {v!r}")
    return int(f)


@dataclass(frozen=True)
class Param:
    """How one ompl_planning.yaml key reaches OMPL.

    Attributes:
        setter: Name of the planner's setter, or None for a parameter the bindings cannot set;
            such a key is accepted only with its OMPL default value ``fixed``.
        convert: Converts the YAML value (raises ValueError on a bad value).
        fixed: The OMPL default for setter-less parameters.
    """

    setter: str | None
    convert: Callable[[Any], Any]
    fixed: Any = None


_R = Param("setRange", _to_float)
_GB = Param("setGoalBias", _to_float)
_IS = Param("setIntermediateStates", _to_bool)
_KPIECE = {
    "range": _R,
    "border_fraction": Param("setBorderFraction", _to_float),
    "failed_expansion_score_factor": Param("setFailedExpansionCellScoreFactor", _to_float),
    "min_valid_path_fraction": Param("setMinValidPathFraction", _to_float),
}
_FMT = {
    "num_samples": Param("setNumSamples", _to_int),
    "radius_multiplier": Param("setRadiusMultiplier", _to_float),
    "nearest_k": Param("setNearestK", _to_bool),
    "cache_cc": Param("setCacheCC", _to_bool),
    "heuristics": Param("setHeuristics", _to_bool),
    "extended_fmt": Param("setExtendedFMT", _to_bool),
}

#: MoveIt type name → (OMPL class in ``ompl.geometric``, {yaml key: Param}).
PLANNERS: dict[str, tuple[str, dict[str, Param]]] = {
    "RRTConnect": ("RRTConnect", {"range": _R, "intermediate_states": _IS}),
    "RRT": ("RRT", {"range": _R, "goal_bias": _GB, "intermediate_states": _IS}),
    "RRTstar": (
        "RRTstar",
        {
            "range": _R,
            "goal_bias": _GB,
            "delay_collision_checking": Param("setDelayCC", _to_bool),
            "rewire_factor": Param("setRewireFactor", _to_float),
            "use_k_nearest": Param("setKNearest", _to_bool),
            "tree_pruning": Param("setTreePruning", _to_bool),
            "prune_threshold": Param("setPruneThreshold", _to_float),
            "informed_sampling": Param("setInformedSampling", _to_bool),
            "sample_rejection": Param("setSampleRejection", _to_bool),
            "new_state_rejection": Param("setNewStateRejection", _to_bool),
            "focus_search": Param("setFocusSearch", _to_bool),
            "number_sampling_attempts": Param("setNumSamplingAttempts", _to_int),
        },
    ),
    "KPIECE": ("KPIECE1", {**_KPIECE, "goal_bias": _GB}),
    "BKPIECE": ("BKPIECE1", dict(_KPIECE)),
    "LBKPIECE": ("LBKPIECE1", {k: v for k, v in _KPIECE.items() if k != "failed_expansion_score_factor"}),
    "PRM": ("PRM", {"max_nearest_neighbors": Param("setMaxNearestNeighbors", _to_int)}),
    "PRMstar": ("PRMstar", {}),
    "FMT": ("FMT", dict(_FMT)),
    "BFMT": (
        "BFMT",
        {
            **_FMT,
            # no setters bound in ompl 2.0.1; OMPL's defaults are balanced=0, optimality=1
            "balanced": Param(None, _to_bool, False),
            "optimality": Param(None, _to_bool, True),
        },
    ),
}


#: Planner types whose solve depends on the wall clock, not only on the seed: RRT* and PRM*
#: optimize until the planning time is used up; PRM grows its roadmap in timed slices while a
#: second thread looks for a solution. The other planners of :data:`PLANNERS` stop at their first
#: solution (FMT/BFMT after a fixed number of samples) and never read the clock on success.
CLOCK_BOUND_TYPES = frozenset({"RRTstar", "PRMstar", "PRM"})


def clock_note(ptype: str, planning_time: float) -> str | None:
    """The result note for a planner whose path depends on the machine's speed (None otherwise)."""
    if ptype not in CLOCK_BOUND_TYPES:
        return None
    how = "grows its roadmap in timed slices with a solution-checking thread" if ptype == "PRM" else f"optimizes for the whole planning time ({planning_time:g} s)"
    return f"geometric::{ptype} {how}: its path depends on the machine's speed and load, so the same seed may give another path (RRTConnect, RRT, KPIECE and FMT do not)"


def type_name(config_type: str) -> str:
    """``geometric::RRTConnect`` → ``RRTConnect`` (``control::`` types are kept whole)."""
    return config_type.split("::", 1)[1] if config_type.startswith("geometric::") else config_type


def available_types() -> tuple[str, ...]:
    """MoveIt planner types the bundled runtime can run with this OMPL build."""
    import ompl.geometric as og

    return tuple(t for t, (cls, _) in PLANNERS.items() if hasattr(og, cls))


def check_config(name: str, config: dict) -> list[str]:
    """Why the bundled runtime cannot run this planner config (empty list: it can).

    Args:
        name: Config name (for messages).
        config: ``{type: geometric::NAME, param: value, ...}`` from ompl_planning.yaml.
    """
    problems: list[str] = []
    t = type_name(str(config.get("type", "")))
    if t not in PLANNERS:
        avail = ", ".join(f"geometric::{x}" for x in available_types())
        if t in MOVEIT_PLANNER_TYPES:
            problems.append(f"planner '{name}': type geometric::{t} is not in this OMPL build (PyPI ompl); available: {avail}")
        else:
            problems.append(f"planner '{name}': unknown type '{config.get('type')}'; available: {avail}")
        return problems
    cls, table = PLANNERS[t]
    import ompl.geometric as og

    if not hasattr(og, cls):
        problems.append(f"planner '{name}': this OMPL build lacks {cls}; available: {', '.join(available_types())}")
        return problems
    for k, v in config.items():
        if k in CONTEXT_KEYS:
            continue
        if k not in table:
            known = ", ".join(sorted(table)) or "(none)"
            problems.append(f"planner '{name}' ({t}): unknown parameter '{k}'; {t} takes: {known}")
            continue
        p = table[k]
        try:
            val = p.convert(v)
        except (TypeError, ValueError) as e:
            problems.append(f"planner '{name}' ({t}): parameter '{k}': {e}")
            continue
        if p.setter is None and val != p.fixed:
            problems.append(
                f"planner '{name}' ({t}): parameter '{k}' cannot be set with the ompl {_ompl_version()} Python bindings "
                f"(only its default {p.fixed!r} is accepted)"
            )
    return problems


def _ompl_version() -> str:
    try:
        from importlib.metadata import version

        return version("ompl")
    except Exception:  # noqa: BLE001
        return "2.x"


def make_planner(si, name: str, config: dict):
    """Allocate and configure the OMPL planner for ``config`` on space information ``si``.

    Raises:
        PlanningError: unknown/missing type or a parameter that cannot be applied.
    """
    problems = check_config(name, config)
    if problems:
        raise PlanningError("; ".join(problems))
    import ompl.geometric as og

    t = type_name(str(config["type"]))
    cls, table = PLANNERS[t]
    planner = getattr(og, cls)(si)
    for k, v in config.items():
        if k in CONTEXT_KEYS or table[k].setter is None:
            continue
        getattr(planner, table[k].setter)(table[k].convert(v))
    try:
        planner.setName(name)
    except Exception:  # noqa: BLE001 - cosmetic
        pass
    return planner


def weak_call(obj, method: str):
    """A callable running ``obj.<method>(...)`` that does not keep ``obj`` alive (OMPL holds its
    callbacks in C++: a strong reference would make a cycle the garbage collector cannot see)."""
    import weakref

    ref = weakref.ref(obj)

    def call(*args):
        target = ref()
        return False if target is None else getattr(target, method)(*args)

    return call
