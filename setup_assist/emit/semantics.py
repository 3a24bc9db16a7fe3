"""The semantic model (everything in the SRDF but the ACM), from inference, the spec and an old SRDF.

:func:`build_semantics` is pure: the robot model, the spec and (when regenerating) the SRDF
already in the package plus the manifest's record of what we generated last time go in; a
frozen :class:`Semantics` comes out. Rules, in order:

1. Inferred groups, end effectors, virtual joint and ``home`` poses (unless ``infer: false``);
   a ``home`` pose takes the start state's values (MoveIt's default state unless that collides).
2. The spec's elements replace inferred ones of the same name and add new ones.
3. Elements of the old SRDF that we did not generate (hand-added groups, poses, ...) are
   kept after ours; elements we generated and the user changed since are kept as the user
   left them unless ``force``. A hand-added element wins over a generated one of the same name.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, replace

from setup_assist.emit.groups import (
    GroupDef,
    GroupResolutionError,
    group_members,
    group_virtual_joints,
    infer_arms,
    single_dof_joints,
    variable_joints,
)
from setup_assist.emit.spec import Spec, unknown_name_message
from setup_assist.errors import Diagnostic, SpecError
from setup_assist.model import RobotModel
from setup_assist.srdf import EndEffector, Group, GroupState, PassiveJoint, Srdf, VirtualJoint

log = logging.getLogger(__name__)

KDL = "kdl_kinematics_plugin/KDLKinematicsPlugin"


@dataclass(frozen=True)
class GroupInfo:
    """A resolved group.

    Attributes:
        joints: Every joint MoveIt puts in the group (tree order, incl. fixed ones).
        links: Every link of the group.
        variables: Joints a controller drives (single-DOF, not mimic, not passive).
        single_dof: Single-variable joints (incl. mimic, passive): joint_limits.yaml entries.
        is_chain: Defined by exactly one chain (a kinematics solver can serve it). False for
            a group moving a planar/floating virtual joint: KDL refuses joints of several DOF.
        is_end_effector: The group of some end effector (a gripper).
        virtual_joints: The SRDF virtual joints the group names (a mobile base: planar or
            floating); not in ``joints``, which are the URDF's.
    """

    name: str
    joints: tuple[str, ...]
    links: tuple[str, ...]
    variables: tuple[str, ...]
    single_dof: tuple[str, ...]
    is_chain: bool
    is_end_effector: bool
    virtual_joints: tuple[str, ...] = ()


@dataclass(frozen=True)
class Semantics:
    """Groups, poses, end effectors, virtual and passive joints; no ACM yet.

    Attributes:
        srdf: The SRDF content without ``disable_collisions``.
        groups: ``{name: GroupInfo}`` in SRDF order.
        generated: ``{kind: {name: fingerprint}}`` of the elements we generated (for the
            manifest, to tell hand-added from generated elements next time).
        kept: Human-readable notes of what was kept from the old SRDF.
        checked_poses: ``(group, pose)`` of the poses to check (generated and spec ones).
        diagnostics: Findings (ungrouped joints, skipped virtual joint, ...).
    """

    srdf: Srdf
    groups: dict[str, GroupInfo]
    generated: dict[str, dict[str, str]]
    kept: tuple[str, ...]
    checked_poses: tuple[tuple[str, str], ...]
    diagnostics: tuple[Diagnostic, ...]

    def arm_groups(self) -> tuple[str, ...]:
        """Groups a trajectory controller / kinematics solver would serve: chains, not grippers."""
        return tuple(n for n, g in self.groups.items() if g.is_chain and not g.is_end_effector)


def fingerprint(el: object) -> str:
    """Short stable hash of an SRDF element's content (ignores its line number)."""
    from setup_assist.fileio import sha256_bytes

    return sha256_bytes(repr(replace(el, line=None)).encode("utf-8"))[:16]  # type: ignore[type-var]


def _state_key(s: GroupState) -> str:
    return f"{s.group}/{s.name}"


_KINDS = ("groups", "group_states", "end_effectors", "virtual_joints", "passive_joints")


def _key(kind: str, el: object) -> str:
    return _state_key(el) if kind == "group_states" else el.name  # type: ignore[attr-defined]


