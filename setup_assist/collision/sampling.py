"""Reproducible uniform configuration sampling, as MoveIt samples for the collision matrix.

Active joints are uniform within their bounds (soft ∩ hard; continuous joints in [-π, π]);
mimic joints are derived by the kinematics. Every batch has its own generator derived from
``(seed, phase, index)`` with :class:`numpy.random.SeedSequence`, so a batch's samples never
depend on how many processes run or in which order batches finish.
"""

from __future__ import annotations

import numpy as np

#: ``phase`` values of :func:`sample_batch`.
PHASE_ALWAYS = 0
PHASE_MAIN = 1


def batch_rng(seed: int, phase: int, index: int) -> np.random.Generator:
    """The generator of batch ``index`` of ``phase`` for ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(phase), int(index))))


def sample_batch(bounds: np.ndarray, n: int, seed: int, phase: int, index: int) -> np.ndarray:
    """``(n, n_dof) float``: ``n`` uniform configurations within ``bounds`` ``(n_dof, 2)``."""
    b = np.asarray(bounds, dtype=np.float64).reshape(-1, 2)
    u = batch_rng(seed, phase, index).random((int(n), len(b)))
    return b[:, 0] + (b[:, 1] - b[:, 0]) * u


def uniform_samples(bounds: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, n_dof)`` uniform configurations from a caller's generator (for other stages)."""
    b = np.asarray(bounds, dtype=np.float64).reshape(-1, 2)
    return b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((int(n), len(b)))
