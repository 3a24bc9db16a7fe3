"""The planning model: a loaded package's robot, groups, named poses, ACM and limits.

Every reader here returns its result *and* the findings it made (``Diagnostic``s), so the
planner runtime and ``validate`` share one interpretation of the files. The runtime raises on
errors that affect the request at hand; ``validate`` reports them all.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from setup_assist.errors import ConfigPackageError, Diagnostic, PlanningError, SetupAssistError
from setup_assist.runtime.package import PackageLayout, PackageOptions, discover_package, require_files
from setup_assist.runtime.yamlsrc import YamlDoc

log = logging.getLogger(__name__)

#: MoveIt's default ``longest_valid_segment_fraction`` (ompl_interface).
DEFAULT_LVSF = 0.005
#: MoveGroupInterface's defaults when joint_limits.yaml has no scaling factors.
DEFAULT_SCALING = 0.1


@dataclass(frozen=True)
class GroupInfo:
    """A planning group resolved against the URDF (MoveIt's JointModelGroup rules).

    Attributes:
        name: Group name.
        joints: Every joint of the group (fixed and mimic included), tree order.
        links: Every link of the group.
        variables: Joints planned for: single-DOF, not mimic, not passive (tree order).
        indices: ``(n_vars,) int`` columns of ``variables`` in the full configuration
            (``RobotModel.active_joint_names`` order).
        base_link: First chain's base, else the parent link of the first joint.
        tip_link: Link whose pose IK solves for: the last chain's tip, else an end effector's
            ``parent_link`` on this group, else the deepest link of the group.
        line: SRDF line of the ``<group>``.
    """

    name: str
    joints: tuple[str, ...]
    links: tuple[str, ...]
    variables: tuple[str, ...]
    indices: np.ndarray
    base_link: str | None
    tip_link: str | None
    line: int | None = None


@dataclass(frozen=True)
class KinematicsSettings:
    """A group's entry of kinematics.yaml."""

    solver: str
    timeout: float = 0.005
    attempts: int = 1
    search_resolution: float = 0.005


@dataclass(frozen=True)
class Limits:
    """Joint limits as MoveIt's time parameterization sees them.

    Attributes:
        joint_names: Active joints (full configuration order).
        position: ``(n_dof, 2)`` bounds [rad]/[m] (URDF, overridden by ``has_position_limits``).
        velocity: ``(n_dof,)`` max |velocity| [rad/s]/[m/s] before scaling.
        acceleration: ``(n_dof,)`` max |acceleration| [rad/s²]/[m/s²] before scaling; NaN where
            joint_limits.yaml gives none (time parameterization then refuses).
        velocity_scaling: ``default_velocity_scaling_factor``.
        acceleration_scaling: ``default_acceleration_scaling_factor``.
    """

    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    velocity_scaling: float = DEFAULT_SCALING
    acceleration_scaling: float = DEFAULT_SCALING


@dataclass(frozen=True)
class GroupPlannerSettings:
    """A group's entry of ompl_planning.yaml."""

    default_planner_config: str | None = None
    planner_configs: tuple[str, ...] = ()
    projection_evaluator: str | None = None
    longest_valid_segment_fraction: float = DEFAULT_LVSF
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class PlanningModel:
    """Everything the planner runtime needs, read from one package.

    Attributes:
        layout: Where each file came from.
        model: The robot (URDF/xacro, meshes loaded).
        srdf: The parsed SRDF.
        groups: ``{name: GroupInfo}`` of groups that resolved.
        allowed: Sorted link pairs whose collisions the ACM allows.
        enabled_pairs: Sorted pairs of links with collision geometry that must be checked.
        limits: Bounds, velocity and acceleration limits, scaling factors.
        kinematics: ``{group: KinematicsSettings}``.
        planner_configs: ``{config name: {type: ..., params...}}``.
        group_planners: ``{group: GroupPlannerSettings}``.
        diagnostics: Every finding made while reading.
        initial: Start values of joints a request does not set, and where they came from.
    """

    layout: PackageLayout
    model: object
    srdf: object
    groups: dict[str, GroupInfo]
    allowed: frozenset[tuple[str, str]]
    enabled_pairs: tuple[tuple[str, str], ...]
    limits: Limits
    kinematics: dict[str, KinematicsSettings]
    planner_configs: dict[str, dict]
    group_planners: dict[str, GroupPlannerSettings]
    diagnostics: tuple[Diagnostic, ...] = ()
    initial: object = None
    _kin: object = field(default=None, repr=False, compare=False)

    def start_state(self) -> np.ndarray:
        """Where joints a request does not set are: :attr:`initial` (an
        :class:`~setup_assist.runtime.package.InitialState`) over MoveIt's default state."""
        q = self.model.default_configuration()
        values = getattr(self.initial, "values", None) or {}
        names = self.model.active_joint_names
        for j, v in values.items():
            if j in names:
                q[names.index(j)] = v
        return self.wrap_continuous(q)

    @property
    def kin(self):
        """Batch forward kinematics of :attr:`model` (built once)."""
        if self._kin is None:
            from setup_assist.model import Kinematics

            object.__setattr__(self, "_kin", Kinematics.from_model(self.model))
        return self._kin

    def group(self, name: str) -> GroupInfo:
        """The group ``name``; :class:`PlanningError` listing the groups if absent."""
        if name not in self.groups:
            known = ", ".join(sorted(self.groups)) or "(none)"
            raise PlanningError(f"unknown planning group '{name}'; groups: {known}", path=self.layout.srdf_path)
        return self.groups[name]

    def named_state(self, group: str, name: str, base: np.ndarray | None = None) -> np.ndarray:
        """Full configuration for the SRDF ``group_state`` ``name``.

        A state of ``group`` itself is preferred; a state of another group whose values cover
        every variable of ``group`` (e.g. a state of ``arm_and_hand`` used for ``arm``) is also
        accepted. Joints the state does not name keep their ``base`` values (default:
        :meth:`start_state`, the package's initial positions).
        """
        g = self.group(group)
        cands = [s for s in self.srdf.group_states if s.name == name]
        chosen = next((s for s in cands if s.group == group), None)
        if chosen is None:
            chosen = next((s for s in cands if set(g.variables) <= set(s.as_dict())), None)
        if chosen is None:
            names = sorted({s.name for s in self.srdf.group_states if s.group == group})
            raise PlanningError(
                f"no named pose '{name}' for group '{group}'; poses of the group: {', '.join(names) or '(none)'}",
                path=self.layout.srdf_path,
            )
        q = self.start_state() if base is None else np.array(base, dtype=float)
        names = self.model.active_joint_names
        for j, v in chosen.as_dict().items():
            if j in names:
                q[names.index(j)] = v
        return self.wrap_continuous(q)

    def wrap_continuous(self, q: np.ndarray) -> np.ndarray:
        """``q`` with continuous joints wrapped into [-pi, pi] (MoveIt normalizes them; same pose)."""
        q = np.array(q, dtype=float)
        for i, j in enumerate(self.model.active_joints):
            if j.type == "continuous":
                q[i] = (q[i] + np.pi) % (2 * np.pi) - np.pi
        return q

    def poses_of(self, group: str) -> tuple[str, ...]:
        """Names of the SRDF group states defined for ``group``, in file order, unique."""
        return tuple(dict.fromkeys(s.name for s in self.srdf.group_states if s.group == group))


# ---------------------------------------------------------------------------------------------
# groups


def resolve_group(model, srdf, name: str, _stack: tuple[str, ...] = ()) -> tuple[GroupInfo | None, list[Diagnostic]]:
    """Resolve SRDF group ``name`` to joints and links with MoveIt's rules.

    ``<joint>`` adds the joint and its child link; ``<link>`` adds the link and its parent
    joint; ``<chain base tip>`` adds the parent joints of the links from ``tip`` up to (not
    including) ``base``; ``<group>`` adds a subgroup. Problems become diagnostics and the
    group is returned as None when it cannot be built.
    """
    path = srdf.path
    diags: list[Diagnostic] = []
    try:
        g = srdf.group(name)
    except KeyError:
        return None, [Diagnostic("error", "srdf-unknown-group", f"group '{name}' is not defined in the SRDF", path)]
    if name in _stack:
        return None, [
            Diagnostic(
                "error",
                "srdf-group-cycle",
                f"group '{name}' contains itself through subgroups {' -> '.join((*_stack, name))}",
                path,
                g.line,
            )
        ]
    joints: list[str] = []
    links: list[str] = []
    base = tip = None

    def add_joint(jn: str) -> None:
        if jn not in joints:
            joints.append(jn)
        ch = model.joint(jn).child
        if ch not in links:
            links.append(ch)

    for jn in g.joints:
        if not model.has_joint(jn):
            vj = {v.name for v in srdf.virtual_joints}
            if jn in vj:
                continue  # the virtual joint is a (fixed) frame here
            diags.append(
                Diagnostic(
                    "error",
                    "srdf-unknown-joint",
                    f"group '{name}' names joint '{jn}', which the URDF does not have",
                    path,
                    g.line,
                )
            )
            continue
        add_joint(jn)
    for ln in g.links:
        if not model.has_link(ln):
            diags.append(
                Diagnostic(
                    "error",
                    "srdf-unknown-link",
                    f"group '{name}' names link '{ln}', which the URDF does not have",
                    path,
                    g.line,
                )
            )
            continue
        if ln not in links:
            links.append(ln)
        pj = model.parent_joint(ln)
        if pj is not None and pj.name not in joints:
            joints.append(pj.name)
    for b, t in g.chains:
        bad = [x for x in (b, t) if not model.has_link(x)]
        if bad:
            for x in bad:
                diags.append(
                    Diagnostic(
                        "error",
                        "srdf-unknown-link",
                        f"group '{name}' chain names link '{x}', which the URDF does not have",
                        path,
                        g.line,
                    )
                )
            continue
        try:
            chain = model.chain(b, t)
        except ValueError:
            diags.append(
                Diagnostic(
                    "error",
                    "group-chain-broken",
                    f"group '{name}': chain {b} -> {t} is not connected (tip '{t}' is not below base '{b}' in the URDF tree)",
                    path,
                    g.line,
                )
            )
            continue
        if base is None:
            base = b
        tip = t
        if b not in links:
            links.append(b)
        for j in chain:
            add_joint(j.name)
    for sub in g.subgroups:
        info, d = resolve_group(model, srdf, sub, (*_stack, name))
        diags += d
        if info is None:
            continue
        for jn in info.joints:
            if jn not in joints:
                joints.append(jn)
        for ln in info.links:
            if ln not in links:
                links.append(ln)
        tip = tip or info.tip_link
        base = base or info.base_link
    if any(d.severity == "error" for d in diags) and not joints:
        return None, diags
    order = {j.name: i for i, j in enumerate(model.joints)}
    joints.sort(key=lambda j: order.get(j, 0))
    passive = {p.name for p in srdf.passive_joints}
    active = model.active_joint_names
    multi = [j for j in joints if model.joint(j).type in ("floating", "planar")]
    if multi:
        diags.append(
            Diagnostic(
                "warning",
                "group-multi-dof",
                f"group '{name}' contains multi-DOF joint(s) {', '.join(multi)}; the bundled runtime plans only single-DOF joints",
                path,
                g.line,
            )
        )
    variables = tuple(j for j in joints if j in active and j not in passive)
    if not variables:
        diags.append(
            Diagnostic(
                "warning", "group-no-variables", f"group '{name}' has no active joints to plan for", path, g.line
            )
        )
    if base is None and joints:
        base = model.joint(joints[0]).parent
    if tip is None:
        ee = next(
            (e.parent_link for e in srdf.end_effectors if e.parent_group == name and model.has_link(e.parent_link)),
            None,
        )
        if ee is None and variables:
            ee = _deepest(model, links)
        tip = ee
    return (
        GroupInfo(
            name=name,
            joints=tuple(joints),
            links=tuple(links),
            variables=variables,
            indices=np.array([active.index(v) for v in variables], dtype=np.int64),
            base_link=base,
            tip_link=tip,
            line=g.line,
        ),
        diags,
    )


def _deepest(model, links: list[str]) -> str | None:
    best, depth = None, -1
    for ln in links:
        d = len(model.ancestors(ln))
        if d > depth:
            best, depth = ln, d
    return best


# ---------------------------------------------------------------------------------------------
# ACM


def compute_acm(model, srdf) -> tuple[frozenset[tuple[str, str]], tuple[tuple[str, str], ...], list[Diagnostic]]:
    """MoveIt's ACM from the SRDF: allowed pairs, pairs to check, and findings.

    Order as in ``AllowedCollisionMatrix(const srdf::Model&)``: ``disable_default_collisions``
    sets a link's default entry, ``enable_collisions`` re-enables pairs, and
    ``disable_collisions`` wins last.
    """
    path = srdf.path
    diags: list[Diagnostic] = []
    specific: dict[tuple[str, str], bool] = {}
    seen: dict[tuple[str, str], int | None] = {}
    for e in srdf.enabled:
        specific[e.key] = False
    for d in srdf.disabled:
        if d.key in seen:
            diags.append(
                Diagnostic(
                    "warning",
                    "acm-duplicate",
                    f"disable_collisions {d.key[0]} / {d.key[1]} appears twice (first at line {seen[d.key]})",
                    path,
                    d.line,
                )
            )
        seen.setdefault(d.key, d.line)
        if d.link1 == d.link2:
            diags.append(
                Diagnostic(
                    "warning", "acm-self-pair", f"disable_collisions pairs link '{d.link1}' with itself", path, d.line
                )
            )
        specific[d.key] = True
    for e in srdf.enabled:
        if e.key in seen:
            diags.append(
                Diagnostic(
                    "warning",
                    "acm-contradiction",
                    f"{e.key[0]} / {e.key[1]} is both in enable_collisions (line {e.line}) and disable_collisions "
                    f"(line {seen[e.key]}); MoveIt applies disable_collisions last, so the pair is NOT checked",
                    path,
                    e.line,
                )
            )
    default_allowed = set(srdf.disable_default_links)
    links = model.collision_links
    allowed: set[tuple[str, str]] = set()
    enabled: list[tuple[str, str]] = []
    for i, a in enumerate(links):
        for b in links[i + 1 :]:
            key = (a, b) if a <= b else (b, a)
            allow = specific.get(key)
            if allow is None:
                allow = a in default_allowed or b in default_allowed
            if allow:
                allowed.add(key)
            else:
                enabled.append(key)
    for key, allow in specific.items():
        if allow:
            allowed.add(key)
    return frozenset(allowed), tuple(sorted(enabled)), diags


# ---------------------------------------------------------------------------------------------
# YAML readers


def _num(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def _boolish(v) -> bool | None:
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)) and v in (0, 1):
        return bool(v)
    if isinstance(v, str) and v.strip().lower() in ("true", "false", "1", "0"):
        return v.strip().lower() in ("true", "1")
    return None


