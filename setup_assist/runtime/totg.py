"""Time-optimal trajectory generation (Kunz & Stilman 2012), MoveIt's default time parameterization.

What MoveIt's ``TimeOptimalTrajectoryGeneration`` does, in numpy:

1. drop waypoints where no joint moved more than ``min_angle_change`` (0.001) from the last kept
   one (the input's last point is always kept);
2. build the path: straight segments between waypoints, with a circular blend at each interior
   waypoint, between the midpoints of the adjacent segments, that deviates at most
   ``path_tolerance`` (0.1) from the waypoint (a 180° turn is refused, as MoveIt refuses it);
3. find the time-optimal path velocity ``ṡ(s)`` under ``|q'(s) ṡ| ≤ v`` and
   ``|q'(s) s̈ + q''(s) ṡ²| ≤ a`` (per joint): the maximum-velocity curve from the velocity and
   acceleration limits, then a forward pass at maximum path acceleration and a backward pass at
   maximum path deceleration, on a fine grid of the path parameter that contains every segment
   boundary (the phase-plane integration of the paper, with the switching points found as the
   grid points where the passes meet the maximum-velocity curve);
4. resample every ``resample_dt`` (0.1 s) and at the end, with velocities ``q' ṡ`` and
   accelerations ``q' s̈ + q'' ṡ²``.

The passes enforce the limits at the grid points; the resampled trajectory is then checked at
every output sample and, if a sample exceeds a limit by rounding, uniformly slowed down
(``t → k·t``) so every output point is within the limits.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.runtime.timing import JointTrajectory, check_state_count, scaled_limits

log = logging.getLogger(__name__)

#: MoveIt's defaults (``AddTimeOptimalParameterization``: path_tolerance, resample_dt, min_angle_change).
PATH_TOLERANCE = 0.1
RESAMPLE_DT = 0.1
MIN_ANGLE_CHANGE = 0.001


@dataclass(frozen=True)
class _Seg:
    """One path segment: linear (``radius`` 0) or circular; ``start`` is its arc-length offset."""

    start: float
    length: float
    a: np.ndarray  # linear: start config; circular: center
    b: np.ndarray  # linear: unit direction; circular: x axis
    c: np.ndarray | None = None  # circular: y axis
    radius: float = 0.0


class BlendedPath:
    """MoveIt's TOTG path: straight segments joined by circular blends (arc-length parameter)."""

    def __init__(self, points: np.ndarray, max_deviation: float):
        if len(points) < 2:
            raise PlanningError("a path needs at least 2 waypoints")
        if not (max_deviation > 0):
            raise PlanningError(f"path tolerance must be > 0, got {max_deviation}")
        segs: list[_Seg] = []
        pos = 0.0
        cur = points[0]

        def add_line(p0: np.ndarray, p1: np.ndarray) -> None:
            nonlocal pos
            L = float(np.linalg.norm(p1 - p0))
            if L > 1e-6:
                segs.append(_Seg(pos, L, p0.copy(), (p1 - p0) / L))
                pos += L

        for i in range(1, len(points)):
            w1, w2 = points[i - 1], points[i]
            if i + 1 == len(points):
                add_line(cur, w2)
                break
            w3 = points[i + 1]
            vin, vout = w2 - w1, w3 - w2
            nin, nout = np.linalg.norm(vin), np.linalg.norm(vout)
            if nin > 1e-15 and nout > 1e-15 and float(vin @ vout) / (nin * nout) <= -1.0 + 1e-5:
                raise PlanningError(
                    f"the path turns back by 180 degrees at waypoint {i}, which time-optimal parameterization "
                    "(TOTG) does not support"
                )
            blend = _blend(0.5 * (w1 + w2), w2, 0.5 * (w2 + w3), max_deviation)
            if blend is None:
                add_line(cur, w2)
                cur = w2
                continue
            center, x, y, r, ang = blend
            p_in = center + r * x
            add_line(cur, p_in)
            segs.append(_Seg(pos, r * ang, center, x, y, r))
            pos += r * ang
            cur = center + r * (x * np.cos(ang) + y * np.sin(ang))
        if not segs:
            raise PlanningError("the path has no length")
        self.segments = segs
        self.length = pos
        self.starts = np.array([s.start for s in segs])

    def _locate(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.segments) - 1)

    def evaluate(self, s: np.ndarray, seg_idx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q', q'')`` at arc lengths ``s`` (``(m,)``), each ``(m, n)``."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        idx = self._locate(s) if seg_idx is None else seg_idx
        n = len(self.segments[0].a)
        q = np.empty((len(s), n))
        d1 = np.empty((len(s), n))
        d2 = np.zeros((len(s), n))
        for k in np.unique(idx):
            m = idx == k
            sg = self.segments[k]
            u = np.clip(s[m] - sg.start, 0.0, sg.length)[:, None]
            if sg.radius == 0.0:
                q[m] = sg.a + sg.b * u
                d1[m] = sg.b
            else:
                th = u / sg.radius
                c, si = np.cos(th), np.sin(th)
                q[m] = sg.a + sg.radius * (sg.b * c + sg.c * si)
                d1[m] = -sg.b * si + sg.c * c
                d2[m] = -(sg.b * c + sg.c * si) / sg.radius
        return q, d1, d2

    def boundaries(self) -> np.ndarray:
        return np.append(self.starts, self.length)


def _blend(start, inter, end, max_dev):
    """Circular blend as MoveIt's CircularPathSegment; None when degenerate (collinear, too short)."""
    if np.linalg.norm(inter - start) < 1e-6 or np.linalg.norm(end - inter) < 1e-6:
        return None
    d_in = (inter - start) / np.linalg.norm(inter - start)
    d_out = (end - inter) / np.linalg.norm(end - inter)
    cosang = float(d_in @ d_out)
    if cosang > 0.999999 or cosang < -0.999999:
        return None
    ang = float(np.arccos(cosang))
    dist = min(float(np.linalg.norm(start - inter)), float(np.linalg.norm(end - inter)))
    dist = min(dist, max_dev * np.sin(0.5 * ang) / (1.0 - np.cos(0.5 * ang)))
    r = dist / np.tan(0.5 * ang)
    center = inter + (d_out - d_in) / np.linalg.norm(d_out - d_in) * r / np.cos(0.5 * ang)
    x = inter - dist * d_in - center
    x /= np.linalg.norm(x)
    return center, x, d_in, r, ang


def _diverse_points(points: np.ndarray, min_change: float) -> np.ndarray:
    kept = [points[0]]
    for i in range(1, len(points)):
        if np.any(np.abs(points[i] - kept[-1]) > min_change):
            kept.append(points[i])
        elif i == len(points) - 1:
            kept[-1] = points[i]
    return np.array(kept)


def _path_bounds(d1: np.ndarray, d2: np.ndarray, vmax: np.ndarray, amax: np.ndarray):
    """Per grid point: max ṡ² (maximum-velocity curve), and the s̈ bound coefficients.

    For each joint with ``p = |q'| > 0``: ``-α - β x ≤ s̈ ≤ α - β x`` with ``x = ṡ²``,
    ``α = a/p``, ``β = q'' sign(q')/p``.
    """
    p = np.abs(d1)
    moving = p > 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        xv = np.where(moving, (vmax / np.where(moving, p, 1.0)) ** 2, np.inf).min(axis=1)
        alpha = np.where(moving, amax / np.where(moving, p, 1.0), np.inf)
        beta = np.where(moving, d2 * np.sign(d1) / np.where(moving, p, 1.0), 0.0)
        # joints with q' = 0: |q''| x ≤ a
        xa0 = np.where(~moving & (np.abs(d2) > 1e-12), amax / np.abs(d2), np.inf).min(axis=1)
        # pairs (i, j): lower_i(x) ≤ upper_j(x)  ⇔  (β_j − β_i) x ≤ α_i + α_j (only where the path bends)
        xa = np.full(len(d1), np.inf)
        bent = np.flatnonzero(np.any(beta != 0.0, axis=1))
        if len(bent):
            b, al = beta[bent], alpha[bent]
            db = b[:, None, :] - b[:, :, None]  # [k, i, j] = β_j − β_i
            sa = al[:, :, None] + al[:, None, :]
            xa[bent] = np.where(db > 1e-12, sa / np.where(db > 1e-12, db, 1.0), np.inf).min(axis=(1, 2))
    return np.minimum(np.minimum(xv, xa0), xa), alpha, beta


def totg(
    waypoints: np.ndarray,
    joint_names: tuple[str, ...],
    max_velocity: np.ndarray,
    max_acceleration: np.ndarray,
    *,
    velocity_scaling: float = 1.0,
    acceleration_scaling: float = 1.0,
    path_tolerance: float = PATH_TOLERANCE,
    resample_dt: float = RESAMPLE_DT,
    min_angle_change: float = MIN_ANGLE_CHANGE,
    grid_step: float = 1e-3,
) -> JointTrajectory:
    """Time-parameterize ``waypoints`` like MoveIt's TOTG; starts and ends at rest.

    Args:
        waypoints: ``(m, n)`` joint path (m ≥ 1).
        joint_names: Names of the ``n`` columns.
        max_velocity: ``(n,)`` limits before scaling (> 0).
        max_acceleration: ``(n,)`` limits before scaling (> 0; NaN refused as MoveIt refuses it).
        velocity_scaling: Factor in (0, 1].
        acceleration_scaling: Factor in (0, 1].
        path_tolerance: Largest deviation of a blend from its waypoint.
        resample_dt: Output sample period [s].
        min_angle_change: Waypoints closer than this (every joint) are dropped.
        grid_step: Path-parameter grid step of the phase-plane passes (arc length).

    Raises:
        PlanningError: missing/non-positive limits, a 180° turn, bad scaling.
    """
    w = np.asarray(waypoints, dtype=float)
    vmax, amax = scaled_limits(
        joint_names, max_velocity, max_acceleration, velocity_scaling, acceleration_scaling, "TOTG"
    )
    if not (resample_dt > 0):
        raise PlanningError(f"resample_dt must be > 0, got {resample_dt}")
    n = w.shape[1] if w.ndim == 2 else 0
    pts = _diverse_points(w, min_angle_change) if len(w) else w
    if len(pts) < 2:
        z = np.zeros((1, n))
        return JointTrajectory(tuple(joint_names), np.zeros(1), w[:1].copy(), z, z.copy())
    path = BlendedPath(pts, path_tolerance)
    L = path.length
    # grid: uniform, plus every segment boundary (approached from both sides)
    check_state_count(L / grid_step, "time-parameterization grid")
    k = max(50, int(np.ceil(L / grid_step)))
    s = np.unique(np.concatenate([np.linspace(0.0, L, k + 1), path.boundaries()]))
    seg_idx = np.minimum(path._locate(s), len(path.segments) - 1)
    # interval i = [s_i, s_i+1] lies on segment seg_idx[i]; its end point is evaluated on that
    # segment too (a boundary belongs to both: the curvature jumps there)
    seg_prev = np.concatenate([[seg_idx[0]], seg_idx[:-1]])
    _, d1, d2 = path.evaluate(s, seg_idx)
    _, d1p, d2p = path.evaluate(s, seg_prev)
    mvc_a, al_a, be_a = _path_bounds(d1, d2, vmax, amax)
    mvc_b, al_b, be_b = _path_bounds(d1p, d2p, vmax, amax)
    mvc = np.minimum(mvc_a, mvc_b)
    ds = np.diff(s)
    m = len(s)
    bidx = np.searchsorted(s, path.boundaries())
    fw = np.empty(m)
    bw = np.empty(m)
    fw[0] = 0.0
    bw[-1] = 0.0
    # forward pass: maximum path acceleration, bounds at each interval's start
    for k, sg in enumerate(path.segments):
        i0, i1 = int(bidx[k]), int(bidx[k + 1])
        if sg.radius == 0.0:  # straight: the bound does not depend on ṡ, so the pass is a running minimum
            U = float(np.min(al_a[i0]))
            ss = s[i0 : i1 + 1]
            cap = np.minimum.accumulate(
                np.concatenate([[fw[i0] - 2 * U * ss[0]], mvc[i0 + 1 : i1 + 1] - 2 * U * ss[1:]])
            )
            fw[i0 + 1 : i1 + 1] = np.minimum(2 * U * ss[1:] + cap[1:], mvc[i0 + 1 : i1 + 1])
            continue
        AL, BE, DS, MV = al_a[i0:i1].tolist(), be_a[i0:i1].tolist(), ds[i0:i1].tolist(), mvc[i0 + 1 : i1 + 1].tolist()
        xi = float(fw[i0])
        for k2 in range(i1 - i0):
            al, be = AL[k2], BE[k2]
            up = min([a_ - b_ * xi for a_, b_ in zip(al, be)])
            lo = max([-a_ - b_ * xi for a_, b_ in zip(al, be)])
            xi = min(max(xi + 2.0 * DS[k2] * (up if up >= lo else 0.0), 0.0), MV[k2])
            fw[i0 + k2 + 1] = xi
    # backward pass: maximum path deceleration, bounds at each interval's end
    for k in range(len(path.segments) - 1, -1, -1):
        sg = path.segments[k]
        i0, i1 = int(bidx[k]), int(bidx[k + 1])
        if sg.radius == 0.0:
            D = float(np.min(al_b[i1]))
            ss = s[i0 : i1 + 1]
            tail = np.concatenate([mvc[i0:i1] + 2 * D * ss[:-1], [bw[i1] + 2 * D * ss[-1]]])
            cap = np.minimum.accumulate(tail[::-1])[::-1]
            bw[i0:i1] = np.minimum(cap[:-1] - 2 * D * ss[:-1], mvc[i0:i1])
            continue
        AL, BE, DS, MV = (
            al_b[i0 + 1 : i1 + 1].tolist(),
            be_b[i0 + 1 : i1 + 1].tolist(),
            ds[i0:i1].tolist(),
            mvc[i0:i1].tolist(),
        )
        xi = float(bw[i1])
        for k2 in range(i1 - i0 - 1, -1, -1):
            al, be = AL[k2], BE[k2]
            lo = max([-a_ - b_ * xi for a_, b_ in zip(al, be)])
            up = min([a_ - b_ * xi for a_, b_ in zip(al, be)])
            xi = min(max(xi - 2.0 * DS[k2] * (lo if lo <= up else 0.0), 0.0), MV[k2])
            bw[i0 + k2] = xi
    x = np.minimum(fw, bw)
    sd = np.sqrt(np.maximum(x, 0.0))
    denom = sd[:-1] + sd[1:]
    if np.any(denom <= 0):
        raise PlanningError("time parameterization failed: the path velocity is zero inside the path (TOTG)")
    dt = 2.0 * ds / denom
    t = np.concatenate([[0.0], np.cumsum(dt)])
    sdd = (x[1:] - x[:-1]) / (2.0 * ds)
    T = float(t[-1])

    def at(tq: np.ndarray):
        tq = np.clip(tq, 0.0, T)
        i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, m - 2)
        tau = tq - t[i]
        sq = np.minimum(s[i] + sd[i] * tau + 0.5 * sdd[i] * tau * tau, s[i + 1])
        v_s = sd[i] + sdd[i] * tau
        q, q1, q2 = path.evaluate(sq, seg_idx[i])
        return q, q1 * v_s[:, None], q1 * sdd[i][:, None] + q2 * (v_s * v_s)[:, None]

    def resample(scale: float):
        Ts = T * scale
        check_state_count(Ts / resample_dt, f"trajectory ({Ts:.3g} s at {resample_dt:g} s steps)")
        cnt = int(np.ceil(Ts / resample_dt - 1e-9))
        ts = np.minimum(np.arange(cnt + 1) * resample_dt, Ts)
        if ts[-1] < Ts:
            ts = np.append(ts, Ts)
        q, v, a = at(ts / scale)
        return ts, q, v / scale, a / (scale * scale)

    # check every output sample and a dense grid; slow down uniformly if rounding exceeded a limit
    _, qd, qdd = at(np.linspace(0.0, T, max(1000, m)))
    kf = max(1.0, float(np.max(np.abs(qd) / vmax)), float(np.sqrt(np.max(np.abs(qdd) / amax))))
    ts, q, v, a = resample(kf)
    for _ in range(20):
        k2 = max(float(np.max(np.abs(v) / vmax)), float(np.sqrt(np.max(np.abs(a) / amax))))
        if k2 <= 1.0:
            break
        kf *= k2 * (1.0 + 1e-9)
        ts, q, v, a = resample(kf)
    else:
        raise PlanningError("time parameterization (TOTG) could not bring every sample within the limits")
    q[0], q[-1] = w[0], pts[-1]
    v[0] = v[-1] = 0.0
    log.debug("TOTG: %d waypoints, path length %.4f, T=%.3f s (slow-down %.6f)", len(pts), L, ts[-1], kf)

    def curve(u):
        qq, _, _ = path.evaluate(np.asarray(u, dtype=float) * L)
        return qq

    dense_q, _, _ = path.evaluate(np.linspace(0.0, L, 200))
    length = float(np.sum(np.max(np.abs(np.diff(dense_q, axis=0)), axis=1)))
    return JointTrajectory(tuple(joint_names), ts, q, v, a, curve=curve, curve_length=max(length, 1e-12))
