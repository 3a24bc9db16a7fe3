"""The planning model: a loaded package's robot, groups, named poses, ACM and limits.

Every reader here returns its result *and* the findings it made (``Diagnostic``s), so the
planner runtime and ``validate`` share one interpretation of the files. The runtime raises on
errors that affect the request at hand; ``validate`` reports them all.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from setup_assist.errors import ConfigPackageError, Diagnostic, PlanningError, SetupAssistError
from setup_assist.runtime.acm import compute_acm
from setup_assist.runtime.groups import GroupInfo, resolve_group
from setup_assist.runtime.kinematics_config import KinematicsSettings, read_kinematics
from setup_assist.runtime.limits import DEFAULT_SCALING, Limits, read_limits
from setup_assist.runtime.ompl_config import (
    DEFAULT_LVSF,
    GROUP_KEYS,
    OMPL_DEFAULTS,
    PIPELINE_KEYS,
    GroupPlannerSettings,
    read_ompl,
)
from setup_assist.runtime.package import PackageLayout, PackageOptions, discover_package, require_files

log = logging.getLogger(__name__)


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
            chosen = next((s for s in cands if set(g.variables) <= set(s.as_dict()) | _multi_vars(self.model, s)), None)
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
        raw = dict(chosen.values)
        for mj in getattr(self.model, "multi_dof", ()):  # planar "x y theta", floating "x y z qx qy qz qw"
            if raw.get(mj.name):
                from setup_assist.model.multidof import variables_from_values

                try:
                    vals = variables_from_values(mj, raw[mj.name])
                except ValueError as e:
                    raise PlanningError(f"group_state '{name}': {e}", path=self.layout.srdf_path, line=chosen.line) from None
                q[[names.index(v) for v in mj.variables]] = vals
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


def _multi_vars(model, state) -> set[str]:
    """Variables of the planar/floating joints a group_state sets (it names the joint, not them)."""
    named = {j for j, _ in state.values}
    return {v for mj in getattr(model, "multi_dof", ()) if mj.name in named for v in mj.variables}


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
    from setup_assist.runtime.multidof import bound_translations, expand_for_groups

    model = expand_for_groups(model, srdf)  # planar/floating joints a group moves (else the same model)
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
    limits = bound_translations(model, limits)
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
    "DEFAULT_SCALING",
    "GROUP_KEYS",
    "PIPELINE_KEYS",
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


def state_from(pm: PlanningModel, group: str, spec: str | dict | None, base: np.ndarray) -> np.ndarray:
    """Full configuration for a named pose, a ``{joint: value}`` dict, or None (``base``).

    Raises:
        PlanningError: an unknown pose or joint (the message lists the group's).
    """
    if spec is None:
        return base.copy()
    if isinstance(spec, str):
        return pm.named_state(group, spec, base)
    q = base.copy()
    names = pm.model.active_joint_names
    for j, v in spec.items():
        if j not in names:
            raise PlanningError(
                f"unknown joint '{j}'; joints of group '{group}': {', '.join(pm.group(group).variables)}"
            )
        q[names.index(j)] = v
    return pm.wrap_continuous(q)


def with_values(pm: PlanningModel, q: np.ndarray, values: dict) -> np.ndarray:
    """``q`` with the joints of ``values`` set (no wrapping, no checks: names come from the package)."""
    out = np.array(q, dtype=float)
    names = pm.model.active_joint_names
    for j, v in values.items():
        out[names.index(j)] = v
    return out
