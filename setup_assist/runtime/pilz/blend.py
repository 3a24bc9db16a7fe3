"""Pilz's transition-window blender (``TrajectoryBlenderTransitionWindow``), deterministic.

Two trajectories of one group that meet at rest, A then B, are blended inside a sphere of radius
``r`` around their common point (the tip at A's last waypoint):

1. **Intersection points**: on A, from the end backwards, the first waypoint ``i1`` inside the
   sphere whose predecessor is outside (``|p[i1] - c| <= r <= |p[i1-1] - c|``); on B, from the
   start, the first waypoint ``i2`` inside whose successor is outside. When there is none, the
   radius is larger than the segment ("Blend radius too large").
2. **Alignment**: the blend has ``max(nA - i1, i2 + 1)`` samples of A's sampling time; the
   shorter part starts later (B) or stays at its end (A), as ``determineTrajectoryAlignment``.
3. **Cartesian blend**: sample ``k`` of the window interpolates the tip pose of A (index ``i1 + k``,
   held at A's end) and of B (index ``i1 + k - align`` once past the alignment, else B's start)
   with ``alpha = 6s^5 - 15s^4 + 10s^3``, ``s = (k + 1) / n`` (position linearly, orientation
   by slerp).
4. **Joint trajectory**: every blend pose by IK, after A's waypoint ``i1 - 1`` and with its
   velocity; joint velocities and accelerations are finite differences, checked against the joint
   limits as ``verifySampleJointLimits``. Pilz seeds each IK with the previous solution; here the
   seed is the same blend of the two trajectories' joint values (``qA + alpha (qB - qA)``), so a
   redundant arm (7 joints) ends the window in B's own joint solution instead of a nearby one of
   the null space, which would jump at the first waypoint of B after the window.

The result is A's waypoints before ``i1``, the blend, and B's waypoints after ``i2``.

Beyond Pilz (which checks neither): every blend state is collision checked (densified, as the
single LIN/CIRC samples are), and the tip's speed and acceleration (its magnitude, the turn
included) in the blend are checked against ``max_trans_vel`` and ``max_trans_acc`` of
pilz_cartesian_limits.yaml, unscaled: the blend is faster than the scaled speed of the segments
it joins (a 90° corner of two LIN at 10 % runs at ~13 %), in Pilz as here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.runtime.timing import densify


@dataclass(frozen=True)
class Chunk:
    """Waypoints of one group: ``q`` ``(k, n)``, ``qd``, ``qdd``, ``dt`` ``(k,)`` (duration from the previous point)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    dt: np.ndarray

    def __len__(self) -> int:
        return len(self.q)

    def slice(self, a: int, b: int | None = None) -> Chunk:
        return Chunk(self.q[a:b], self.qd[a:b], self.qdd[a:b], self.dt[a:b])

    @classmethod
    def of(cls, traj) -> Chunk:
        t = np.asarray(traj.time_from_start, dtype=float)
        dt = np.concatenate([[0.0], np.diff(t)]) if len(t) else t
        return cls(np.asarray(traj.positions, float), np.asarray(traj.velocities, float), np.asarray(traj.accelerations, float), dt)

    @classmethod
    def cat(cls, chunks) -> Chunk:
        cs = [c for c in chunks if len(c)]
        return cls(*(np.concatenate([getattr(c, f) for c in cs]) for f in ("q", "qd", "qdd", "dt")))


class BlendError(Exception):
    """The blend failed; ``reason`` is ``radius`` (larger than a segment), ``unreachable``, ``limit``, ``collision``."""

    def __init__(self, message: str, reason: str, segment: int | None = None):
        super().__init__(message)
        self.message = message
        self.reason = reason
        self.segment = segment  # 0: the first trajectory (A), 1: the second (B)


