"""Grasp candidates around a box, cylinder or sphere (MTC's ``GenerateGraspPose``, extended).

MTC's demo samples grasps by rotating the hand about the object's vertical axis in steps of
``angle_delta``. Here there are two families, each at that step:

* **top** grasps: approach straight down (world -z), the closing axis turned about the vertical;
* **side** grasps: approach horizontally towards the object's vertical axis from every direction,
  the closing axis horizontal, the hand either way up.

A candidate records the object's width between the fingers (it must be narrower than the open
hand and wider than the closed one) and how deep the fingers engage along the approach axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Grasp:
    """One grasp candidate.

    Attributes:
        label: ``top@30deg``, ``side@90deg``.
        family: ``top`` or ``side``.
        angle: Rotation about the vertical [rad].
        frame: ``(4, 4)`` world pose of the grasp frame (z = approach, y = closing axis) at the
            object's centre.
        width: The object's extent along the closing axis [m].
        engage: The object's half extent along the approach axis [m] (how deep the hand goes is
            :meth:`~setup_assist.runtime.task.hand.Hand.grasp_frame`'s choice).
    """

    label: str
    family: str
    angle: float
    frame: np.ndarray
    width: float
    engage: float


def half_extent(obj, d: np.ndarray) -> float:
    """Half the extent of a box / cylinder / sphere along the world direction ``d`` (unit)."""
    R = np.asarray(obj.pose, dtype=float)[:3, :3]
    dl = R.T @ d
    if obj.kind == "box":
        return float(np.sum(np.abs(dl) * np.asarray(obj.size, dtype=float) / 2))
    if obj.kind == "cylinder":
        r, ln = float(obj.size[0]), float(obj.size[1])
        c = min(1.0, abs(float(dl[2])))
        return r * float(np.sqrt(max(0.0, 1 - c * c))) + 0.5 * ln * c
    if obj.kind == "sphere":
        return float(obj.size[0])
    raise ValueError(obj.kind)


def _base_direction(obj) -> np.ndarray:
    """The object's x axis made horizontal (its y axis if x is vertical; world x for spheres)."""
    R = np.asarray(obj.pose, dtype=float)[:3, :3]
    for v in (R[:, 0], R[:, 1], np.array([1.0, 0, 0])):
        h = v - np.dot(v, UP) * UP
        if np.linalg.norm(h) > 1e-6:
            return h / np.linalg.norm(h)
    return np.array([1.0, 0, 0])


def _frame(origin, approach, closing) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    T[:3, 3] = origin
    return T


def grasp_candidates(obj, angle_step: float, families=("top", "side")) -> list[Grasp]:
    """Every candidate, top grasps first, each family in angle order from the object's x axis."""
    if not (angle_step > 0):
        raise ValueError("angle step must be > 0")
    n = max(1, int(round(2 * np.pi / angle_step)))
    b = _base_direction(obj)
    b2 = np.cross(UP, b)
    center = np.asarray(obj.pose, dtype=float)[:3, 3]
    out: list[Grasp] = []
    for fam in families:
        for k in range(n):
            t = k * 2 * np.pi / n
            h = np.cos(t) * b + np.sin(t) * b2
            if fam == "top":  # t and t + 180 deg are the two ways round of the hand
                variants = [(-UP, h, "")]
            else:  # the hand either way up about its approach axis
                c = np.cross(UP, -h)
                variants = [(-h, c, ""), (-h, -c, "/flipped")]
            for a, c, tag in variants:
                c = c / np.linalg.norm(c)
                hd = half_extent(obj, a)
                out.append(Grasp(f"{fam}@{np.degrees(t):.0f}deg{tag}", fam, float(t), _frame(center, a, c), 2 * half_extent(obj, c), float(hd)))
    return out


def order_by_wrist_turn(grasps: list[Grasp], closing_now: np.ndarray) -> list[Grasp]:
    """Top grasps before side grasps; within a family, the least turn of the closing axis from the
    hand's present one first (a parallel hand is symmetric: ±closing count alike)."""

    def key(g: Grasp):
        c = g.frame[:3, 1]
        return (0 if g.family == "top" else 1, round(1.0 - abs(float(np.dot(c, closing_now))), 9), g.angle)

    return sorted(grasps, key=key)
