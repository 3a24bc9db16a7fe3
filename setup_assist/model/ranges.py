"""Absurd joint ranges, and the bounded windows sampling and planning use inside them.

A revolute joint with limits of ±1e5 rad is a continuous joint in disguise (or a unit mistake);
sampling uniformly over it and planning across it makes paths of 1e5 rad whose time
parameterization and dense re-check need millions of states. Such ranges are reported
(``absurd-joint-range``), and inside them random configurations are drawn, and planners search,
in a window of :data:`WINDOW_HALF_WIDTH` around the joint's zero (or around the start and goal).
Every configuration in a window is within the joint's limits, so nothing that is valid for
MoveIt is made invalid; only the part of the range that is searched shrinks.
"""

from __future__ import annotations

import math

import numpy as np

#: Widest joint range [rad or m] taken as meant: ±4 turns for a revolute joint, 50 m for a prismatic one.
ABSURD_RANGE = 50.0
#: Half width of the sampling / planning window inside an absurd range [rad or m]: half a turn
#: each way, so random configurations span one turn, as for a joint of ±π.
WINDOW_HALF_WIDTH = math.pi


def is_absurd(lower: float, upper: float) -> bool:
    """Whether a finite range ``[lower, upper]`` is wider than :data:`ABSURD_RANGE`."""
    return math.isfinite(lower) and math.isfinite(upper) and upper - lower > ABSURD_RANGE


def sampling_bounds(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` with each absurd range cut to the window around 0 (clipped into the range)."""
    lo = np.asarray(lo, dtype=float).copy()
    hi = np.asarray(hi, dtype=float).copy()
    wide = np.isfinite(lo) & np.isfinite(hi) & (hi - lo > ABSURD_RANGE)
    c = np.clip(0.0, lo, hi)
    lo[wide] = np.maximum(lo, c - WINDOW_HALF_WIDTH)[wide]
    hi[wide] = np.minimum(hi, c + WINDOW_HALF_WIDTH)[wide]
    return lo, hi


def planning_bounds(lo: np.ndarray, hi: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` with each absurd range cut to the span of ``a`` and ``b`` plus the window on each side."""
    lo = np.asarray(lo, dtype=float).copy()
    hi = np.asarray(hi, dtype=float).copy()
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    wide = np.isfinite(lo) & np.isfinite(hi) & (hi - lo > ABSURD_RANGE)
    lo[wide] = np.maximum(lo, np.minimum(a, b) - WINDOW_HALF_WIDTH)[wide]
    hi[wide] = np.minimum(hi, np.maximum(a, b) + WINDOW_HALF_WIDTH)[wide]
    return lo, hi
