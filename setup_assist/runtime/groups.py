"""SRDF planning groups resolved against the URDF with MoveIt's JointModelGroup rules."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.errors import Diagnostic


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

    expanded = {mj.name: mj.variables for mj in getattr(model, "multi_dof", ())}
    for jn in g.joints:
        if jn in expanded and not model.has_joint(jn):  # a planar/floating joint: its single-DOF variables
            for vn in expanded[jn]:
                add_joint(vn)
            continue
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