@dataclass(frozen=True)
class BlendContext:
    """What the blender needs of the robot: the model, group, full base configuration, limits, IK."""

    pm: object
    group: str
    base: np.ndarray  # full configuration: the joints outside the group
    tj: object  # ik.TipJacobian of the blend link (the group's solver tip)
    joint_limits: object  # pilz.limits.JointLimitsPilz
    max_trans_vel: float
    max_trans_acc: float
    validity: object | None = None

    def full(self, Q: np.ndarray) -> np.ndarray:
        idx = self.pm.group(self.group).indices
        F = np.repeat(self.base[None], len(Q), axis=0)
        F[:, idx] = Q
        return F

    def tip_poses(self, Q: np.ndarray) -> np.ndarray:
        return self.tj.pose_and_jacobian(self.full(Q))[0]


def intersection_indices(PA: np.ndarray, PB: np.ndarray, center: np.ndarray, r: float) -> tuple[int, int]:
    """``(i1, i2)`` of ``searchIntersectionPoints`` (BlendError ``radius`` when none)."""
    dA = np.linalg.norm(PA - center, axis=1)
    dB = np.linalg.norm(PB - center, axis=1)
    hitA = np.flatnonzero((dA[1:] <= r) & (dA[:-1] >= r)) + 1
    if not len(hitA):
        raise BlendError(
            f"blend radius {r:g} m is larger than the segment before it (its start is {dA[0]:.4g} m from the blend point)",
            "radius",
            0,
        )
    hitB = np.flatnonzero((dB[:-1] <= r) & (dB[1:] >= r))
    if not len(hitB):
        raise BlendError(
            f"blend radius {r:g} m is larger than the segment after it (its goal is {dB[-1]:.4g} m from the blend point)",
            "radius",
            1,
        )
    return int(hitA[-1]), int(hitB[0])