def read_limits(model, doc: YamlDoc | None, planned: set[str] | None = None) -> tuple[Limits, list[Diagnostic]]:
    """Limits from joint_limits.yaml over the URDF (MoveIt's ``robot_description_planning``).

    ``planned``: the joints of the SRDF's groups. Missing entries and accelerations are only
    reported for them (MSA writes only group joints; a joint in no group is never planned).
    None: every active joint.

    Findings: bad types (``joint-limits-schema``), unknown joints (``joint-limits-unknown-joint``),
    non-positive limits (``velocity-limit-nonpositive``, ``acceleration-limit-nonpositive``),
    missing accelerations (``acceleration-limits-missing``), bad scaling factors
    (``scaling-factor-range``) and position overrides wider than the URDF (``joint-limits-position-wider``).
    """
    diags: list[Diagnostic] = []
    names = model.active_joint_names
    pos = model.bounds.copy()
    vel = np.array([j.limit.velocity if j.limit is not None else math.inf for j in model.active_joints], dtype=float)
    acc = np.full(len(names), np.nan)
    vs = as_ = DEFAULT_SCALING
    if doc is None:
        return Limits(names, pos, vel, acc, vs, as_), diags
    p = doc.path
    data = doc.data
    if not isinstance(data, dict):
        diags.append(
            Diagnostic(
                "error", "joint-limits-schema", "joint_limits.yaml must be a mapping with a 'joint_limits' key", p, 1
            )
        )
        return Limits(names, pos, vel, acc, vs, as_), diags
    for key in ("default_velocity_scaling_factor", "default_acceleration_scaling_factor"):
        if key in data:
            v = _num(data[key])
            if v is None or not (0.0 < v <= 1.0):
                diags.append(
                    Diagnostic(
                        "error",
                        "scaling-factor-range",
                        f"{key} must be a number in (0, 1], got {data[key]!r}",
                        p,
                        doc.line(key),
                    )
                )
                continue
            if key.startswith("default_velocity"):
                vs = v
            else:
                as_ = v
    jl = data.get("joint_limits")
    if jl is None:
        diags.append(
            Diagnostic("error", "joint-limits-schema", "joint_limits.yaml has no 'joint_limits' mapping", p, 1)
        )
        jl = {}
    if not isinstance(jl, dict):
        diags.append(
            Diagnostic(
                "error",
                "joint-limits-schema",
                "'joint_limits' must be a mapping of joint name -> limits",
                p,
                doc.line("joint_limits"),
            )
        )
        jl = {}
    mimic = {j.name for j in model.mimic_joints}
    for jn, ent in jl.items():
        ln = doc.line("joint_limits", jn)
        if not model.has_joint(jn):
            diags.append(
                Diagnostic(
                    "error",
                    "joint-limits-unknown-joint",
                    f"joint_limits.yaml names joint '{jn}', which the URDF does not have",
                    p,
                    ln,
                )
            )
            continue
        if not isinstance(ent, dict):
            diags.append(Diagnostic("error", "joint-limits-schema", f"limits of '{jn}' must be a mapping", p, ln))
            continue
        for k, v in ent.items():
            kl = doc.line("joint_limits", jn, k)
            if k.startswith("has_") and _boolish(v) is None:
                diags.append(
                    Diagnostic("error", "joint-limits-schema", f"{jn}.{k} must be true/false, got {v!r}", p, kl)
                )
            elif (k.startswith("max_") or k.startswith("min_")) and _num(v) is None:
                diags.append(Diagnostic("error", "joint-limits-schema", f"{jn}.{k} must be a number, got {v!r}", p, kl))
            elif k not in _LIMIT_KEYS:
                diags.append(
                    Diagnostic(
                        "warning",
                        "joint-limits-unknown-key",
                        f"{jn}: unknown key '{k}' (known: {', '.join(sorted(_LIMIT_KEYS))})",
                        p,
                        kl,
                    )
                )
        if jn not in names:
            continue  # fixed or mimic joints: MoveIt reads them, we have no variable for them
        i = names.index(jn)
        for flag, key, code, out, why in (
            (
                "has_velocity_limits",
                "max_velocity",
                "velocity-limit-nonpositive",
                vel,
                "time parameterization divides by it",
            ),
            (
                "has_acceleration_limits",
                "max_acceleration",
                "acceleration-limit-nonpositive",
                acc,
                "has_acceleration_limits is true",
            ),
        ):
            if not _boolish(ent.get(flag)):
                continue
            x = _num(ent.get(key))
            if x is None:
                continue
            if x <= 0:
                diags.append(
                    Diagnostic(
                        "error",
                        code,
                        f"{jn}: {key} is {x:g}; it must be > 0 ({why})",
                        p,
                        doc.line("joint_limits", jn, key),
                    )
                )
            else:
                out[i] = x
        if _boolish(ent.get("has_position_limits")):
            lo, hi = _num(ent.get("min_position")), _num(ent.get("max_position"))
            if lo is not None and hi is not None:
                if lo > hi:
                    diags.append(
                        Diagnostic(
                            "error", "joint-limits-schema", f"{jn}: min_position {lo:g} > max_position {hi:g}", p, ln
                        )
                    )
                else:
                    if lo < pos[i, 0] - 1e-9 or hi > pos[i, 1] + 1e-9:
                        diags.append(
                            Diagnostic(
                                "warning",
                                "joint-limits-position-wider",
                                f"{jn}: position limits [{lo:g}, {hi:g}] are wider than the URDF's [{pos[i, 0]:g}, {pos[i, 1]:g}]",
                                p,
                                ln,
                            )
                        )
                    pos[i] = (lo, hi)
    relevant = [n for n in names if planned is None or n in planned]
    missing_acc = [n for n in relevant if not np.isfinite(acc[names.index(n)])]
    if missing_acc:
        diags.append(
            Diagnostic(
                "warning",
                "acceleration-limits-missing",
                f"no acceleration limit for {', '.join(missing_acc)} (has_acceleration_limits false or absent): time "
                "parameterization (TOTG) fails or falls back to a default; set has_acceleration_limits: true and max_acceleration",
                p,
                doc.line("joint_limits"),
            )
        )
    not_listed = [n for n in relevant if n not in jl and n not in mimic]
    if not_listed and isinstance(jl, dict):
        diags.append(
            Diagnostic(
                "warning",
                "joint-limits-joint-missing",
                f"joint_limits.yaml has no entry for {', '.join(not_listed)}",
                p,
                doc.line("joint_limits"),
            )
        )
    return Limits(names, pos, vel, acc, vs, as_), diags


