"""Multi-DOF joints (planar, floating) as chains of single-DOF joints, named as MoveIt's variables.

MoveIt gives a planar joint the variables ``J/x``, ``J/y``, ``J/theta`` (SE(2)) and a floating
joint ``J/trans_x``, ``J/trans_y``, ``J/trans_z`` and a quaternion (SE(3)). Here such a joint,
when a planning group moves it, becomes a chain of single-DOF joints between its parent and its
child, through links without geometry (``J/x_link``, ...):

- planar: prismatic ``J/x`` (axis x), prismatic ``J/y`` (axis y), continuous ``J/theta`` (axis z);
- floating: prismatic ``J/trans_x``, ``J/trans_y``, ``J/trans_z``, then continuous ``J/yaw``
  (z), revolute ``J/pitch`` (y, within ±π/2), continuous ``J/roll`` (x): R = Rz(yaw) Ry(pitch)
  Rx(roll). The trajectory output turns these back into a translation and a quaternion.

Every other part of the model (forward kinematics, collision, limits, planners, time
parameterization) then works on them unchanged. The translations are unbounded (as MoveIt's
``-inf..inf``); the planner bounds them by the workspace.

An SRDF virtual joint becomes a joint from a new root link (its ``parent_frame``) to the URDF
root, so the planning frame is the parent frame and the robot moves in it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from setup_assist.model.types import Joint, JointLimit, Link, RobotModel

INF = math.inf


@dataclass(frozen=True)
class MultiDofJoint:
    """A planar or floating joint expanded into single-DOF joints.

    Attributes:
        name: The joint's name (SRDF virtual joint or URDF joint).
        type: ``planar`` or ``floating``.
        parent: Parent frame / link; ``child``: the link it moves.
        variables: Names of the single-DOF joints (the configuration's columns), in chain order.
        translation: The variables that are translations (x, y[, z]), bounded by the workspace.
    """

    name: str
    type: str
    parent: str
    child: str
    variables: tuple[str, ...]

    @property
    def translation(self) -> tuple[str, ...]:
        return self.variables[:2] if self.type == "planar" else self.variables[:3]


def _variables(name: str, kind: str) -> list[tuple[str, str, tuple[float, float, float], JointLimit]]:
    free = JointLimit(-INF, INF)
    if kind == "planar":
        return [
            (f"{name}/x", "prismatic", (1.0, 0.0, 0.0), free),
            (f"{name}/y", "prismatic", (0.0, 1.0, 0.0), free),
            (f"{name}/theta", "continuous", (0.0, 0.0, 1.0), JointLimit(-math.pi, math.pi)),
        ]
    return [
        (f"{name}/trans_x", "prismatic", (1.0, 0.0, 0.0), free),
        (f"{name}/trans_y", "prismatic", (0.0, 1.0, 0.0), free),
        (f"{name}/trans_z", "prismatic", (0.0, 0.0, 1.0), free),
        (f"{name}/yaw", "continuous", (0.0, 0.0, 1.0), JointLimit(-math.pi, math.pi)),
        (f"{name}/pitch", "revolute", (0.0, 1.0, 0.0), JointLimit(-math.pi / 2, math.pi / 2)),
        (f"{name}/roll", "continuous", (1.0, 0.0, 0.0), JointLimit(-math.pi, math.pi)),
    ]


def expand_multi_dof(model: RobotModel, joints: list[tuple[str, str, str, str]]) -> RobotModel:
    """``model`` with each ``(name, type, parent, child)`` joint as a single-DOF chain.

    A name that is a URDF planar/floating joint replaces that joint (its origin kept before the
    chain); any other name is an SRDF virtual joint: ``parent`` becomes a new root link and
    ``child`` must be the URDF root.

    Raises:
        ValueError: a virtual joint whose child is not the root, or whose parent is a link.
    """
    links = list(model.links)
    urdf_joints = list(model.joints)
    new_root = model.root_link
    front: list[Joint] = []
    multi: list[MultiDofJoint] = list(model.multi_dof)
    for name, kind, parent, child in joints:
        if kind not in ("planar", "floating"):
            raise ValueError(f"joint '{name}' is {kind}, not planar or floating")
        origin = np.eye(4)
        replaced = None
        if model.has_joint(name):
            replaced = model.joint(name)
            parent, child, origin = replaced.parent, replaced.child, np.asarray(replaced.origin)
        else:
            if child != model.root_link:
                raise ValueError(f"virtual joint '{name}': child link '{child}' is not the URDF root '{model.root_link}'")
            if model.has_link(parent):
                raise ValueError(f"virtual joint '{name}': parent frame '{parent}' is a link of the robot")
            links.insert(0, Link(parent))
            new_root = parent
        chain: list[Joint] = []
        cur = parent
        specs = _variables(name, kind)
        for k, (vn, vt, axis, lim) in enumerate(specs):
            last = k == len(specs) - 1
            nxt = child if last else f"{vn}_link"
            if not last:
                links.append(Link(nxt))
            o = origin if k == 0 else np.eye(4)
            chain.append(Joint(vn, vt, cur, nxt, np.asarray(o, float), np.array(axis), lim, None, getattr(replaced, "source", None)))
            cur = nxt
        if replaced is not None:
            i = urdf_joints.index(replaced)
            urdf_joints[i : i + 1] = chain
        else:
            front += chain
        multi.append(MultiDofJoint(name, kind, parent, child, tuple(v[0] for v in specs)))
    return replace(
        model,
        links=tuple(links),
        joints=tuple(front + urdf_joints),
        root_link=new_root,
        multi_dof=tuple(multi),
        _link_index={},
        _joint_index={},
        _parent_joint={},
    )


def multi_dof_poses(mj: MultiDofJoint, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(translations (n, 3), quaternions (n, 4) x, y, z, w)`` of the joint for its variables' values ``(n, k)``."""
    from scipy.spatial.transform import Rotation

    v = np.atleast_2d(np.asarray(values, dtype=float))
    n = len(v)
    t = np.zeros((n, 3))
    if mj.type == "planar":
        t[:, :2] = v[:, :2]
        q = Rotation.from_euler("z", v[:, 2:3]).as_quat()
    else:
        t[:] = v[:, :3]
        q = Rotation.from_euler("ZYX", v[:, 3:6]).as_quat()  # yaw, pitch, roll (intrinsic)
    return t, q


def variables_from_values(mj: MultiDofJoint, values) -> np.ndarray:
    """The joint's variables from MoveIt's values of it (an SRDF ``group_state``: planar ``x y theta``,
    floating ``x y z qx qy qz qw``); ValueError on a wrong count."""
    from scipy.spatial.transform import Rotation

    v = np.asarray(values, dtype=float)
    if mj.type == "planar":
        if len(v) != 3:
            raise ValueError(f"planar joint '{mj.name}' takes 3 values (x y theta), got {len(v)}")
        return v.copy()
    if len(v) != 7:
        raise ValueError(f"floating joint '{mj.name}' takes 7 values (x y z qx qy qz qw), got {len(v)}")
    return np.concatenate([v[:3], Rotation.from_quat(v[3:]).as_euler("ZYX")])
