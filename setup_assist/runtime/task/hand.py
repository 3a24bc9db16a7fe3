"""The hand of a pick-and-place task, read from the SRDF and the URDF's geometry.

MoveIt Task Constructor's demo is configured by hand: the arm group, the end effector, the hand
group, its ``open``/``close`` poses, the IK frame (``hand_frame``) and the grasp frame transform.
Here they come from the package, each with the reason it was chosen (overridable):

* **end effector**: the SRDF ``end_effector`` whose ``parent_group`` is the arm group (else one whose
  ``parent_link`` is a link of the arm group); its ``group`` is the hand group and its
  ``parent_link`` the IK frame and the link the object is attached to (MTC attaches to the hand
  frame). The hand must hang below ``parent_link`` through fixed joints only: otherwise the grasp
  frame would move with the arm's joints relative to it (:class:`TaskFailure` ``task-eef-parent-link``).
* **open / close poses**: the hand group's ``group_state`` named ``open`` (``opened``, ``release``,
  a name containing ``open``), and ``close`` (``closed``, ``grasp``, a name containing ``close``).
  A hand with two poses neither of which is so named is refused rather than guessed.
* **approach axis**: the principal axis of the parent link's frame closest to the direction from the
  hand's palm (the hand links that do not move with the hand's joints; the parent link's origin if
  they have no geometry) to the fingers (the links that move), at the open pose.
* **closing axis**: the direction between the two fingers, made normal to the approach axis.
* **grasp point**: on the fingers' centre line; its depth along the approach axis is chosen per
  object so the object's far face is 5 mm beyond the finger tips (the tips stay off the table under
  it) and its near face at least 5 mm from the palm (a tall object is held by its near part).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.runtime.robot import with_values
from setup_assist.runtime.task.failures import TaskFailure

OPEN_NAMES = ("open", "opened", "hand_open", "gripper_open", "release")
CLOSE_NAMES = ("close", "closed", "hand_close", "gripper_close", "grasp", "grip")
#: How far the object's far face reaches beyond the finger tips [m].
TIP_MARGIN = 0.005
#: Clearance between the object's near face and where the fingers start (the palm) [m].
PALM_CLEARANCE = 0.005


@dataclass(frozen=True)
class Hand:
    """What the task knows about the hand.

    Attributes:
        arm: The planning group that moves the hand.
        eef: End effector name (SRDF); ``hand_group`` its group; ``ik_link`` its ``parent_link``.
        open_pose, close_pose: Names of the hand group's states; ``*_reason``: why they were chosen.
        open_q, close_q: ``{joint: value}`` of those states.
        approach: ``(3,)`` unit approach axis in the IK link's frame; ``closing``: ``(3,)`` unit.
        center: ``(3,)`` the fingers' centre line point at the palm end, in the IK link's frame.
        finger_span: ``(a0, a1)``: the fingers' extent along ``approach`` [m] (from ``center``).
        open_gap, closed_gap: Free width between the fingers at the open / close pose [m].
        finger_links, hand_links: Links that move with the hand joints; links of the hand group
            with collision geometry.
        notes: How each choice was made (shown by ``task``).
    """

    arm: str
    eef: str
    hand_group: str
    ik_link: str
    open_pose: str
    open_reason: str
    close_pose: str
    close_reason: str
    open_q: dict
    close_q: dict
    approach: np.ndarray
    closing: np.ndarray
    center: np.ndarray
    finger_span: tuple[float, float]
    open_gap: float
    closed_gap: float
    finger_links: tuple[str, ...]
    hand_links: tuple[str, ...]
    notes: tuple[str, ...] = ()
    eef_line: int | None = None
    grasp_point: np.ndarray | None = None

    def grasp_frame(self, half_depth: float) -> np.ndarray:
        """``(4, 4)``: the grasp frame (z = approach, y = closing) in the IK link, placed where the
        object's centre goes for an object whose half extent along the approach axis is ``half_depth``:
        its far face :data:`TIP_MARGIN` beyond the finger tips (the tips stay off what it stands on),
        its near face at least :data:`PALM_CLEARANCE` from where the fingers start (a tall object is
        held by its near part)."""
        a0, a1 = self.finger_span
        depth = max(a0 + PALM_CLEARANCE, a1 + TIP_MARGIN - 2 * half_depth) + half_depth
        T = np.eye(4)
        z = self.approach
        y = self.closing
        T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
        T[:3, 3] = self.center + depth * z if self.grasp_point is None else self.grasp_point
        return T

    def to_dict(self) -> dict:
        """JSON of the choices."""
        r = lambda v: [round(float(x), 6) for x in v]  # noqa: E731
        return {
            "arm_group": self.arm,
            "end_effector": self.eef,
            "hand_group": self.hand_group,
            "ik_link": self.ik_link,
            "open_pose": self.open_pose,
            "open_pose_reason": self.open_reason,
            "close_pose": self.close_pose,
            "close_pose_reason": self.close_reason,
            "approach_axis": r(self.approach),
            "closing_axis": r(self.closing),
            "finger_span_m": r(self.finger_span),
            "open_gap_m": round(self.open_gap, 6),
            "closed_gap_m": round(self.closed_gap, 6),
            "finger_links": list(self.finger_links),
            "hand_links": list(self.hand_links),
            "grasp_point_m": None if self.grasp_point is None else r(self.grasp_point),
            "notes": list(self.notes),
        }


def link_points(model, link: str) -> np.ndarray:
    """Points on a link's collision geometry in the link frame (box corners, cylinder rims, sphere
    poles, mesh vertices); ``(0, 3)`` for a link without geometry."""
    pts = []
    for el in model.link(link).collisions:
        if el.kind == "box":
            h = np.asarray(el.size, dtype=float) / 2
            P = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        elif el.kind in ("cylinder", "capsule"):
            r, ln = float(el.size[0]), float(el.size[1])
            t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            ring = np.column_stack([r * np.cos(t), r * np.sin(t)])
            P = np.vstack([np.column_stack([ring, np.full(16, z)]) for z in (-ln / 2, ln / 2)])
        elif el.kind == "sphere":
            r = float(el.size[0])
            P = np.vstack([np.eye(3) * r, -np.eye(3) * r])
        elif el.mesh is not None:
            P = np.asarray(el.mesh.vertices, dtype=float)
            if len(P) > 4000:
                P = P[:: int(np.ceil(len(P) / 4000))]
        else:
            continue
        M = np.asarray(el.origin, dtype=float)
        pts.append(P @ M[:3, :3].T + M[:3, 3])
    return np.vstack(pts) if pts else np.zeros((0, 3))


def pick_pose(names: list[str], wanted: tuple[str, ...], word: str, override: str | None, group: str, code: str, stage: str, pm, line):
    """The hand state to use as ``word`` (open / close), and why."""
    srdf = pm.layout.srdf_path
    if override is not None:
        if override not in names:
            raise TaskFailure(
                code,
                stage,
                f"--{word}-pose {override!r} is not a state of hand group '{group}' (states: {', '.join(names) or 'none'})",
                path=srdf,
                line=line,
            )
        return override, f"given with --{word}-pose"
    for w in wanted:
        for n in names:
            if n.lower() == w:
                return n, f"the hand group's state named '{n}'"
    for n in names:
        if word in n.lower():
            return n, f"the hand group's only state whose name contains '{word}'"
    raise TaskFailure(
        code,
        stage,
        f"hand group '{group}' has no {word} pose: MTC's '{'open' if word == 'open' else 'close'} hand' stage needs a group_state "
        f"of the hand named {wanted[0]!r} (or {', '.join(repr(w) for w in wanted[1:3])}); states of the group: {', '.join(names) or 'none'}",
        path=srdf,
        line=line,
        hint=f"add <group_state name=\"{wanted[0]}\" group=\"{group}\"> to the SRDF (or give --{word}-pose)",
    )


def resolve_hand(
    pm,
    arm: str | None = None,
    eef: str | None = None,
    *,
    open_pose: str | None = None,
    close_pose: str | None = None,
    ik_link: str | None = None,
    approach_axis: np.ndarray | None = None,
    grasp_link: str | None = None,
) -> Hand:
    """The :class:`Hand` of the package (see the module docstring for the rules).

    Raises:
        TaskFailure: no end effector, a parent link the hand does not hang from rigidly, no open or
            close pose.
    """
    srdf, model = pm.srdf, pm.model
    spath = pm.layout.srdf_path
    ees = list(srdf.end_effectors)
    notes: list[str] = []
    chosen = None
    if eef is not None:
        chosen = next((e for e in ees if e.name == eef), None)
        if chosen is None:
            raise TaskFailure("task-eef-missing", "generate grasp pose", f"no end effector '{eef}' in the SRDF (end effectors: {', '.join(e.name for e in ees) or 'none'})", path=spath)
    else:
        cands = [e for e in ees if arm is None or e.parent_group == arm]
        if not cands and arm is not None and arm in pm.groups:
            cands = [e for e in ees if e.parent_link in pm.groups[arm].links]
        if not cands:
            raise TaskFailure(
                "task-eef-missing",
                "generate grasp pose",
                f"the SRDF has no end_effector {'for group ' + repr(arm) if arm else 'with a parent_group'}: MTC's task needs the hand "
                f"group and the link it hangs from (end effectors: {', '.join(f'{e.name} (parent_group {e.parent_group})' for e in ees) or 'none'})",
                path=spath,
                hint="add <end_effector name=... parent_link=... group=HAND parent_group=ARM/> to the SRDF (or give --eef)",
            )
        chosen = cands[0]
        notes.append(f"end effector '{chosen.name}': the SRDF's end_effector " + (f"with parent_group '{arm}'" if arm else f"with parent_group '{chosen.parent_group}'"))
    arm = arm or chosen.parent_group
    if arm is None or arm not in pm.groups:
        raise TaskFailure("task-eef-missing", "generate grasp pose", f"end effector '{chosen.name}' names no usable arm group (parent_group {chosen.parent_group!r}); give --group", path=spath, line=chosen.line)
    if chosen.group not in pm.groups:
        raise TaskFailure("task-eef-missing", "generate grasp pose", f"end effector '{chosen.name}' names hand group '{chosen.group}', which does not resolve", path=spath, line=chosen.line)
    hg = pm.groups[chosen.group]
    link = ik_link or chosen.parent_link
    if not model.has_link(link):
        raise TaskFailure("task-eef-parent-link", "generate grasp pose", f"end effector '{chosen.name}': parent_link '{link}' is not a link of the URDF", path=spath, line=chosen.line)
    _check_rigid(pm, chosen, link, hg, arm, spath)
    names = list(pm.poses_of(hg.name))
    op, o_why = pick_pose(names, OPEN_NAMES, "open", open_pose, hg.name, "task-hand-open-pose", "open hand", pm, hg.line)
    cp, c_why = pick_pose([n for n in names if n != op], CLOSE_NAMES, "close", close_pose, hg.name, "task-hand-close-pose", "close hand", pm, hg.line)
    open_q = _state_values(pm, hg.name, op)
    close_q = _state_values(pm, hg.name, cp)
    geo = _hand_geometry(pm, hg, link, open_q, close_q, approach_axis, notes)
    grasp_point = None
    if grasp_link is not None:
        if not model.has_link(grasp_link) or link not in model.ancestors(grasp_link):
            raise TaskFailure("task-file", "generate grasp pose", f"--grasp-link '{grasp_link}' is not a link below the IK link '{link}'")
        T = pm.kin.forward(pm.start_state()[None])[0]
        grasp_point = (np.linalg.inv(T[model.link_index(link)]) @ T[model.link_index(grasp_link)])[:3, 3]
        notes.append(f"grasp point: the origin of {grasp_link} (given with --grasp-link): the object's centre goes there")
    return Hand(
        arm=arm,
        eef=chosen.name,
        hand_group=hg.name,
        ik_link=link,
        open_pose=op,
        open_reason=o_why,
        close_pose=cp,
        close_reason=c_why,
        open_q=open_q,
        close_q=close_q,
        hand_links=tuple(ln for ln in hg.links if model.link(ln).has_collision),
        notes=tuple(notes),
        eef_line=chosen.line,
        grasp_point=grasp_point,
        **geo,
    )


def _check_rigid(pm, ee, link: str, hg, arm: str, spath) -> None:
    """The hand group's links must hang below ``link`` through joints that are not the arm's."""
    model = pm.model
    arm_vars = set(pm.groups[arm].variables)
    hand_joints = set(hg.joints)
    for ln in hg.links:
        anc = model.ancestors(ln)
        if link not in anc:
            raise TaskFailure(
                "task-eef-parent-link",
                "generate grasp pose",
                f"end effector '{ee.name}': hand link '{ln}' is not below parent_link '{link}' in the URDF tree",
                path=spath,
                line=ee.line,
                hint="parent_link must be the arm link the hand is mounted on (e.g. the flange)",
            )
        moving = []
        for a in anc[: anc.index(link)]:
            j = model.parent_joint(a)
            if j is not None and j.type != "fixed" and j.name not in hand_joints:
                moving.append(j.name)
        if moving:
            bad = [j for j in moving if j in arm_vars] or moving
            raise TaskFailure(
                "task-eef-parent-link",
                "generate grasp pose",
                f"end effector '{ee.name}': parent_link '{link}' is not the link the hand is mounted on: hand link '{ln}' hangs "
                f"from it through the moving joint(s) {', '.join(reversed(bad))}, so the grasp frame moves relative to it and "
                f"no grasp pose can be reached with the object attached there",
                path=spath,
                line=ee.line,
                hint=f"set parent_link to the arm's last link before the hand ({model.parent_joint(_hand_root(model, hg)).parent})",
            )


def _hand_root(model, hg) -> str:
    links = set(hg.links)
    for ln in hg.links:
        pj = model.parent_joint(ln)
        if pj is None or pj.parent not in links:
            return ln
    return hg.links[0]


def _state_values(pm, group: str, name: str) -> dict:
    q = pm.named_state(group, name)
    names = pm.model.active_joint_names
    return {v: float(q[names.index(v)]) for v in pm.groups[group].variables}


def _hand_geometry(pm, hg, link: str, open_q: dict, close_q: dict, approach_axis, notes: list[str]) -> dict:
    model = pm.model
    hand_joints = {j for j in hg.joints if model.joint(j).type != "fixed"}
    fingers, palm = [], []
    for ln in hg.links:
        anc = model.ancestors(ln)
        moves = any((model.parent_joint(a) is not None and model.parent_joint(a).name in hand_joints) for a in anc)
        (fingers if moves else palm).append(ln)
    fingers = [f for f in fingers if model.link(f).has_collision]
    if len(fingers) < 1:
        raise TaskFailure("task-hand-geometry", "generate grasp pose", f"hand group '{hg.name}' has no moving link with collision geometry (fingers)", path=pm.layout.srdf_path, line=hg.line)
    q0 = pm.start_state()
    T_open = pm.kin.forward(with_values(pm, q0, open_q)[None])[0]
    T_close = pm.kin.forward(with_values(pm, q0, close_q)[None])[0]
    Tl_inv = np.linalg.inv(T_open[model.link_index(link)])
    Tl_inv_c = np.linalg.inv(T_close[model.link_index(link)])

    def pts(ln, T, Tinv):
        P = link_points(model, ln)
        M = Tinv @ T[model.link_index(ln)]
        return P @ M[:3, :3].T + M[:3, 3]

    F = [pts(f, T_open, Tl_inv) for f in fingers]
    Fc = [pts(f, T_close, Tl_inv_c) for f in fingers]
    fc = np.vstack(F).mean(axis=0)
    P = [pts(p, T_open, Tl_inv) for p in palm if model.link(p).has_collision]
    pc = np.vstack(P).mean(axis=0) if P else np.zeros(3)
    if approach_axis is not None:
        z = np.asarray(approach_axis, dtype=float)
        z = z / np.linalg.norm(z)
        notes.append("approach axis given with --approach-axis")
    else:
        d = fc - pc
        if np.linalg.norm(d) < 1e-6:
            raise TaskFailure("task-hand-geometry", "generate grasp pose", f"cannot tell the approach axis of hand '{hg.name}': palm and fingers have the same centre; give --approach-axis", path=pm.layout.srdf_path, line=hg.line)
        d = d / np.linalg.norm(d)
        k = int(np.argmax(np.abs(d)))
        z = np.zeros(3)
        z[k] = np.sign(d[k])
        if abs(d[k]) < np.cos(np.radians(20)):
            z = d
        axis = "xyz"[k]
        notes.append(f"approach axis {'+-'[int(z[k] < 0)]}{axis} of {link}: from the palm to the fingers at the open pose")
    # closing axis: between the two fingers (or the finger's motion when there is one finger)
    if len(F) >= 2:
        c = F[0].mean(axis=0) - F[1].mean(axis=0)
    else:
        c = F[0].mean(axis=0) - Fc[0].mean(axis=0)
    c = c - np.dot(c, z) * z
    if np.linalg.norm(c) < 1e-6:
        c = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
    y = c / np.linalg.norm(c)
    allF = np.vstack(F)
    along = allF @ z
    a0, a1 = float(along.min()), float(along.max())
    center = fc - np.dot(fc, z) * z  # the fingers' centre line, where it crosses the IK link's origin plane

    def gap(Fs):
        if len(Fs) < 2:
            return float(np.ptp(Fs[0] @ y))
        s0, s1 = Fs[0] @ y, Fs[1] @ y
        return float(s0.min() - s1.max()) if s0.mean() > s1.mean() else float(s1.min() - s0.max())

    return {
        "approach": z,
        "closing": y,
        "center": center,
        "finger_span": (a0, a1),
        "open_gap": gap(F),
        "closed_gap": gap(Fc),
        "finger_links": tuple(fingers),
    }