def build_semantics(
    model: RobotModel,
    spec: Spec,
    *,
    existing: Srdf | None = None,
    previous: Mapping[str, Mapping[str, str]] | None = None,
    force: bool = False,
    start: Mapping[str, float] | None = None,
) -> Semantics:
    """Build the semantic model (see the module docstring).

    Args:
        model: The robot.
        spec: The spec (an empty one without ``--spec``).
        existing: The SRDF already in the package, when regenerating.
        previous: The manifest's ``srdf_generated`` record of the last run (None: every
            element of ``existing`` counts as hand-added).
        force: Replace generated elements the user changed.
        start: ``{active joint: value}``: the package's start state, the values of inferred
            ``home`` poses and of the joints a spec pose leaves out
            (:func:`~setup_assist.emit.poses.place_start_state`); None: MoveIt's default state.

    Raises:
        SpecError: a spec name that does not exist (the message lists the valid ones), a
            pose outside the joint limits, an invalid group or end effector.
    """
    diags: list[Diagnostic] = []
    groups: dict[str, Group] = {}
    ees: dict[str, EndEffector] = {}
    home_groups: list[str] = []

    # 1. inference
    if spec.infer:
        inf = infer_arms(model)
        for arm, (aname, gname) in zip(inf.arms, inf.names, strict=True):
            if arm.joints:
                groups[aname] = Group(aname, chains=((arm.base, arm.tip),))
                home_groups.append(aname)
            if arm.gripper is not None:
                links = arm.gripper.links
                groups[gname] = Group(gname, links=links) if links else Group(gname, joints=arm.gripper.joints)
                if arm.joints:
                    ees[gname] = EndEffector(gname, arm.tip, gname, aname)
                else:
                    home_groups.append(gname)
        if inf.combined:
            arm_names = [a for (a, _), arm in zip(inf.names, inf.arms, strict=True) if arm.joints]
            groups[inf.combined] = Group(inf.combined, subgroups=tuple(arm_names))
            home_groups.append(inf.combined)
        if inf.ungrouped:
            diags.append(
                Diagnostic(
                    "info",
                    "joints-not-grouped",
                    f"active joints in no inferred group: {', '.join(inf.ungrouped)}; add a group in a spec file to plan for them",
                )
            )
        if not inf.arms and not spec.groups:
            diags.append(
                Diagnostic("warning", "no-groups", "no movable chain found: the package has no planning groups")
            )

    # virtual joints
    vjs: list[VirtualJoint] = []
    if spec.virtual_joints is not None:
        for v in spec.virtual_joints:
            if not model.has_link(v.child_link):
                raise spec.error(
                    f"virtual_joints.{v.name}: {unknown_name_message('link', v.child_link, model.link_names)}", v.line
                )
            if model.has_link(v.parent_frame):
                raise spec.error(
                    f"virtual_joints.{v.name}: parent_frame '{v.parent_frame}' is a link of the robot; it must be an external frame (e.g. world)",
                    v.line,
                )
            if v.child_link != model.root_link:
                raise spec.error(
                    f"virtual_joints.{v.name}: child_link must be the URDF root link '{model.root_link}', got '{v.child_link}'",
                    v.line,
                )
            vjs.append(VirtualJoint(v.name, v.type, v.parent_frame, v.child_link))
    elif spec.infer:
        if model.has_link("world"):
            diags.append(
                Diagnostic(
                    "info",
                    "no-virtual-joint",
                    "the URDF has a 'world' link already: no virtual joint written (planning frame 'world')",
                )
            )
        else:
            vjs.append(VirtualJoint("virtual_joint", "fixed", "world", model.root_link))

    # 2. spec groups
    for gs in spec.groups:
        groups[gs.name] = Group(
            gs.name, chains=(gs.chain,) if gs.chain else (), joints=gs.joints, links=gs.links, subgroups=gs.subgroups
        )
    _check_groups(model, spec, groups, _virtual_map(vjs))

    # end effectors (inferred ones whose groups a spec removed are dropped; spec ones are checked)
    ees = {n: e for n, e in ees.items() if e.group in groups and e.parent_group in groups}
    for es in spec.end_effectors:
        ees[es.name] = EndEffector(es.name, es.parent_link, es.group, es.parent_group)

    # 3. merge with the old SRDF
    kept: list[str] = []
    old_keys: set[tuple[str, str]] = set()  # (kind, key) of elements taken from the old SRDF
    generated: dict[str, dict[str, str]] = {
        "groups": {n: fingerprint(g) for n, g in groups.items()},
        "end_effectors": {n: fingerprint(e) for n, e in ees.items()},
        "virtual_joints": {v.name: fingerprint(v) for v in vjs},
    }
    prev = {k: dict(previous.get(k, {})) for k in _KINDS} if previous is not None else {}
    hand_passive: list[str] = []
    if existing is not None:
        groups = _merge("groups", "group", existing.groups, groups, prev, force, kept, old_keys)
        ees = _merge("end_effectors", "end effector", existing.end_effectors, ees, prev, force, kept, old_keys)
        vjs = list(
            _merge(
                "virtual_joints",
                "virtual joint",
                existing.virtual_joints,
                {v.name: v for v in vjs},
                prev,
                force,
                kept,
                old_keys,
            ).values()
        )
        recorded = set(prev.get("passive_joints", {}))
        hand_passive = [p.name for p in existing.passive_joints if p.name not in recorded]
        groups = _drop_broken_groups(model, groups, old_keys, diags, _virtual_map(vjs))

    infos = _resolve(model, groups, ees, vjs)
    ees = _check_end_effectors(model, spec, ees, infos, old_keys, diags)
    infos = _resolve(model, groups, ees, vjs)

    vtypes = {v.name: v.type for v in vjs}
    for n, g in infos.items():
        moving = [v for v in g.virtual_joints if vtypes.get(v) in ("planar", "floating")]
        if moving:
            diags.append(
                Diagnostic(
                    "warning",
                    "virtual-joint-in-group",
                    f"group '{n}' moves the {' and '.join(f'{vtypes[v]} virtual joint {v!r}' for v in moving)}: MoveIt "
                    "plans it (no kinematics solver is written: KDL refuses multi-DOF joints), but no generated "
                    "controller can execute it (ros2_control has no such joint); a base controller that takes "
                    "multi_dof_joint_trajectory must"
                    + (
                        "; joint_limits.yaml gets default velocity/acceleration limits for x, y, theta: put the base's"
                        if any(vtypes[v] == "planar" for v in moving)
                        else ""
                    )
                    + (
                        "; give joint_limits.yaml limits for a floating joint's variables yourself (TOTG needs them)"
                        if any(vtypes[v] == "floating" for v in moving)
                        else ""
                    ),
                )
            )

    # passive joints
    if spec.passive_joints is not None:
        for pj in spec.passive_joints:
            if not model.has_joint(pj):
                raise spec.error(f"passive_joints: {unknown_name_message('joint', pj, [j.name for j in model.joints])}")
            if not model.joint(pj).is_single_dof:
                raise spec.error(
                    f"passive_joints: '{pj}' is a {model.joint(pj).type} joint; only moving joints can be passive"
                )
        pj_names = list(spec.passive_joints)
    else:
        pj_names = _inferred_passive(model, infos)
    generated["passive_joints"] = {p: p for p in pj_names}
    for p in hand_passive:
        if p not in pj_names and model.has_joint(p):
            pj_names.append(p)
            kept.append(f"hand-added passive joint '{p}'")
    passive = frozenset(pj_names)
    infos = {n: _with_passive(model, g, passive) for n, g in infos.items()}

    # named poses
    defaults = model.configuration_dict(model.default_configuration())
    spec_poses = {(p.group, p.name): p for p in spec.named_poses}
    checked: list[tuple[str, str]] = []
    for p in spec.named_poses:
        if p.group not in infos:
            raise spec.error(f"named_poses.{p.name}: {unknown_name_message('group', p.group, infos)}", p.line)
    order: list[tuple[str, str]] = [(g, "home") for g in home_groups if g in infos and (g, "home") not in spec_poses]
    order += list(spec_poses)
    new_states: list[GroupState] = []
    if start is not None:
        defaults.update({j: float(v) for j, v in start.items() if j in defaults})
    for g, name in order:
        info = infos[g]
        values = {j: defaults[j] for j in info.variables}
        if (g, name) in spec_poses:
            p = spec_poses[(g, name)]
            for j, v in p.joints:
                _check_pose_joint(model, spec, p.name, info, j, v, p.line)
                values[j] = v
        new_states.append(GroupState(name, g, tuple((j, (float(values[j]),)) for j in info.variables)))
        checked.append((g, name))
    generated["group_states"] = {_state_key(s): fingerprint(s) for s in new_states}
    states = {_state_key(s): s for s in new_states}
    if existing is not None:
        states = _merge("group_states", "pose", existing.group_states, states, prev, force, kept, old_keys)
        for k in [k for k, s in states.items() if ("group_states", k) in old_keys]:
            s = states[k]
            bad = s.group not in infos or any(not model.has_joint(j) for j, _ in s.values)
            if bad:
                del states[k]
                diags.append(
                    Diagnostic(
                        "warning",
                        "stale-pose",
                        f"dropped pose '{k}' of the old SRDF: its group or joints no longer exist",
                    )
                )

    srdf = Srdf(
        robot_name=model.name,
        groups=tuple(groups.values()),
        group_states=tuple(states.values()),
        end_effectors=tuple(ees.values()),
        virtual_joints=tuple(vjs),
        passive_joints=tuple(PassiveJoint(p) for p in pj_names),
    )
    if existing is not None:
        srdf = replace(srdf, enabled=existing.enabled, disable_default_links=existing.disable_default_links)
    return Semantics(srdf, infos, generated, tuple(kept), tuple(checked), tuple(diags))


