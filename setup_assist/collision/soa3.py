"""3x3 algebra on structure-of-arrays stacks, and the oriented-box separating-axis test.

A matrix is ``(3, 3, ...)`` and a vector ``(3, ...)``: the stacked axis is last, so numpy streams
over long contiguous vectors. Every operation is elementwise per stacked item, so a result never
depends on how many items are stacked together (the engine relies on this when it slices a batch).
"""

from __future__ import annotations

import numpy as np


def mat_mat(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` for stacks ``(3, 3, ...)``."""
    return np.einsum("ij...,jk...->ik...", A, B)


def matT_mat(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^T @ B`` for stacks ``(3, 3, ...)``."""
    return np.einsum("ji...,jk...->ik...", A, B)


def mat_vec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A @ v`` for a stack ``(3, 3, ...)`` and ``(3, ...)`` (broadcasting)."""
    return np.stack([A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2] for i in range(3)])


def matT_vec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A^T @ v`` for a stack ``(3, 3, ...)`` and ``(3, ...)``."""
    return np.einsum("ji...,j...->i...", A, v)


def obb_separated(
    RA: np.ndarray,
    cA: np.ndarray,
    eA: np.ndarray,
    RB: np.ndarray,
    cB: np.ndarray,
    eB: np.ndarray,
) -> np.ndarray:
    """Separating-axis test for ``m`` pairs of oriented boxes (Gottschalk's 15 axes).

    Args:
        RA: ``(3, 3, m)`` box A axes (columns) in the world.
        cA: ``(3, m)`` box A centres.
        eA: ``(3, m)`` box A half extents.
        RB: Box B axes.
        cB: Box B centres.
        eB: Box B half extents.

    Returns:
        ``(m,) bool``: True where an axis proves the boxes apart.
    """
    Rm = matT_mat(RA, RB)  # B's axes in A's frame
    tt = matT_vec(RA, cB - cA)  # B's centre in A's frame
    AR = np.abs(Rm) + 1e-9  # robustness slack (Ericson): only ever makes the test more conservative
    sep = np.zeros(tt.shape[1], dtype=bool)
    for i in range(3):  # A's face axes
        sep |= np.abs(tt[i]) > eA[i] + AR[i, 0] * eB[0] + AR[i, 1] * eB[1] + AR[i, 2] * eB[2]
    for j in range(3):  # B's face axes
        proj = tt[0] * Rm[0, j] + tt[1] * Rm[1, j] + tt[2] * Rm[2, j]
        sep |= np.abs(proj) > eA[0] * AR[0, j] + eA[1] * AR[1, j] + eA[2] * AR[2, j] + eB[j]
    rest = np.flatnonzero(~sep)
    if len(rest) == 0:
        return sep
    Rm, AR, tt, eA, eB = Rm[:, :, rest], AR[:, :, rest], tt[:, rest], eA[:, rest], eB[:, rest]
    out = np.zeros(len(rest), dtype=bool)
    for i in range(3):  # the 9 edge-edge axes a_i x b_j
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            lhs = np.abs(tt[i2] * Rm[i1, j] - tt[i1] * Rm[i2, j])
            rhs = eA[i1] * AR[i2, j] + eA[i2] * AR[i1, j] + eB[j1] * AR[i, j2] + eB[j2] * AR[i, j1]
            out |= lhs > rhs
    sep[rest] = out
    return sep
