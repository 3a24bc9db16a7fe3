"""Planning groups: what MoveIt puts in a group, and inferring arms and grippers from the tree.

Group membership follows MoveIt's ``RobotModel::addJointModelGroup``: a chain contributes the
joints from its tip up to (not including) the parent joint of its base; a joint contributes
itself; a link contributes its parent joint; a subgroup contributes its joints. Joints are
listed in the model's depth-first tree order (children in document order), as MoveIt does.

Inference (:func:`infer_arms`), when no spec says otherwise:

* Walk down from the root while exactly one child subtree moves. At a branch point, a subtree
  is *arm-like* if it holds a serial run of at least :data:`MIN_ARM_JOINTS` active joints.
* If the chain so far already has :data:`MIN_ARM_JOINTS` active joints, or no child is
  arm-like, the arm ends here and everything below the branch is its gripper (fingers, mimic
  joints). With one arm-like child, the walk continues into it (a torso lift, then the arm;
  wheels and heads stay out). With several, each becomes an arm of its own (a dual-arm robot).
* The arm is the chain from the parent link of its first active joint to its tip: the link
  the gripper hangs from, or (no gripper) the end of the fixed frames after the last joint
  (``tool0``, ``flange``, ... when those frames branch).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from setup_assist.model import Joint, RobotModel

#: Active joints a serial run needs to count as an arm at a branch point.
MIN_ARM_JOINTS = 3
#: Preferred tip names when the fixed frames after an arm's last joint branch.
TIP_NAMES = ("tool0", "flange", "tcp", "tool_link", "ee_link", "end_effector", "eef")


# ---------------------------------------------------------------------------------------------
# tree helpers


def children_map(model: RobotModel) -> dict[str, list[Joint]]:
    """``{link: [child joints in document order]}``."""
    out: dict[str, list[Joint]] = {ln: [] for ln in model.link_names}
    for j in model.joints:
        out.setdefault(j.parent, []).append(j)
    return out


def tree_order(model: RobotModel) -> tuple[str, ...]:
    """Joint names in MoveIt's order: depth-first from the root, children in document order."""
    kids = children_map(model)
    out: list[str] = []
    stack = list(reversed(kids.get(model.root_link, [])))
    while stack:
        j = stack.pop()
        out.append(j.name)
        stack.extend(reversed(kids.get(j.child, [])))
    return tuple(out)


def link_order(model: RobotModel) -> tuple[str, ...]:
    """Link names depth-first from the root (root first)."""
    by_name = {j.name: j for j in model.joints}
    return (model.root_link, *(by_name[n].child for n in tree_order(model)))


def descendants(model: RobotModel, link: str) -> tuple[str, ...]:
    """Links below ``link`` (not including it), depth-first."""
    kids = children_map(model)
    out: list[str] = []
    stack = [j.child for j in reversed(kids.get(link, []))]
    while stack:
        c = stack.pop()
        out.append(c)
        stack.extend(j.child for j in reversed(kids.get(c, [])))
    return tuple(out)


def chain_links(model: RobotModel, base: str, tip: str) -> tuple[str, ...]:
    """Links from ``base`` to ``tip`` inclusive (ValueError if ``tip`` is not below ``base``)."""
    return (base, *(j.child for j in model.chain(base, tip)))


# ---------------------------------------------------------------------------------------------
# group membership


@dataclass(frozen=True, slots=True)
class GroupDef:
    """The parts of a group definition (SRDF ``<group>`` or a spec group)."""

    name: str
    chains: tuple[tuple[str, str], ...] = ()
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    subgroups: tuple[str, ...] = ()


class GroupResolutionError(ValueError):
    """A group names something that does not exist, or its subgroups form a cycle."""