# ---------------------------------------------------------------------------------------------
# checks


def _virtual_map(vjs) -> dict[str, str]:
    """``{virtual joint: child link}``: the names a group may list besides the URDF's joints."""
    return {v.name: v.child_link for v in vjs}


def _check_groups(model: RobotModel, spec: Spec, groups: Mapping[str, Group], virtual: Mapping[str, str]) -> None:
    defs = {n: GroupDef(n, g.chains, g.joints, g.links, g.subgroups) for n, g in groups.items()}
    lines = {g.name: g.line for g in spec.groups}
    for gs in spec.groups:
        for kind, names, valid in (
            ("joint", gs.joints, [j.name for j in model.joints] + [v for v in virtual if not model.has_joint(v)]),
            ("link", gs.links, model.link_names),
            ("link", gs.chain or (), model.link_names),
        ):
            for n in names:
                if n not in valid:
                    raise spec.error(f"groups.{gs.name}: {unknown_name_message(kind, n, valid)}", gs.line)
        for sg in gs.subgroups:
            if sg not in groups:
                raise spec.error(f"groups.{gs.name}: {unknown_name_message('subgroup', sg, groups)}", gs.line)
    for n in groups:
        try:
            group_members(model, defs, n, virtual)
        except GroupResolutionError as e:
            raise SpecError(str(e), path=spec.path, line=lines.get(n)) from None


