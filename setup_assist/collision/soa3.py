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
    tol: np.ndarray | None = None,
) -> np.ndarray:
    """Separating-axis test for ``m`` pairs of oriented boxes (Gottschalk's 15 axes).

    Args:
        RA: ``(3, 3, m)`` box A axes (columns) in the world.
        cA: ``(3, m)`` box A centres.
        eA: ``(3, m)`` box A half extents.
        RB: Box B axes.
        cB: Box B centres.
        eB: Box B half extents.
        tol: ``(m,)`` added to the right-hand side of every axis (a rounding allowance: the
            test is then conservative by at least ``tol``); None: none.

    Returns:
        ``(m,) bool``: True where an axis proves the boxes apart.
    """
    Rm = matT_mat(RA, RB)  # B's axes in A's frame
    tt = matT_vec(RA, cB - cA)  # B's centre in A's frame
    AR = np.abs(Rm) + 1e-9  # robustness slack (Ericson): only ever makes the test more conservative
    if tol is not None:
        # A's box grown by tol covers the 6 face axes (a rotation's column has L1 norm >= 1);
        # the edge axes, whose length may vanish, add tol explicitly below
        eA = eA + tol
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
    tr = None if tol is None else tol[rest]
    out = np.zeros(len(rest), dtype=bool)
    for i in range(3):  # the 9 edge-edge axes a_i x b_j
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            lhs = np.abs(tt[i2] * Rm[i1, j] - tt[i1] * Rm[i2, j])
            rhs = eA[i1] * AR[i2, j] + eA[i2] * AR[i1, j] + eB[j1] * AR[i, j2] + eB[j2] * AR[i, j1]
            if tr is not None:
                rhs += tr
            out |= lhs > rhs
    sep[rest] = out
    return sep


#: float32 rounding allowance of :func:`boxes_apart32`, relative to the magnitudes involved
BOX32_TOLERANCE = 5e-5


def boxes_apart32(
    Ra: np.ndarray,
    ta: np.ndarray,
    BRa: np.ndarray,
    Bta: np.ndarray,
    eA: np.ndarray,
    Rb: np.ndarray,
    tb: np.ndarray,
    BRb: np.ndarray,
    Btb: np.ndarray,
    eB: np.ndarray,
) -> np.ndarray:
    """:func:`obb_separated` in float32 for boxes given in their links' frames, never less
    conservative than the exact test.

    Args:
        Ra, ta: ``(3, 3, m)``, ``(3, m)`` poses of box A's link.
        BRa, Bta: ``(3, 3, m)``, ``(3, m)`` box A's frame in its link's frame.
        eA: ``(3, m)`` box A's half extents.
        Rb, tb, BRb, Btb, eB: The same for box B.

    Every input is taken as float32 (half the memory traffic of the test's ~200 array
    operations). Each axis' right-hand side gets ``tau = BOX32_TOLERANCE * M``, where ``M`` is
    the L1 size of what the test combines (both box centres, their offsets from the link
    origins, their half extents): every compared quantity is a short sum of products of these,
    whose float32 rounding (inputs included) an error count bounds by ~170 ulp of ``M`` (2e-5 M;
    ``tests/collision/test_box32.py`` still passes with an allowance of 1e-6 M), so a cell is
    cleared only where the exact test clears it by more than the rounding.

    Returns:
        ``(m,) bool``: True where an axis proves the boxes apart.
    """
    f = np.float32
    Ra, Rb = np.asarray(Ra, f), np.asarray(Rb, f)
    Bta, Btb = np.asarray(Bta, f), np.asarray(Btb, f)
    eA, eB = np.asarray(eA, f), np.asarray(eB, f)
    RA = mat_mat(Ra, np.asarray(BRa, f))
    RB = mat_mat(Rb, np.asarray(BRb, f))
    cA = mat_vec(Ra, Bta) + np.asarray(ta, f)
    cB = mat_vec(Rb, Btb) + np.asarray(tb, f)
    mag = np.abs(cA).sum(0)
    for x in (cB, Bta, Btb):
        mag += np.abs(x).sum(0)
    mag += eA.sum(0)  # half extents are >= 0
    mag += eB.sum(0)
    return obb_separated(RA, cA, eA, RB, cB, eB, mag * f(BOX32_TOLERANCE))
