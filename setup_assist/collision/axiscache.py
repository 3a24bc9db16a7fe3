"""Tier 4 of the engine: the cache of separating axes, and its O(1) bound per cell.

For each shape pair the cache holds axes the narrow phase found in earlier batches (in shape
A's frame, each with the relative pose it was found at, as a 12-number key). A cell's every
cached axis is bounded in O(1) (two matrix products per shape pair, no nearest-key search);
the best one of a cell the bound leaves is tested exactly with B's support function. It only
clears cells it *proves* separated, so whatever the cache holds, the engine's answers equal
the narrow phase's.

The cache is an input of :class:`~setup_assist.collision.engine.Engine`: the matrix computation
fixes it per round (:func:`merge_axis_tables` folds a round's new axes in, in a fixed order) so
that results are reproducible; a checker lets the engine learn online.
"""

from __future__ import annotations

import numpy as np

from setup_assist.collision.shapes import Shape, support


class AxisCache:
    """The separating-axis cache of one engine's shape pairs.

    Args:
        shapes: The engine's shapes.
        spa, spb: ``(n_shape_pairs,)`` shape a / shape b of every shape pair.
        reach: ``(n_shapes,)`` key scale of each shape (a rotation error moves its points by up
            to ``|dR| * reach``).
        radius: ``(n_shapes,)`` bounding-sphere radius of each shape.
        center: ``(n_shapes, 3)`` bounding-sphere centre of each shape in its own frame.
    """

    def __init__(
        self,
        shapes: list[Shape],
        spa: np.ndarray,
        spb: np.ndarray,
        reach: np.ndarray,
        radius: np.ndarray,
        center: np.ndarray,
    ) -> None:
        self.shapes = shapes
        self._spa, self._spb = spa, spb
        self._reach = reach
        self._sr = radius
        self._sc_local = center
        self._axes: dict[int, tuple[np.ndarray, ...]] = {}
        self._flat = None
        #: [tested, cleared by the O(1) bound, by exact support, probed, cleared by the probe]
        self.axis_counts = np.zeros(5, dtype=np.int64)
        self._probe_col: dict[int, int] = {}  # shape pair -> column of its probe axis
        self._votes: dict[int, np.ndarray] = {}  # shape pair -> cells each axis cleared since the table was set

    def __bool__(self) -> bool:
        return bool(self._axes)

    def axes(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """``{shape pair: (keys (k, 12), axes (k, 3))}``."""
        return {g: (e[0], e[1]) for g, e in self._axes.items()}

    def set_axes(self, table: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
        """Replace the cache (shape-pair index → keys and unit axes in A's frame).

        Per entry it precomputes ``h_A(u)`` and, for the relative rotation ``R0`` the entry was
        found at, ``v0 = -R0^T u`` with ``h_B(v0) - v0·c_B``: the support function is
        ``r_B``-Lipschitz about B's sphere centre ``c_B``, so for any rotation
        ``h_B(v) <= v·c_B + h_B(v0) - v0·c_B + r_B |v - v0|`` costs O(1) per cell.
        """
        self._axes = self.prepare(table)
        self._flat = None

    def merge_axes(self, new: dict[int, tuple[np.ndarray, np.ndarray]], cap: int) -> None:
        """Add entries to the cache while there is room (``cap`` per shape pair).

        Equal to ``set_axes(merge_axis_tables(axes(), new, cap))``, but only the shape pairs in
        ``new`` are prepared again (a learning checker merges after every call: redoing the
        whole cache each time made long runs quadratic).
        """
        merged = merge_axis_tables(self.axes(), new, cap)
        out = dict(self._axes)
        out.update(self.prepare({g: merged[g] for g in new}))
        self._axes = out
        self._flat = None

    def prepare(self, table: dict[int, tuple[np.ndarray, np.ndarray]]) -> dict:
        """:meth:`set_axes`'s per-entry precomputation of ``table`` (empty entries dropped).

        Per shape pair: ``(K, U, UT (3, k), M (9, k), n2 (k,), c (k,), hA (k,))`` where, for a
        cell of relative pose ``(R, t)``, ``P @ UT - c - r_B sqrt(n2 + 2 R.ravel() @ M)`` is
        the O(1) lower bound on the gap along every entry's axis (see :meth:`test`).
        """
        out = {}
        for g, (K, U) in table.items():
            if len(K):
                a, b = int(self._spa[g]), int(self._spb[g])
                K = np.asarray(K, float)
                U = np.asarray(U, float)
                R0 = K[:, 3:].reshape(-1, 3, 3) / self._reach[b]
                V0 = -np.einsum("kji,kj->ki", R0, U)
                sb = self.shapes[b]
                H0 = support(sb, V0) - V0 @ sb.sphere_center
                hA = support(self.shapes[a], U)
                M = np.ascontiguousarray(np.einsum("ki,kj->ijk", U, V0).reshape(9, -1))
                n2 = (U * U).sum(1) + (V0 * V0).sum(1)
                out[int(g)] = (K, U, np.ascontiguousarray(U.T), M, n2, hA + H0, hA)
        return out

    def keys(self, g: int, Rrel: np.ndarray, trel: np.ndarray) -> np.ndarray:
        """``(m, 12)`` relative-pose features of cells of shape pair ``g``."""
        r = self._reach[self._spb[g]]
        return np.hstack([trel, Rrel.reshape(-1, 9) * r])

    def test(
        self, spg: np.ndarray, sb: np.ndarray, Rrel: np.ndarray, trel: np.ndarray, marg: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tier 4 on ``m`` cells: ``(cleared (m,) bool, gap (m,) float lower bound on distance)``.

        Every cached axis ``u`` of the cell's shape pair is bounded in O(1): with ``v = -R^T u``
        (the direction in B's frame) and the entry's ``v0``, ``h_B(v) <= v.c_B + H0 + r_B |v - v0|``
        (see :meth:`set_axes`), so the gap along ``u`` is at least
        ``u.(t + R c_B) - h_A(u) - H0 - r_B |v - v0|``, where ``|v - v0|^2 = |u|^2 + |v0|^2 +
        2 u^T R v0``. Per shape pair that is two matrix products over all its entries (no
        nearest-key search); the best axis of a cell the bound leaves is then checked exactly
        with B's support function.
        """
        m = len(spg)
        clear = np.zeros(m, bool)
        gap = np.full(m, -np.inf)
        if m == 0 or not self._axes:
            return clear, np.maximum(gap, 0.0)
        row0, U_all, hA_all, M_all, n2_all, c_all, probe = self._flat_axes()
        # B's sphere centre in A's frame, and R row-major, per cell
        P = trel + np.einsum("mij,mj->mi", Rrel, self._sc_local[sb])
        Rf = Rrel.reshape(m, 9)
        todo = self._probe(spg, sb, P, Rf, marg, probe, U_all, M_all, n2_all, c_all, clear, gap)
        order = todo[np.argsort(spg[todo], kind="stable")]
        sorted_g = spg[order]
        starts = np.flatnonzero(np.r_[True, sorted_g[1:] != sorted_g[:-1]]) if len(order) else np.zeros(0, np.int64)
        ends = np.r_[starts[1:], len(order)]
        row = np.full(m, -1, dtype=np.int64)  # the best axis of each cell, as a flat-table row
        for st, en in zip(starts.tolist(), ends.tolist()):
            g = int(sorted_g[st])
            entry = self._axes.get(g)
            if entry is None:
                continue
            _K, _U, UT, M, n2, c, _hA = entry
            idx = order[st:en]
            lip = Rf[idx] @ M
            lip *= 2.0
            lip += n2
            np.maximum(lip, 0.0, out=lip)
            np.sqrt(lip, out=lip)
            lip *= self._sr[self._spb[g]]
            bound = P[idx] @ UT
            bound -= c
            bound -= lip
            j = bound.argmax(axis=1)
            best = bound[np.arange(len(idx)), j]
            gap[idx] = best
            row[idx] = j + row0[g]
            ok = best > marg[idx]
            if ok.any():  # votes for the axis that clears most of this shape pair's cells (the next probe)
                v = np.bincount(j[ok], minlength=len(c))
                old = self._votes.get(g)
                self._votes[g] = v if old is None or len(old) != len(v) else old + v
        cells = np.flatnonzero(row >= 0)
        if len(cells) == 0:
            return clear, np.maximum(gap, 0.0)
        ok = gap[cells] > marg[cells]
        self.axis_counts[0] += len(cells)
        self.axis_counts[1] += int(ok.sum())
        rest = cells[~ok]
        if len(rest):  # exact support on the best axis
            rr = row[rest]
            u = U_all[rr]
            v = -np.einsum("mji,mj->mi", Rrel[rest], u)  # -R^T u: the direction in B's frame
            ge = np.einsum("mj,mj->m", u, trel[rest]) - hA_all[rr]
            shape_of = sb[rest]
            for b in np.unique(shape_of).tolist():
                w = np.flatnonzero(shape_of == b)
                ge[w] -= support(self.shapes[b], v[w])
            np.maximum(gap[rest], ge, out=ge)
            gap[rest] = ge
            ok_rest = ge > marg[rest]
            self.axis_counts[2] += int(ok_rest.sum())
        clear[cells] = gap[cells] > marg[cells]
        return clear, np.maximum(gap, 0.0)

    def _probe(self, spg, sb, P, Rf, marg, probe, U_all, M_all, n2_all, c_all, clear, gap) -> np.ndarray:
        """The O(1) bound of one axis per cell, every cell at once: its shape pair's *probe*, the
        axis that cleared most of that pair's cells in an earlier call. A cell it clears is
        cleared by the bound over all axes too (their maximum is at least this one), so only
        the rest need the per-shape-pair products of :meth:`test`; which axis is the probe
        changes no answer. Sets ``clear``/``gap`` of the cleared cells; returns the others."""
        pr = probe[spg]
        cp = np.flatnonzero(pr >= 0)
        if len(cp) == 0:
            return np.arange(len(spg))
        r = pr[cp]
        lip = np.einsum("ij,ij->i", Rf[cp], M_all[r])
        lip *= 2.0
        lip += n2_all[r]
        np.maximum(lip, 0.0, out=lip)
        np.sqrt(lip, out=lip)
        lip *= self._sr[sb[cp]]
        bound = np.einsum("ij,ij->i", P[cp], U_all[r])
        bound -= c_all[r]
        bound -= lip
        ok = bound > marg[cp]
        hit = cp[ok]
        clear[hit] = True
        gap[hit] = bound[ok]
        self.axis_counts[3] += len(cp)
        self.axis_counts[4] += len(hit)
        return np.flatnonzero(~clear)

    def _flat_axes(self):
        """The axis cache's per-entry tables, flat, each shape pair's first row, and each shape
        pair's probe row (-1: no entries; built once per :meth:`set_axes`, when the probes are
        chosen from the votes of the calls since the previous table)."""
        if self._flat is None:
            row0: dict[int, int] = {}
            probe = np.full(len(self._spa), -1, dtype=np.int64)
            r = 0
            for g, v in self._votes.items():  # the probes stay fixed while a table is in use
                self._probe_col[g] = int(v.argmax())
            self._votes = {}
            for g, e in self._axes.items():
                row0[g] = r
                col = int(self._probe_col.get(g, 0))
                probe[g] = r + (col if col < len(e[0]) else 0)
                r += len(e[0])
            entries = list(self._axes.values())
            self._flat = (
                row0,
                np.vstack([e[1] for e in entries]),
                np.concatenate([e[6] for e in entries]),
                np.ascontiguousarray(np.hstack([e[3] for e in entries]).T),  # (rows, 9)
                np.concatenate([e[4] for e in entries]),
                np.concatenate([e[5] for e in entries]),
                probe,
            )
        return self._flat


def merge_axis_tables(
    old: dict[int, tuple[np.ndarray, np.ndarray]], new: dict[int, tuple[np.ndarray, np.ndarray]], cap: int
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Append ``new`` entries to ``old`` per shape pair while there is room (at most ``cap``).

    New entries come from cells the cache could not clear, so they fill its gaps; old entries
    are never evicted (evicting the first, broad entries for later corner cases loses coverage).
    """
    out = dict(old)
    for g, (K, U) in new.items():
        if g in out:
            room = cap - len(out[g][0])
            if room <= 0:
                continue
            K = np.vstack([out[g][0], K[:room]])
            U = np.vstack([out[g][1], U[:room]])
        out[g] = (K[:cap], U[:cap])
    return out
