"""Independent checks of timed trajectories, from the sampled points alone (finite differences, FK).

Divided differences of positions are weighted averages of the true derivative, so a trajectory
within its limits has first differences within the velocity limit and second divided differences
within the acceleration limit: these checks cannot be passed by a trajectory that violates them
between samples by more than the sampling hides.
"""

from __future__ import annotations

import numpy as np


def fd_velocity(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.diff(q, axis=0) / np.diff(t)[:, None]


def fd_acceleration(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    v = fd_velocity(t, q)
    dt = np.diff(t)
    return np.diff(v, axis=0) / (0.5 * (dt[1:] + dt[:-1]))[:, None]


def assert_joint_limits(traj, vmax, amax, *, rtol=1e-6, atol=1e-9):
    """Velocity and acceleration within limits, reported and by finite differences."""
    t, q = traj.time_from_start, traj.positions
    vmax, amax = np.asarray(vmax, float), np.asarray(amax, float)
    assert np.all(np.diff(t) > 0), "time_from_start must increase"
    v = fd_velocity(t, q)
    assert np.all(np.abs(v) <= vmax * (1 + rtol) + atol), np.max(np.abs(v) / vmax)
    a = fd_acceleration(t, q)
    assert np.all(np.abs(a) <= amax * (1 + rtol) + atol), np.max(np.abs(a) / amax)
    assert np.all(np.abs(traj.velocities) <= vmax * (1 + rtol) + atol)
    assert np.all(np.abs(traj.accelerations) <= amax * (1 + rtol) + atol)


def tcp_positions(pm, group, traj, tip=None):
    """Tip positions at every point of ``traj`` (the other joints at the default configuration)."""
    g = pm.group(group)
    Q = np.repeat(pm.model.default_configuration()[None], len(traj.positions), axis=0)
    Q[:, g.indices] = traj.positions
    T = pm.kin.forward(Q)
    return T[:, pm.model.link_index(tip or g.tip_link), :3, 3]


def assert_tcp_limits(pm, group, traj, vmax, amax, *, tip=None, vtol=5e-3, atol=0.05):
    """TCP speed and path acceleration within the Cartesian limits.

    Speed: chord length / time between samples. Acceleration: second divided difference of the
    arc length travelled (Pilz's ``max_trans_acc`` bounds the acceleration *along* the path; on
    an arc the centripetal part comes on top, as in Pilz).
    """
    P = tcp_positions(pm, group, traj, tip)
    t = traj.time_from_start
    chord = np.linalg.norm(np.diff(P, axis=0), axis=1)
    speed = chord / np.diff(t)
    assert speed.max() <= vmax + vtol, (speed.max(), vmax)
    s = np.concatenate([[0.0], np.cumsum(chord)])
    acc = np.abs(fd_acceleration(t, s[:, None]))[:, 0]
    assert acc.max() <= amax + atol, (acc.max(), amax)
    return speed.max(), acc.max()
