"""The path kinematics and the distance gradient of many points of many pairs in one call.

:func:`~.kinpath.path_forward` and :func:`~.kinpath.distance_gradient` work on one point in
plain Python floats (at one point numpy's call overhead costs more than the arithmetic). With
hundreds of points per call (many pairs' searches in lockstep, :mod:`.lockstep`) the same
arithmetic vectorises: :class:`PathTable` packs the compiled paths of many pairs into arrays,
one row per (pair, side), the moving joints right-aligned behind identity padding joints, and
:func:`forward` / :func:`gradients` evaluate every point's chain slot by slot.

Bit-identical to the one-point functions (tested on random inputs): every product and sum is
the same IEEE operation in the same order (numpy's elementwise ``multiply``/``add`` round each
operation like Python floats do, and no matrix product or reduction is used, whose blocking or
FMA could change the last bit); ``cos``/``sin`` are ``math.cos``/``math.sin`` per element (a
SIMD ``np.cos`` may differ in the last bit); a padding joint leaves the start state (identity,
``+0.0``) exactly as it is, and its gradient term goes to a column no pair reads.
"""

from __future__ import annotations

import math

import numpy as np

from setup_assist.collision.search.kinpath import _REVOLUTE, PairPath, _compile

_PAD, _REV, _PRIS = 0, 1, 2
#: Where the 9 entries of the rotation sit in a flat 3x5 ``[M0 | Ot | Oa]``.
_ROT = np.array([0, 1, 2, 5, 6, 7, 10, 11, 12])


def slots(path: PairPath) -> int:
    """Moving joints on the longer side of ``path`` (its joint slots in a :class:`PathTable`)."""
    sides = path.compiled or (_compile(path.steps1), _compile(path.steps2))
    return max(len(side[0]) for side in sides)


class PathTable:
    """The compiled paths of ``paths`` as arrays (see the module docstring).

    Attributes:
        L: Joint slots per side (the longest side of any path).
        K: Search columns of the widest path; column ``K`` is the padding joints' (never read).
        ncols: ``(n_paths,)`` columns of each path.
    """

    def __init__(self, paths: list[PairPath]):
        compiled = [p.compiled or (_compile(p.steps1), _compile(p.steps2)) for p in paths]
        n = len(paths)
        self.L = L = max([1] + [len(side[0]) for sides in compiled for side in sides])
        self.K = K = max([1] + [len(p.columns) for p in paths])
        self.ncols = np.array([len(p.columns) for p in paths], dtype=np.int64)
        rows = 2 * n
        self.kind = np.zeros((rows, L), dtype=np.int8)
        self.colpos = np.full((rows, L), K, dtype=np.int64)
        self.mult = np.zeros((rows, L))
        self.off = np.zeros((rows, L))
        self.sm = np.zeros((rows, L))  # the gradient's sign x multiplier
        self.Ot = np.zeros((rows, L, 3))
        self.Oa = np.zeros((rows, L, 3))
        self.M0 = np.tile(np.eye(3), (rows, L, 1, 1))
        self.M1 = np.zeros((rows, L, 3, 3))
        self.M2 = np.zeros((rows, L, 3, 3))
        self.E = np.zeros((rows, 3, 3))
        self.et = np.zeros((rows, 3))
        self.length = np.zeros(rows, dtype=np.int64)
        for i, (p, sides) in enumerate(zip(paths, compiled)):
            pos = {c: j for j, c in enumerate(p.columns)}
            for s, (moving, tail) in enumerate(sides):
                r = 2 * i + s
                first = L - len(moving)
                for j, (kind, col, mult, off, Ot, Oa, M0, M1, M2) in enumerate(moving):
                    jj = first + j
                    self.kind[r, jj] = _REV if kind == _REVOLUTE else _PRIS
                    self.colpos[r, jj] = pos[col]
                    self.mult[r, jj], self.off[r, jj] = mult, off
                    self.sm[r, jj] = (-1.0 if s == 0 else 1.0) * mult
                    self.Ot[r, jj], self.Oa[r, jj] = Ot, Oa
                    self.M0[r, jj] = np.reshape(M0, (3, 3))
                    self.M1[r, jj] = np.reshape(M1, (3, 3))
                    self.M2[r, jj] = np.reshape(M2, (3, 3))
                self.E[r] = np.reshape(tail[0], (3, 3))
                self.et[r] = tail[1]
                self.length[r] = len(moving)
        # for :func:`forward`: per (row, slot) the 3x5 [M0 | Ot | Oa] flat, M0..M2 flat by row * L + slot,
        # and the tail [E | et] points-last (3, 4, rows)
        self.A0 = np.concatenate([self.M0, self.Ot[..., None], self.Oa[..., None]], axis=3).reshape(rows, L, 15)
        self.M0f, self.M1f, self.M2f = (M.reshape(rows * L, 9) for M in (self.M0, self.M1, self.M2))
        self.Et = np.ascontiguousarray(np.concatenate([self.E, self.et[..., None]], axis=2).transpose(1, 2, 0))


