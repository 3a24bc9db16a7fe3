"""Trapezoidal velocity profiles, as Pilz's ``VelocityProfileATrap`` (asymmetric: own deceleration).

A profile moves a scalar from ``p0`` to ``p1`` at rest at both ends in three phases: constant
acceleration ``a`` for ``t1``, constant velocity for ``t2``, constant deceleration ``d`` for ``t3``
(triangular when the distance is too short to reach the velocity limit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trapezoid:
    """One trapezoidal profile (all magnitudes ≥ 0; ``sign`` is the direction of motion)."""

    p0: float
    distance: float
    sign: float
    t1: float
    t2: float
    t3: float
    vpeak: float

    @property
    def duration(self) -> float:
        return self.t1 + self.t2 + self.t3

    @classmethod
    def fastest(cls, p0: float, p1: float, vmax: float, amax: float, dmax: float) -> Trapezoid:
        """The time-optimal profile under ``|v| ≤ vmax``, acceleration ``amax``, deceleration ``dmax``."""
        D = abs(p1 - p0)
        sign = 1.0 if p1 >= p0 else -1.0
        if D <= 0.0:
            return cls(p0, 0.0, sign, 0.0, 0.0, 0.0, 0.0)
        v = math.sqrt(2.0 * D * amax * dmax / (amax + dmax))
        if v <= vmax:
            return cls(p0, D, sign, v / amax, 0.0, v / dmax, v)
        t1, t3 = vmax / amax, vmax / dmax
        t2 = (D - 0.5 * vmax * t1 - 0.5 * vmax * t3) / vmax
        return cls(p0, D, sign, t1, max(t2, 0.0), t3, vmax)

    @classmethod
    def with_durations(cls, p0: float, p1: float, t1: float, t2: float, t3: float) -> Trapezoid:
        """The profile over ``p0 → p1`` with given phase durations (Pilz's full synchronization)."""
        D = abs(p1 - p0)
        sign = 1.0 if p1 >= p0 else -1.0
        denom = 0.5 * t1 + t2 + 0.5 * t3
        v = D / denom if denom > 0 else 0.0
        return cls(p0, D, sign, t1, t2, t3, v)

    @property
    def acceleration(self) -> float:
        return self.vpeak / self.t1 if self.t1 > 0 else 0.0

    @property
    def deceleration(self) -> float:
        return self.vpeak / self.t3 if self.t3 > 0 else 0.0

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t`` (clamped to [0, duration])."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        a, d, v = self.acceleration, self.deceleration, self.vpeak
        s = np.empty_like(t)
        sd = np.empty_like(t)
        sdd = np.empty_like(t)
        p1 = t <= self.t1
        p2 = (~p1) & (t <= self.t1 + self.t2)
        p3 = ~(p1 | p2)
        s[p1] = 0.5 * a * t[p1] ** 2
        sd[p1] = a * t[p1]
        sdd[p1] = a
        s1 = 0.5 * a * self.t1**2
        s[p2] = s1 + v * (t[p2] - self.t1)
        sd[p2] = v
        sdd[p2] = 0.0
        tau = t[p3] - self.t1 - self.t2
        s2 = s1 + v * self.t2
        s[p3] = s2 + v * tau - 0.5 * d * tau**2
        sd[p3] = v - d * tau
        sdd[p3] = -d
        if self.distance > 0:
            s = np.minimum(s, self.distance)
        sd = np.maximum(sd, 0.0)
        return self.p0 + self.sign * s, self.sign * sd, self.sign * sdd


def sample_times(duration: float, dt: float) -> np.ndarray:
    """Pilz's sample times: 0, dt, 2dt, ... below ``duration``, then ``duration``."""
    n = int(math.floor((duration - 1e-5) / dt)) + 1 if duration > 1e-5 else 0
    t = np.arange(max(n, 0)) * dt
    return np.append(t[t < duration - 1e-5], duration)
