"""One pinocchio model of a :class:`~setup_assist.model.types.RobotModel`, posed as
:class:`~setup_assist.model.Kinematics` poses it.

One pinocchio joint per single-DOF joint (revolute, continuous, prismatic, about the URDF axis);
fixed joints are folded into placements (floating/planar joints are held at identity, as in
``Kinematics``; a model whose planar/floating joints are expanded into single-DOF chains has none
left). Shared by the collision checker's single-state path and the runtime's per-state FK of path
constraints, so both pose links exactly as the batched FK does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinChain:
    """A pinocchio model and where each link sits in it.

    Attributes:
        model: The ``pinocchio.Model``.
        joint_of: ``{link: pinocchio joint id}`` (0 for links on the root).
        in_joint: ``{link: (4, 4)}`` the link's pose in its joint's frame.
        perm: ``(nq,) int``: the column of ``Kinematics.joint_values`` of each pinocchio joint.
    """

    model: object
    joint_of: dict[str, int]
    in_joint: dict[str, np.ndarray]
    perm: np.ndarray


def pinocchio_chain(model, kin) -> PinChain:
    """Build the :class:`PinChain` of ``model`` (``kin``: its :class:`Kinematics`).

    Raises:
        ImportError: pinocchio is not installed.
    """
    import pinocchio as pin

    pm = pin.Model()
    joint_of: dict[str, int] = {model.root_link: 0}
    in_joint: dict[str, np.ndarray] = {model.root_link: np.eye(4)}
    order: list[str] = []
    children: dict[str, list] = {}
    for j in model.joints:
        children.setdefault(j.parent, []).append(j)
    stack = [model.root_link]
    while stack:
        ln = stack.pop()
        for j in reversed(children.get(ln, [])):
            place = in_joint[ln] @ j.origin
            if j.is_single_dof:
                ax = np.asarray(j.axis, dtype=np.float64)
                jm = pin.JointModelPrismaticUnaligned(ax) if j.type == "prismatic" else pin.JointModelRevoluteUnaligned(ax)
                joint_of[j.child] = pm.addJoint(joint_of[ln], jm, pin.SE3(place), j.name)
                in_joint[j.child] = np.eye(4)
                order.append(j.name)
            else:  # fixed (floating/planar are held at identity, as in Kinematics)
                joint_of[j.child] = joint_of[ln]
                in_joint[j.child] = place
            stack.append(j.child)
    cols = {n: i for i, n in enumerate(kin.joint_names)}
    return PinChain(pm, joint_of, in_joint, np.array([cols[n] for n in order], dtype=np.int64))
