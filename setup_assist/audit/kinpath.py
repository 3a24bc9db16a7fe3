"""Which joints can move one link relative to another, their kinematics, and the distance gradient.

Only the joints on the tree path between two links (below their lowest common ancestor)
change the pair's relative pose; every other joint moves both links rigidly or neither. The
targeted witness search therefore optimises over those columns of ``q`` only, and computes the
two links' poses in the ancestor's frame from the path alone (:func:`path_forward`: a handful
of 4x4 products instead of the whole robot's FK). Distances are frame-invariant, so the
ancestor's frame serves as well as the root's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from setup_assist.model import RobotModel

_FIXED, _REVOLUTE, _PRISMATIC = 0, 1, 2


@dataclass(frozen=True, slots=True)
class PathStep:
    """One joint on the way from the common ancestor down to a link of the pair.

    Attributes:
        name: Joint name.
        child: Its child link.
        kind: 0 fixed (also floating/planar, held at identity), 1 revolute, 2 prismatic.
        origin: ``(4, 4)`` joint origin in the parent link's frame.
        axis: ``(3,)`` unit axis in the joint frame.
        column: Active column of ``q`` driving it (its mimic master), -1 for fixed.
        multiplier: Joint value = ``multiplier * q[column] + offset``.
        offset: See ``multiplier``.
    """

    name: str
    child: str
    kind: int
    origin: np.ndarray
    axis: np.ndarray
    column: int
    multiplier: float
    offset: float


@dataclass(frozen=True, slots=True)
class PairPath:
    """The joints that move ``link1`` relative to ``link2``.

    Attributes:
        link1, link2: The pair.
        ancestor: Their lowest common ancestor.
        steps1: Joints from the ancestor down to ``link1``, in order.
        steps2: Joints from the ancestor down to ``link2``, in order.
        columns: Sorted active columns of ``q`` driving the moving ones: the search space.
    """

    link1: str
    link2: str
    ancestor: str
    steps1: tuple[PathStep, ...]
    steps2: tuple[PathStep, ...]
    columns: tuple[int, ...]
    compiled: tuple = field(default=(), compare=False, repr=False)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the moving joints on the path (both sides)."""
        return tuple(s.name for s in self.steps1 + self.steps2 if s.kind != _FIXED)


def _master(model: RobotModel, name: str) -> tuple[str, float, float]:
    """Active joint driving ``name``, and the chain's multiplier and offset."""
    m, o, cur = 1.0, 0.0, model.joint(name)
    while cur.mimic is not None:
        m, o = m * cur.mimic.multiplier, o + m * cur.mimic.offset
        cur = model.joint(cur.mimic.joint)
    return cur.name, m, o


def pair_path(model: RobotModel, link1: str, link2: str) -> PairPath:
    """The path between two links of ``model`` (KeyError for unknown links)."""
    model.link(link1), model.link(link2)
    up1, up2 = model.ancestors(link1), model.ancestors(link2)
    common = set(up2)
    ancestor = next(a for a in up1 if a in common)
    active = model.active_joint_names
    sides = []
    for up in (up1, up2):
        steps = []
        for ln in reversed(up[: up.index(ancestor)]):
            j = model.parent_joint(ln)
            assert j is not None
            if j.type in ("revolute", "continuous") and j.is_single_dof:
                kind = _REVOLUTE
            elif j.type == "prismatic" and j.is_single_dof:
                kind = _PRISMATIC
            else:
                kind = _FIXED
            col, m, o = -1, 0.0, 0.0
            if kind != _FIXED:
                master, m, o = _master(model, j.name)
                col = active.index(master)
            steps.append(
                PathStep(j.name, j.child, kind, np.asarray(j.origin, float), np.asarray(j.axis, float), col, m, o)
            )
        sides.append(tuple(steps))
    cols = tuple(sorted({s.column for s in sides[0] + sides[1] if s.kind != _FIXED}))
    return PairPath(link1, link2, ancestor, sides[0], sides[1], cols, (_compile(sides[0]), _compile(sides[1])))


def _compile(steps: tuple[PathStep, ...]) -> tuple[tuple, np.ndarray]:
    """Fold fixed joints into the next moving joint's origin: ``((R, t, kind, ax, ay, az, column,
    multiplier, offset), ...)`` (``R``, ``t`` of the origin as Python floats) and the fixed
    transform after the last moving joint."""
    out = []
    acc = np.eye(4)
    for st in steps:
        acc = acc @ st.origin
        if st.kind == _FIXED:
            continue
        ax, ay, az = (float(v) for v in st.axis)
        R = tuple(tuple(float(v) for v in row) for row in acc[:3, :3])
        t = tuple(float(v) for v in acc[:3, 3])
        out.append((R, t, st.kind, ax, ay, az, st.column, float(st.multiplier), float(st.offset)))
        acc = np.eye(4)
    return tuple(out), acc


@dataclass(frozen=True, slots=True)
class PathPose:
    """Poses along a pair's path for one configuration, in the common ancestor's frame.

    Attributes:
        T1, T2: ``(4, 4)`` poses of ``link1`` and ``link2``.
        frames: Per moving joint ``(side, column, multiplier, prismatic, axis (3,), point (3,))``:
            its world axis and a point on it.
    """

    T1: np.ndarray
    T2: np.ndarray
    frames: tuple[tuple[int, int, float, bool, tuple[float, float, float], tuple[float, float, float]], ...]