def _slerp(R1: np.ndarray, R2: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    r1, r2 = Rotation.from_matrix(R1), Rotation.from_matrix(R2)
    rv = (r1.inv() * r2).as_rotvec()  # shortest arc, as Eigen's slerp
    return (r1 * Rotation.from_rotvec(rv * alpha[:, None])).as_matrix()


def blend_window(nA: int, i1: int, i2: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(ia, ib, alpha)`` of the window's samples (``determineTrajectoryAlignment``)."""
    align = nA - i2 - 1 if nA - i1 > i2 + 1 else i1
    n = i2 + align - i1 + 1
    k = np.arange(n)
    ia = np.minimum(i1 + k, nA - 1)
    ib = np.where(i1 + k > align, i1 + k - align, 0)
    s = (k + 1) / n
    return ia, ib, 6 * s**5 - 15 * s**4 + 10 * s**3


def blend_poses(TA: np.ndarray, TB: np.ndarray, i1: int, i2: int) -> np.ndarray:
    """The ``(n, 4, 4)`` Cartesian blend window (``blendTrajectoryCartesian``)."""
    ia, ib, alpha = blend_window(len(TA), i1, i2)
    P1, P2 = TA[ia, :3, 3], TB[ib, :3, 3]
    out = np.repeat(np.eye(4)[None], len(ia), axis=0)
    out[:, :3, 3] = P1 + alpha[:, None] * (P2 - P1)
    out[:, :3, :3] = _slerp(TA[ia, :3, :3], TB[ib, :3, :3], alpha)
    return out


def blend(ctx: BlendContext, A: Chunk, B: Chunk, radius: float, sampling_time: float) -> tuple[Chunk, Chunk, Chunk]:
    """Blend ``A`` into ``B`` with ``radius``: ``(A's head, the blend, B's tail)``.

    Raises:
        BlendError: radius larger than a segment; a blend pose without IK solution; a joint
            limit, the Cartesian speed limit or a collision in the blend.
    """
    from setup_assist.runtime.pilz.generators import _ik_from_seed

    pm, g = ctx.pm, ctx.pm.group(ctx.group)
    TA, TB = ctx.tip_poses(A.q), ctx.tip_poses(B.q)
    center = TA[-1, :3, 3]
    i1, i2 = intersection_indices(TA[:, :3, 3], TB[:, :3, 3], center, radius)
    window = blend_poses(TA, TB, i1, i2)
    ia, ib, alpha = blend_window(len(TA), i1, i2)
    seeds = A.q[ia] + alpha[:, None] * (B.q[ib] - A.q[ia])  # joint-space blend: IK starts there
    jl = ctx.joint_limits
    prev = ctx.full(A.q[i1 - 1 : i1])[0]
    v_last = A.qd[i1 - 1].copy()
    dt = float(sampling_time)
    rows, vels, accs = [], [], []
    for k, T in enumerate(window):
        rq = _ik_from_seed(ctx.tj, pm, ctx.group, T, ctx.full(seeds[k : k + 1])[0], ctx.validity)
        if rq is None:
            raise BlendError(
                f"no {'collision-free ' if ctx.validity is not None else ''}IK solution for blend sample {k} at "
                f"({', '.join(f'{x:.3f}' for x in T[:3, 3])})",
                "unreachable",
            )
        qk = rq[g.indices]
        vel = (qk - prev[g.indices]) / dt
        acc = (vel - v_last) / dt  # Pilz: / (dt_current + dt_last) * 2
        bad = np.flatnonzero(np.abs(vel) > jl.velocity * (1 + 1e-9))
        what, lim = "velocity", jl.velocity
        if not len(bad):
            lim = np.where(np.abs(v_last) <= np.abs(vel), jl.acceleration, jl.deceleration)
            bad = np.flatnonzero(np.abs(acc) > lim * (1 + 1e-9))
            what = "acceleration"
        if len(bad):
            i = int(bad[0])
            val = vel[i] if what == "velocity" else acc[i]
            raise BlendError(
                f"joint {what} limit of {g.variables[i]} violated in the blend (sample {k}): {abs(val):.4g} > {lim[i]:.4g}; "
                "lower the scaling factors or the blend radius",
                "limit",
            )
        if ctx.validity is not None:
            seg = densify(np.stack([prev[g.indices], qk]), 0.01)
            bad_i = ctx.validity.first_invalid(ctx.full(seg))
            if bad_i >= 0:
                raise BlendError(
                    f"the blend collides (sample {k}): {ctx.validity.explain(ctx.full(seg[bad_i : bad_i + 1])[0])}",
                    "collision",
                )
        rows.append(qk)
        vels.append(vel)
        accs.append(acc)
        v_last = vel
        prev = rq
    Q = np.array(rows)
    P = ctx.tip_poses(np.concatenate([A.q[i1 - 1 : i1], Q, B.q[i2 + 1 : i2 + 2]]))[:, :3, 3]
    speed = np.linalg.norm(np.diff(P, axis=0), axis=1) / dt
    if speed.max(initial=0.0) > ctx.max_trans_vel * (1 + 1e-6):
        raise BlendError(
            f"the tip would move at {speed.max():.4g} m/s in the blend, above max_trans_vel {ctx.max_trans_vel:g} m/s "
            "of pilz_cartesian_limits.yaml; lower the velocity scaling or the blend radius",
            "limit",
        )
    acc = np.linalg.norm(np.diff(P, n=2, axis=0), axis=1) / dt**2
    if acc.max(initial=0.0) > ctx.max_trans_acc * (1 + 1e-6):
        raise BlendError(
            f"the tip would accelerate at {acc.max():.4g} m/s^2 in the blend, above max_trans_acc {ctx.max_trans_acc:g} m/s^2 "
            "of pilz_cartesian_limits.yaml; lower the acceleration scaling or the blend radius",
            "limit",
        )
    head = A.slice(0, i1)
    mid = Chunk(Q, np.array(vels), np.array(accs), np.full(len(Q), dt))
    tail = B.slice(i2 + 1)
    if len(tail):
        tail = Chunk(tail.q, tail.qd, tail.qdd, np.concatenate([[dt], tail.dt[1:]]))
    return head, mid, tail
