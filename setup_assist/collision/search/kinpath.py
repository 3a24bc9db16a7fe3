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


def _compile(steps: tuple[PathStep, ...]) -> tuple[tuple, tuple]:
    """Fold fixed joints into the next moving joint's origin and precompute its rotation's terms.

    Returns ``(moving, tail)``: per moving joint ``(kind, column, multiplier, offset, Ot, Oa,
    M0, M1, M2)`` as Python floats, where ``Ot`` is the origin's translation, ``Oa = O a`` the
    axis in the parent's frame and ``M0 = O``, ``M1 = O [a]x``, ``M2 = O a a^T`` (row-major
    9-tuples), so that by Rodrigues ``O Rot(a, v) = cos v M0 + sin v M1 + (1 - cos v) M2``;
    ``tail`` is ``(R 9-tuple, t 3-tuple)`` of the fixed transform after the last moving joint.
    """
    out = []
    acc = np.eye(4)
    for st in steps:
        acc = acc @ st.origin
        if st.kind == _FIXED:
            continue
        a = np.asarray(st.axis, dtype=float)
        rot = acc[:3, :3]
        cross = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        M0, M1, M2 = (tuple(float(v) for v in M.ravel()) for M in (rot, rot @ cross, rot @ np.outer(a, a)))
        Ot = tuple(float(v) for v in acc[:3, 3])
        Oa = tuple(float(v) for v in rot @ a)
        out.append((st.kind, st.column, float(st.multiplier), float(st.offset), Ot, Oa, M0, M1, M2))
        acc = np.eye(4)
    return tuple(out), (tuple(float(v) for v in acc[:3, :3].ravel()), tuple(float(v) for v in acc[:3, 3]))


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


def path_forward(path: PairPath, q: np.ndarray, *, frames: bool = True) -> PathPose:
    """Poses of both links (ancestor frame) and the moving joints' axes for ``q`` ``(n_dof,)``.

    Fixed joints are folded into the next moving joint's origin and each revolute joint's
    ``origin x rotation`` is a weighted sum of three precomputed matrices (:func:`_compile`),
    so a joint costs one 3x3 product, written out in plain Python floats (the targeted
    search's inner loop: numpy's call overhead at this size costs more than the arithmetic).
    ``frames=False`` leaves out the joints' axes (``PathPose.frames`` empty): the poses are the
    same, for a value without gradient.
    """
    axes: list = []
    out = []
    sides = path.compiled or (_compile(path.steps1), _compile(path.steps2))
    qv = q.tolist() if isinstance(q, np.ndarray) else list(q)
    for side, (moving, tail) in ((1, sides[0]), (2, sides[1])):
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        tx = ty = tz = 0.0
        for kind, col, mult, off, Ot, Oa, M0, M1, M2 in moving:
            ox, oy, oz = Ot
            tx, ty, tz = (
                r0 * ox + r1 * oy + r2 * oz + tx,
                r3 * ox + r4 * oy + r5 * oz + ty,
                r6 * ox + r7 * oy + r8 * oz + tz,
            )
            v = mult * qv[col] + off
            if frames or kind != _REVOLUTE:
                ax, ay, az = Oa
                w = (r0 * ax + r1 * ay + r2 * az, r3 * ax + r4 * ay + r5 * az, r6 * ax + r7 * ay + r8 * az)
            if kind == _REVOLUTE:  # O Rot(a, v) = c M0 + s M1 + (1 - c) M2 (Rodrigues)
                c, sn = math.cos(v), math.sin(v)
                C = 1.0 - c
                p0, p1, p2, p3, p4, p5, p6, p7, p8 = M0
                g0, g1, g2, g3, g4, g5, g6, g7, g8 = M1
                h0, h1, h2, h3, h4, h5, h6, h7, h8 = M2
                b0, b1, b2 = c * p0 + sn * g0 + C * h0, c * p1 + sn * g1 + C * h1, c * p2 + sn * g2 + C * h2
                b3, b4, b5 = c * p3 + sn * g3 + C * h3, c * p4 + sn * g4 + C * h4, c * p5 + sn * g5 + C * h5
                b6, b7, b8 = c * p6 + sn * g6 + C * h6, c * p7 + sn * g7 + C * h7, c * p8 + sn * g8 + C * h8
            else:
                b0, b1, b2, b3, b4, b5, b6, b7, b8 = M0
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = (
                r0 * b0 + r1 * b3 + r2 * b6,
                r0 * b1 + r1 * b4 + r2 * b7,
                r0 * b2 + r1 * b5 + r2 * b8,
                r3 * b0 + r4 * b3 + r5 * b6,
                r3 * b1 + r4 * b4 + r5 * b7,
                r3 * b2 + r4 * b5 + r5 * b8,
                r6 * b0 + r7 * b3 + r8 * b6,
                r6 * b1 + r7 * b4 + r8 * b7,
                r6 * b2 + r7 * b5 + r8 * b8,
            )
            if kind != _REVOLUTE:  # prismatic: a translation along the (parent-frame) axis
                tx, ty, tz = tx + w[0] * v, ty + w[1] * v, tz + w[2] * v
            if frames:
                axes.append((side, col, mult, kind == _PRISMATIC, w, (tx, ty, tz)))
        (e0, e1, e2, e3, e4, e5, e6, e7, e8), (ex, ey, ez) = tail
        out.append(
            np.array(
                (
                    (
                        r0 * e0 + r1 * e3 + r2 * e6,
                        r0 * e1 + r1 * e4 + r2 * e7,
                        r0 * e2 + r1 * e5 + r2 * e8,
                        r0 * ex + r1 * ey + r2 * ez + tx,
                    ),
                    (
                        r3 * e0 + r4 * e3 + r5 * e6,
                        r3 * e1 + r4 * e4 + r5 * e7,
                        r3 * e2 + r4 * e5 + r5 * e8,
                        r3 * ex + r4 * ey + r5 * ez + ty,
                    ),
                    (
                        r6 * e0 + r7 * e3 + r8 * e6,
                        r6 * e1 + r7 * e4 + r8 * e7,
                        r6 * e2 + r7 * e5 + r8 * e8,
                        r6 * ex + r7 * ey + r8 * ez + tz,
                    ),
                    (0.0, 0.0, 0.0, 1.0),
                )
            )
        )
    return PathPose(out[0], out[1], tuple(axes))


_POSITIONS: dict[tuple[int, ...], dict[int, int]] = {}


def _positions(cols: tuple[int, ...]) -> dict[int, int]:
    """``{column: its index in cols}`` (cached: the gradient asks for it at every evaluation)."""
    pos = _POSITIONS.get(cols)
    if pos is None:
        if len(_POSITIONS) > 4096:
            _POSITIONS.clear()
        pos = _POSITIONS[cols] = {c: i for i, c in enumerate(cols)}
    return pos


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
    p1 = point1.tolist() if isinstance(point1, np.ndarray) else [float(v) for v in point1]  # exact: float64 -> float
    p2 = point2.tolist() if isinstance(point2, np.ndarray) else [float(v) for v in point2]
    dx, dy, dz = p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if norm < 1e-9 or abs(norm - distance) > 1e-4 + 1e-3 * distance:
        return None
    nx, ny, nz = dx / distance, dy / distance, dz / distance
    cols = path.columns
    grad = [0.0] * len(cols)
    pos = _positions(cols)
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