def group_members(
    model: RobotModel, groups: Mapping[str, GroupDef], name: str, virtual: Mapping[str, str] | None = None
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(joints, links)`` of group ``name`` in MoveIt's tree order.

    ``virtual``: ``{SRDF virtual joint: its child link}``. A group may name a virtual joint
    (srdfdom accepts a group joint that is a URDF joint or a virtual joint; MoveIt's Setup
    Assistant offers them, a planar one makes a mobile-base group): it contributes its child
    link. The URDF joints only are returned (see :func:`group_virtual_joints`).

    Raises:
        GroupResolutionError: unknown link/joint/subgroup, a chain whose tip is not below its
            base, or a subgroup cycle.
    """
    order = tree_order(model)
    lorder = link_order(model)
    joints: set[str] = set()
    links: set[str] = set()
    _collect(model, groups, name, joints, links, (), virtual or {})
    return tuple(j for j in order if j in joints), tuple(ln for ln in lorder if ln in links)


def group_virtual_joints(groups: Mapping[str, GroupDef], name: str, virtual: Mapping[str, str]) -> tuple[str, ...]:
    """The virtual joints group ``name`` names, through its subgroups too (``virtual``'s order)."""
    found: set[str] = set()
    todo, seen = [name], set()
    while todo:
        n = todo.pop()
        if n in seen or n not in groups:
            continue
        seen.add(n)
        found.update(j for j in groups[n].joints if j in virtual)
        todo.extend(groups[n].subgroups)
    return tuple(v for v in virtual if v in found)


def _collect(
    model: RobotModel,
    groups: Mapping[str, GroupDef],
    name: str,
    joints: set,
    links: set,
    stack: tuple,
    virtual: Mapping[str, str],
) -> None:
    if name in stack:
        raise GroupResolutionError(f"group '{name}' contains itself through subgroups: {' -> '.join((*stack, name))}")
    if name not in groups:
        raise GroupResolutionError(f"unknown group '{name}'")
    g = groups[name]
    for base, tip in g.chains:
        for ln in (base, tip):
            if not model.has_link(ln):
                raise GroupResolutionError(f"group '{name}': chain link '{ln}' is not in the URDF")
        try:
            cj = model.chain(base, tip)
        except ValueError:
            raise GroupResolutionError(f"group '{name}': chain tip '{tip}' is not below base '{base}'") from None
        joints.update(j.name for j in cj)
        links.update(chain_links(model, base, tip))
    for jn in g.joints:
        if jn in virtual and not model.has_joint(jn):
            links.add(virtual[jn])
            continue
        if not model.has_joint(jn):
            raise GroupResolutionError(f"group '{name}': joint '{jn}' is not in the URDF")
        joints.add(jn)
        links.add(model.joint(jn).child)
    for ln in g.links:
        if not model.has_link(ln):
            raise GroupResolutionError(f"group '{name}': link '{ln}' is not in the URDF")
        links.add(ln)
        pj = model.parent_joint(ln)
        if pj is not None:
            joints.add(pj.name)
    for sg in g.subgroups:
        if sg not in groups:
            raise GroupResolutionError(f"group '{name}': unknown subgroup '{sg}'")
        _collect(model, groups, sg, joints, links, (*stack, name), virtual)


def variable_joints(
    model: RobotModel, joints: tuple[str, ...], passive: frozenset[str] = frozenset()
) -> tuple[str, ...]:
    """The joints among ``joints`` that a controller drives: single-DOF, not mimic, not passive."""
    return tuple(j for j in joints if model.joint(j).is_active and j not in passive)


def single_dof_joints(model: RobotModel, joints: tuple[str, ...]) -> tuple[str, ...]:
    """Single-variable joints among ``joints`` (incl. mimic and passive): joint_limits.yaml entries."""
    return tuple(j for j in joints if model.joint(j).is_single_dof)


# ---------------------------------------------------------------------------------------------
# inference


@dataclass(frozen=True, slots=True)
class InferredGripper:
    """Joints and links beyond an arm's tip."""

    links: tuple[str, ...]
    joints: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class InferredArm:
    """A serial chain ``base → tip`` of active joints, with the gripper beyond it if any."""

    base: str
    tip: str
    joints: tuple[str, ...]
    gripper: InferredGripper | None = None


@dataclass(frozen=True, slots=True)
class Inference:
    """Result of :func:`infer_arms`.

    Attributes:
        arms: The arms found, in tree order.
        names: Group names ``(arm, gripper)`` per arm (``arm``/``gripper`` for one arm,
            ``left_arm``/``left_gripper`` ... when the arms' links share a distinct prefix).
        combined: Name of the group holding every arm (several arms only).
        ungrouped: Active joints in no inferred group (wheels, a head, a torso below two arms).
    """

    arms: tuple[InferredArm, ...]
    names: tuple[tuple[str, str], ...]
    combined: str | None
    ungrouped: tuple[str, ...]


class _Tree:
    def __init__(self, model: RobotModel):
        self.model = model
        self.kids = children_map(model)
        self.moving: dict[str, bool] = {}
        self.run: dict[str, int] = {}
        for jn in reversed(tree_order(model)):  # children before parents
            j = model.joint(jn)
            below = self.kids.get(j.child, [])
            self.moving[jn] = j.is_single_dof or any(self.moving[c.name] for c in below)
            self.run[jn] = (1 if j.is_active else 0) + max((self.run[c.name] for c in below), default=0)

    def moving_kids(self, link: str) -> list[Joint]:
        return [j for j in self.kids.get(link, []) if self.moving[j.name]]


def infer_arms(model: RobotModel) -> Inference:
    """Find arms and grippers in ``model``'s tree (see the module docstring for the rules)."""
    t = _Tree(model)
    arms: list[InferredArm] = []
    _walk(t, model.root_link, [], arms)
    names = _names(model, arms)
    grouped = {j for a in arms for j in a.joints} | {j for a in arms if a.gripper for j in a.gripper.joints}
    ungrouped = tuple(j.name for j in model.active_joints if j.name not in grouped)
    combined = None
    if len(arms) > 1:
        combined = "both_arms" if len(arms) == 2 else "all_arms"
    return Inference(tuple(arms), names, combined, ungrouped)


def _walk(t: _Tree, link: str, trunk: list[Joint], out: list[InferredArm]) -> None:
    cur = link
    while True:
        kids = t.moving_kids(cur)
        if not kids:
            _finish(t, cur, trunk, None, out)
            return
        if len(kids) > 1:
            armlike = [j for j in kids if t.run[j.name] >= MIN_ARM_JOINTS]
            if len(trunk) >= MIN_ARM_JOINTS or not armlike:
                _finish(t, cur, trunk, cur, out)
                return
            if len(armlike) > 1:
                for j in armlike:
                    _walk_from(t, j, [], out)
                return
            kids = armlike
        j = kids[0]
        if j.is_active:
            trunk = [*trunk, j]
        cur = j.child


def _walk_from(t: _Tree, j: Joint, trunk: list[Joint], out: list[InferredArm]) -> None:
    if j.is_active:
        trunk = [*trunk, j]
    _walk(t, j.child, trunk, out)


def _finish(t: _Tree, cur: str, trunk: list[Joint], branch: str | None, out: list[InferredArm]) -> None:
    model = t.model
    if not trunk:
        if branch is not None:  # no arm, just moving parts (a bare gripper): one joint group
            below = set(descendants(model, branch))
            joints = tuple(
                jn for jn in tree_order(model) if model.joint(jn).child in below and model.joint(jn).is_single_dof
            )
            if any(model.joint(jn).is_active for jn in joints):
                out.append(InferredArm(branch, branch, (), InferredGripper((), joints)))
        return
    last = trunk[-1].child
    base = trunk[0].parent
    gripper = None
    if branch is None:
        tip = _fixed_tip(t, last)
    else:
        if branch == last:
            tip = last
            links: list[str] = []
            for j in t.moving_kids(branch):
                links += [j.child, *descendants(model, j.child)]
        else:
            tip = model.parent_joint(branch).parent  # type: ignore[union-attr]
            links = [branch, *descendants(model, branch)]
        lset = set(links)
        gj = tuple(jn for jn in tree_order(model) if model.joint(jn).child in lset and model.joint(jn).is_single_dof)
        if any(model.joint(jn).is_active for jn in gj):
            gripper = InferredGripper(tuple(ln for ln in link_order(model) if ln in lset), gj)
    out.append(InferredArm(base, tip, tuple(j.name for j in trunk), gripper))


def _fixed_tip(t: _Tree, link: str) -> str:
    """Follow a single path of fixed frames below ``link``; at a fork prefer a ``tool0``-like name."""
    cur = link
    while True:
        kids = t.kids.get(cur, [])
        if len(kids) == 1:
            cur = kids[0].child
            continue
        if len(kids) > 1:
            below = descendants(t.model, cur)
            for pref in TIP_NAMES:
                for ln in below:
                    if ln == pref or ln.endswith("_" + pref) or ln.endswith("/" + pref):
                        return ln
        return cur


def _names(model: RobotModel, arms: list[InferredArm]) -> tuple[tuple[str, str], ...]:
    if len(arms) <= 1:
        if arms and not arms[0].joints:  # a bare gripper
            return (("gripper", "gripper"),)
        return tuple(("arm", "gripper") for _ in arms)
    prefixes = []
    for a in arms:
        names = [model.joint(j).child for j in a.joints] + [a.tip]
        prefixes.append(_common_prefix(names))
    if all(prefixes) and len(set(prefixes)) == len(prefixes):
        return tuple((f"{p}_arm", f"{p}_gripper") for p in prefixes)
    return tuple((f"arm_{i + 1}", f"gripper_{i + 1}") for i in range(len(arms)))


def _common_prefix(names: list[str]) -> str:
    import os.path
    import re

    p = os.path.commonprefix(names)
    cut = max(p.rfind("_"), p.rfind("-"), p.rfind("/"))
    p = p[:cut] if cut > 0 else ""
    return re.sub(r"[^A-Za-z0-9_]", "_", p).strip("_")