_LIMIT_KEYS = {
    "has_position_limits",
    "min_position",
    "max_position",
    "has_velocity_limits",
    "max_velocity",
    "has_acceleration_limits",
    "max_acceleration",
    "has_deceleration_limits",
    "max_deceleration",
    "has_jerk_limits",
    "max_jerk",
    "has_effort_limits",
    "max_effort",
    "angle_wraparound",
    "has_soft_limits",
    "k_position",
    "k_velocity",
    "soft_lower_limit",
    "soft_upper_limit",
}


def read_kinematics(doc: YamlDoc | None) -> tuple[dict[str, KinematicsSettings], list[Diagnostic]]:
    """Per-group solver settings from kinematics.yaml (types checked)."""
    out: dict[str, KinematicsSettings] = {}
    diags: list[Diagnostic] = []
    if doc is None or doc.data is None:
        return out, diags
    p = doc.path
    data = doc.data
    if isinstance(data, dict) and "/**" in data:  # ROS 2 parameter-file style
        data = (data.get("/**") or {}).get("ros__parameters", {}).get("robot_description_kinematics", data)
    if not isinstance(data, dict):
        diags.append(
            Diagnostic("error", "kinematics-schema", "kinematics.yaml must map group name -> solver settings", p, 1)
        )
        return out, diags
    for g, ent in data.items():
        ln = doc.line(g)
        if not isinstance(ent, dict):
            diags.append(Diagnostic("error", "kinematics-schema", f"entry of group '{g}' must be a mapping", p, ln))
            continue
        solver = ent.get("kinematics_solver")
        if not isinstance(solver, str) or not solver:
            diags.append(
                Diagnostic(
                    "error", "kinematics-schema", f"group '{g}': 'kinematics_solver' (a plugin name) is required", p, ln
                )
            )
            continue
        vals = {}
        for key, kind in (
            ("kinematics_solver_timeout", float),
            ("kinematics_solver_search_resolution", float),
            ("kinematics_solver_attempts", int),
        ):
            if key in ent:
                v = ent[key]
                ok = (isinstance(v, (int, float)) and not isinstance(v, bool)) and (
                    kind is float or float(v).is_integer()
                )
                if not ok or v <= 0:
                    diags.append(
                        Diagnostic(
                            "error",
                            "kinematics-schema",
                            f"group '{g}': {key} must be a positive number, got {v!r}",
                            p,
                            doc.line(g, key),
                        )
                    )
                    continue
                vals[key] = kind(v)
        out[g] = KinematicsSettings(
            solver=solver,
            timeout=vals.get("kinematics_solver_timeout", 0.005),
            attempts=vals.get("kinematics_solver_attempts", 1),
            search_resolution=vals.get("kinematics_solver_search_resolution", 0.005),
        )
    return out, diags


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