def _mm(A, B) -> tuple:
    """3x3 product of nested tuples (plain floats: 3x cheaper than numpy at this size)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = B
    return (
        (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21, a00 * b02 + a01 * b12 + a02 * b22),
        (a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21, a10 * b02 + a11 * b12 + a12 * b22),
        (a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21, a20 * b02 + a21 * b12 + a22 * b22),
    )


_I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def path_forward(path: PairPath, q: np.ndarray, *, frames: bool = True) -> PathPose:
    """Poses of both links (ancestor frame) and the moving joints' axes for ``q`` ``(n_dof,)``.

    Fixed joints are folded into the next moving joint's origin (:func:`_compile`) and the
    chain is composed in plain Python floats (the targeted search's inner loop: 3x4 products of
    numpy arrays cost more in call overhead than in arithmetic). ``frames=False`` leaves out the
    joints' axes (``PathPose.frames`` empty): the poses are the same, for a value without gradient.
    """
    axes: list = []
    out = []
    sides = path.compiled or (_compile(path.steps1), _compile(path.steps2))
    qv = q.tolist() if isinstance(q, np.ndarray) else list(q)
    for side, (moving, tail) in ((1, sides[0]), (2, sides[1])):
        R, t = _I3, (0.0, 0.0, 0.0)
        for OR, Ot, kind, ax, ay, az, col, mult, off in moving:
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
            t = (
                r00 * Ot[0] + r01 * Ot[1] + r02 * Ot[2] + t[0],
                r10 * Ot[0] + r11 * Ot[1] + r12 * Ot[2] + t[1],
                r20 * Ot[0] + r21 * Ot[1] + r22 * Ot[2] + t[2],
            )
            R = _mm(R, OR)
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
            w = (r00 * ax + r01 * ay + r02 * az, r10 * ax + r11 * ay + r12 * az, r20 * ax + r21 * ay + r22 * az)
            v = mult * qv[col] + off
            if kind == _REVOLUTE:  # a rotation about the axis keeps the axis and the origin
                c, sn = math.cos(v), math.sin(v)
                C = 1.0 - c
                R = _mm(
                    R,
                    (
                        (c + ax * ax * C, ax * ay * C - az * sn, ax * az * C + ay * sn),
                        (ay * ax * C + az * sn, c + ay * ay * C, ay * az * C - ax * sn),
                        (az * ax * C - ay * sn, az * ay * C + ax * sn, c + az * az * C),
                    ),
                )
            else:
                t = (t[0] + w[0] * v, t[1] + w[1] * v, t[2] + w[2] * v)
            if frames:
                axes.append((side, col, mult, kind == _PRISMATIC, w, t))
        T = np.array((R[0] + (t[0],), R[1] + (t[1],), R[2] + (t[2],), (0.0, 0.0, 0.0, 1.0)))
        out.append(T @ tail)
    return PathPose(out[0], out[1], tuple(axes))


def distance_gradient(
    path: PairPath, pose: PathPose, point1: np.ndarray, point2: np.ndarray, distance: float
) -> np.ndarray | None:
    """Gradient of the signed distance over ``path.columns`` from the closest points.

    With ``n = (point2 - point1) / distance`` (the direction in which moving ``point2``
    increases the distance), ``d distance / d q_k = n · (v2_k - v1_k)`` where ``v_i_k`` is the
    velocity of ``point_i`` caused by joint ``k`` if ``k`` moves link ``i``. Where several
    point pairs are closest (parallel faces) this is the gradient of one active piece: a
    valid one-sided slope of the (non-smooth) minimum distance.

    Args:
        path: From :func:`pair_path`.
        pose: From :func:`path_forward` for the same configuration.
        point1, point2: ``(3,)`` [m] closest (or deepest) points on link1 / link2, in the
            frame of ``pose`` (the ancestor's).
        distance: [m] signed distance (negative = penetration).

    Returns:
        ``(len(path.columns),)`` gradient, or None when the points do not define a direction
        (penetrating, touching, or points inconsistent with the distance).
    """
    if distance <= 1e-9:
        # Penetrating: the backends' deepest points do not come in a fixed order (coal's EPA
        # swaps them in some configurations, measured on panda), so the sign is unknown; the
        # caller falls back to finite differences for the short penetrating phase.
        return None
    p1 = tuple(float(v) for v in point1)
    p2 = tuple(float(v) for v in point2)
    dx, dy, dz = p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if norm < 1e-9 or abs(norm - distance) > 1e-4 + 1e-3 * distance:
        return None
    nx, ny, nz = dx / distance, dy / distance, dz / distance
    cols = path.columns
    grad = [0.0] * len(cols)
    pos = {c: i for i, c in enumerate(cols)}
    for side, col, mult, prismatic, a, o in pose.frames:
        px, py, pz = p1 if side == 1 else p2
        ax, ay, az = a
        if prismatic:
            vx, vy, vz = ax, ay, az
        else:  # a x (p - o), written out (plain floats: np.cross costs ~20 us per call)
            rx, ry, rz = px - o[0], py - o[1], pz - o[2]
            vx, vy, vz = ay * rz - az * ry, az * rx - ax * rz, ax * ry - ay * rx
        grad[pos[col]] += (-1.0 if side == 1 else 1.0) * mult * (nx * vx + ny * vy + nz * vz)
    return np.array(grad)