def _resolve(
    model: RobotModel, groups: Mapping[str, Group], ees: Mapping[str, EndEffector], vjs=()
) -> dict[str, GroupInfo]:
    defs = {n: GroupDef(n, g.chains, g.joints, g.links, g.subgroups) for n, g in groups.items()}
    virtual = _virtual_map(vjs)
    multi = {v.name for v in vjs if v.type in ("planar", "floating")}
    eef_groups = {e.group for e in ees.values()}
    out = {}
    for n in groups:
        joints, links = group_members(model, defs, n, virtual)  # checked before
        vnames = group_virtual_joints(defs, n, virtual)
        is_chain = _is_serial(model, joints) and not (set(vnames) & multi)
        out[n] = GroupInfo(
            n,
            joints,
            links,
            variable_joints(model, joints),
            single_dof_joints(model, joints),
            is_chain,
            n in eef_groups,
            vnames,
        )
    return out


def _is_serial(model: RobotModel, joints: tuple[str, ...]) -> bool:
    """Whether ``joints`` form one unbranched path (what MoveIt's ``JointModelGroup::isChain`` means)."""
    if not joints:
        return False
    js = [model.joint(j) for j in joints]
    children = {j.child for j in js}
    roots = [j for j in js if j.parent not in children]
    parents = [j.parent for j in js]
    return len(roots) == 1 and len(set(parents)) == len(parents)


def _with_passive(model: RobotModel, g: GroupInfo, passive: frozenset[str]) -> GroupInfo:
    return replace(g, variables=variable_joints(model, g.joints, passive))


def _check_end_effectors(
    model: RobotModel,
    spec: Spec,
    ees: Mapping[str, EndEffector],
    infos: Mapping[str, GroupInfo],
    old_keys: set,
    diags: list[Diagnostic],
) -> dict[str, EndEffector]:
    """Raise for a bad spec/generated end effector; drop a bad one from the old SRDF (warning)."""
    lines = {e.name: e.line for e in spec.end_effectors}
    out = {}
    for e in ees.values():
        problem = _end_effector_problem(model, e, infos)
        if problem is None:
            out[e.name] = e
        elif e.name in lines and ("end_effectors", e.name) not in old_keys:
            raise spec.error(f"end_effectors.{e.name}: {problem}", lines.get(e.name))
        else:  # inferred, or kept from the old SRDF, and broken by other kept content
            diags.append(Diagnostic("warning", "dropped-end-effector", f"dropped end effector '{e.name}': {problem}"))
    return out