# ---------------------------------------------------------------------------------------------
# loading


def load_planning_model(
    pkg_dir: str | Path, options: PackageOptions | None = None, *, load_meshes: bool = True
) -> PlanningModel:
    """Load a MoveIt config package for planning.

    Raises:
        ConfigPackageError: a file MoveIt requires is missing or does not parse.
        ModelLoadError: the URDF cannot be loaded (bad xacro, missing package, mesh...).
        SrdfError: the SRDF cannot be parsed.
    """
    layout = discover_package(pkg_dir, options)
    require_files(layout)
    return build_planning_model(layout, load_meshes=load_meshes)


def load_robot_for_layout(layout: PackageLayout, *, load_meshes: bool = True):
    """Load the URDF the layout points at, with its xacro args and package paths."""
    from setup_assist.model import LoadOptions, load_robot

    if layout.urdf_path is None:
        raise ConfigPackageError("the package has no robot description MoveIt can find", path=layout.root)
    return load_robot(
        layout.urdf_path,
        LoadOptions(xacro_args=dict(layout.xacro_args), package_paths=layout.package_paths, load_meshes=load_meshes),
    )


def build_planning_model(layout: PackageLayout, *, model=None, srdf=None, load_meshes: bool = True) -> PlanningModel:
    """Build the :class:`PlanningModel` from a discovered layout (model/srdf may be given)."""
    from setup_assist.runtime.package import initial_state, load_layout_srdf

    if model is None:
        model = load_robot_for_layout(layout, load_meshes=load_meshes)
    if srdf is None:
        srdf = load_layout_srdf(layout)  # xacro-expanded, lenient as srdfdom
    diags: list[Diagnostic] = list(layout.diagnostics)
    groups: dict[str, GroupInfo] = {}
    for g in srdf.groups:
        if g.name in groups:
            continue
        info, d = resolve_group(model, srdf, g.name)
        diags += d
        if info is not None:
            groups[g.name] = info
    allowed, enabled, d = compute_acm(model, srdf)
    diags += d
    planned = {j for info in groups.values() for j in info.joints}
    limits, d = read_limits(model, layout.yaml.get("joint_limits"), planned)
    diags += d
    kin, d = read_kinematics(layout.yaml.get("kinematics"))
    diags += d
    configs, gp, d = read_ompl(layout.yaml.get("ompl_planning"), tuple(groups))
    diags += d
    return PlanningModel(
        layout=layout,
        model=model,
        srdf=srdf,
        groups=groups,
        allowed=allowed,
        enabled_pairs=enabled,
        limits=limits,
        kinematics=kin,
        planner_configs=configs,
        group_planners=gp,
        diagnostics=tuple(diags),
        initial=initial_state(layout, model),
    )


__all__ = [
    "DEFAULT_LVSF",
    "GroupInfo",
    "GroupPlannerSettings",
    "KinematicsSettings",
    "Limits",
    "OMPL_DEFAULTS",
    "PlanningModel",
    "SetupAssistError",
    "build_planning_model",
    "compute_acm",
    "load_planning_model",
    "load_robot_for_layout",
    "read_kinematics",
    "read_limits",
    "read_ompl",
    "resolve_group",
]