def _rot_times(R: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``R @ B`` for ``R (3, 3, m)``, ``B (3, c, m)`` (points last), each entry ``r0 * b0 + r1 * b3 + r2 * b6``."""
    return (R[:, 0, None] * B[None, 0] + R[:, 1, None] * B[None, 1]) + R[:, 2, None] * B[None, 2]


def _map(fn, v: np.ndarray) -> np.ndarray:
    """``fn`` (``math.cos``/``math.sin``) of every element of the 1-d ``v``."""
    return np.fromiter(map(fn, v.tolist()), dtype=np.float64, count=len(v))


def forward(table: PathTable, pid: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Poses of both links (ancestor frame) and the joints' axes for points of many pairs.

    Args:
        table: The pairs' paths.
        pid: ``(n,)`` row of each point's path in ``table``.
        X: ``(n, table.K + 1)`` each point's values of its path's columns (in
            ``path.columns`` order, the rest anything finite).

    Returns:
        ``(T1, T2, Ax, Pt)``: ``(n, 4, 4)`` poses of link1 / link2, bit-identical to
        :func:`~.kinpath.path_forward`'s, and ``(L, 3, 2n)`` axis and a point on it of every
        joint slot (columns ``0..n-1`` link1's side, ``n..2n-1`` link2's; the moving joints
        right-aligned in ``L``).

    Per joint ``O Rot(a, v) = c M0 + s M1 + (1 - c) M2`` is formed for all slots at once; the
    chain then takes one stacked product per slot, ``R [b | Ot | Oa]``: the new rotation, the
    translation's increment and the joint's axis, from the same products as ``path_forward``.
    The points are the arrays' last axis (long, contiguous inner loops).
    """
    n = len(pid)
    m, L = 2 * n, table.L
    rows = np.concatenate([2 * pid, 2 * pid + 1])
    pt = np.concatenate([np.arange(n), np.arange(n)])
    # rows by chain length, longest first: at slot j the rows whose joints have begun are a prefix
    order = np.argsort(-table.length[rows], kind="stable")
    rows, pt = rows[order], pt[order]
    lengths = table.length[rows].tolist()
    kind = table.kind[rows]
    v = table.mult[rows] * X[pt[:, None], table.colpos[rows]] + table.off[rows]  # (m, L)
    G = table.A0[rows]  # (m, L, 15): [M0 | Ot | Oa] per slot, a copy
    rev = np.flatnonzero(kind.ravel() == _REV)  # (row, slot) entries of revolute joints, flat
    if len(rev):
        vr = v.ravel()[rev]
        c = _map(math.cos, vr)[:, None]
        sn = _map(math.sin, vr)[:, None]
        ti = rows[rev // L] * L + rev % L  # the same entries in the table
        rod = (c * table.M0f[ti] + sn * table.M1f[ti]) + (1.0 - c) * table.M2f[ti]
        G.reshape(m * L, 15)[rev[:, None], _ROT] = rod
    B = np.ascontiguousarray(G.reshape(m, L, 3, 5).transpose(1, 2, 3, 0))  # (L, 3, 5, m), points last
    pris = kind == _PRIS
    pris_slots = set(np.flatnonzero(pris.any(axis=0)).tolist())
    R = np.zeros((3, 3, m))
    R[0, 0] = R[1, 1] = R[2, 2] = 1.0
    t = np.zeros((3, m))
    Ax = np.zeros((L, 3, m))
    Pt = np.zeros((L, 3, m))
    active = 0
    for j in range(L):
        while active < m and lengths[active] >= L - j:
            active += 1
        if not active:
            continue  # padding in every row: the identity, exactly
        a = active
        P = _rot_times(R[..., :a], B[j][..., :a])
        R[..., :a] = P[:, :3]
        t[:, :a] = P[:, 3] + t[:, :a]
        w = P[:, 4]
        if j in pris_slots:
            ip = np.flatnonzero(pris[:a, j])
            t[:, ip] = t[:, ip] + w[:, ip] * v[ip, j]
        Ax[j, :, :a] = w
        Pt[j, :, :a] = t[:, :a]
    P = _rot_times(R, table.Et[..., rows])
    T = np.zeros((m, 4, 4))
    T[:, 3, 3] = 1.0
    T[:, :3, :3] = P[:, :3].transpose(2, 0, 1)
    T[:, :3, 3] = (P[:, 3] + t).T
    inv = np.empty(m, dtype=np.int64)
    inv[order] = np.arange(m)
    T, Ax, Pt = T[inv], Ax[..., inv], Pt[..., inv]
    return T[:n], T[n:], Ax, Pt


def gradients(
    table: PathTable,
    pid: np.ndarray,
    Ax: np.ndarray,
    Pt: np.ndarray,
    distance: np.ndarray,
    P1: np.ndarray,
    P2: np.ndarray,
) -> list[np.ndarray | None]:
    """:func:`~.kinpath.distance_gradient` of many points (bit-identical; None where it gives None).

    Args:
        table, pid: As for :func:`forward`.
        Ax, Pt: ``(L, 3, 2n)`` from :func:`forward` for the same points.
        distance: ``(n,)`` signed distances.
        P1, P2: ``(n, 3)`` closest points on link1 / link2 (the poses' frame).

    Every slot's term is formed at once; they are added into the columns in the order of
    ``distance_gradient`` (link1's joints, then link2's; ``np.add.at`` adds in index order).
    """
    n = len(pid)
    d = np.asarray(distance, dtype=np.float64)
    dx = P2 - P1
    norm = np.sqrt((dx[:, 0] * dx[:, 0] + dx[:, 1] * dx[:, 1]) + dx[:, 2] * dx[:, 2])
    valid = ~(d <= 1e-9) & ~(norm < 1e-9) & ~(np.abs(norm - d) > 1e-4 + 1e-3 * d)
    rows = np.concatenate([2 * pid, 2 * pid + 1])
    with np.errstate(all="ignore"):
        nv = (dx / d[:, None]).T  # (3, n)
        nn = np.concatenate([nv, nv], axis=1)  # (3, 2n)
        r = np.concatenate([P1, P2]).T[None] - Pt  # (L, 3, 2n)
        a = Ax
        vx = a[:, 1] * r[:, 2] - a[:, 2] * r[:, 1]
        vy = a[:, 2] * r[:, 0] - a[:, 0] * r[:, 2]
        vz = a[:, 0] * r[:, 1] - a[:, 1] * r[:, 0]
        pris = (table.kind[rows] == _PRIS).T  # (L, 2n)
        if pris.any():
            vx, vy, vz = np.where(pris, a[:, 0], vx), np.where(pris, a[:, 1], vy), np.where(pris, a[:, 2], vz)
        term = table.sm[rows].T * ((nn[0] * vx + nn[1] * vy) + nn[2] * vz)  # (L, 2n)
    colpos = table.colpos[rows]
    G = np.zeros((n, table.K + 1))
    at = np.arange(n)[:, None]
    np.add.at(
        G,
        (at, np.concatenate([colpos[:n], colpos[n:]], axis=1)),
        np.concatenate([term[:, :n].T, term[:, n:].T], axis=1),
    )
    ncols = table.ncols[pid]
    return [G[i, : ncols[i]].copy() if valid[i] else None for i in range(n)]