def _end_effector_problem(model: RobotModel, e: EndEffector, infos: Mapping[str, GroupInfo]) -> str | None:
    if e.group not in infos:
        return unknown_name_message("group", e.group, infos)
    if not model.has_link(e.parent_link):
        return unknown_name_message("link", e.parent_link, model.link_names)
    if e.parent_link in infos[e.group].links:
        return (
            f"parent_link '{e.parent_link}' is part of the end effector's own group '{e.group}'; "
            "use the link the end effector is attached to"
        )
    if e.parent_group is not None:
        if e.parent_group not in infos:
            return unknown_name_message("group", e.parent_group, infos)
        if e.parent_link not in infos[e.parent_group].links:
            return (
                f"parent_link '{e.parent_link}' is not in parent_group '{e.parent_group}' "
                f"(its links: {', '.join(infos[e.parent_group].links)})"
            )
    return None


def _check_pose_joint(
    model: RobotModel, spec: Spec, pose: str, info: GroupInfo, joint: str, value: float, line: int | None
) -> None:
    if joint not in info.variables:
        if model.has_joint(joint) and model.joint(joint).mimic is not None:
            raise spec.error(
                f"named_poses.{pose}: joint '{joint}' mimics '{model.joint(joint).mimic.joint}'; set '{model.joint(joint).mimic.joint}' instead",  # type: ignore[union-attr]
                line,
            )
        raise spec.error(
            f"named_poses.{pose}: joint '{joint}' is not in group '{info.name}' (or not a variable of it); "
            f"valid: {', '.join(info.variables) or '(none)'}",
            line,
        )
    j = model.joint(joint)
    if j.type == "continuous":
        return
    lo, hi = j.limit.bounds if j.limit else (float("-inf"), float("inf"))
    if not lo - 1e-9 <= value <= hi + 1e-9:
        raise spec.error(
            f"named_poses.{pose}: {joint} = {value:g} is outside the joint limits [{lo:g}, {hi:g}]",
            line,
        )


def _inferred_passive(model: RobotModel, infos: Mapping[str, GroupInfo]) -> list[str]:
    """Mimic joints in a group that lacks their master: MoveIt cannot move them there."""
    out = []
    for j in model.mimic_joints:
        for g in infos.values():
            if j.name in g.joints and j.mimic is not None and j.mimic.joint not in g.joints:
                out.append(j.name)
                break
    return out


# ---------------------------------------------------------------------------------------------
# merging with an existing SRDF


def _merge(kind: str, label: str, old_items, new: dict, prev, force: bool, kept: list[str], old_keys: set) -> dict:
    """Generated elements ``new`` plus the old SRDF's hand-added and user-changed ones."""
    out = dict(new)
    recorded = prev.get(kind, {})
    for el in old_items:
        k = _key(kind, el)
        el = replace(el, line=None)
        if k in recorded:
            if fingerprint(el) != recorded[k] and not force:
                out[k] = el
                old_keys.add((kind, k))
                kept.append(f"user-changed {label} '{k}' (kept as edited; --force regenerates it)")
            continue
        if k in new and fingerprint(el) == fingerprint(new[k]):
            continue
        out[k] = el
        old_keys.add((kind, k))
        kept.append(f"hand-added {label} '{k}'")
    return out


def _drop_broken_groups(
    model: RobotModel, groups: dict, old_keys: set, diags: list[Diagnostic], virtual: Mapping[str, str]
) -> dict:
    """Remove old-SRDF groups that no longer resolve against the URDF (with a warning)."""
    groups = dict(groups)
    while True:
        defs = {n: GroupDef(n, g.chains, g.joints, g.links, g.subgroups) for n, g in groups.items()}
        broken = None
        for n in groups:
            try:
                group_members(model, defs, n, virtual)
            except GroupResolutionError as e:
                broken = (n, str(e))
                break
        if broken is None:
            return groups
        n, why = broken
        if ("groups", n) not in old_keys:
            raise SpecError(f"{why} (a group kept from the old SRDF broke it)")
        del groups[n]
        diags.append(Diagnostic("warning", "stale-group", f"dropped group '{n}' of the old SRDF: {why}"))
