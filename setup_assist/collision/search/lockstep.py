"""Many pairs' targeted searches in lockstep: one vectorised evaluation of all their points per step.

Every pair's search is a coroutine (:meth:`~.searcher.PairSearcher.run_steps`, built on
:func:`~.minimize.search_steps`) that yields the evaluations it needs, in its own fixed order.
:class:`Lockstep` advances all of them together: it collects one request from each active
search, evaluates all their points at once (the path kinematics and the gradient vectorised
over every point, :mod:`.kinbatch`; the distance query per point) and sends each search its
answers. A search's decisions depend only on its own answers, and those are bit-identical to
one call per point, so every pair's outcome (evaluations, points, bits) is the same whatever
the grouping, the order of the pairs or the process (tested: tests/collision/test_lockstep.py).
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import numpy as np

from setup_assist.collision.search.kinbatch import PathTable, forward, gradients
from setup_assist.collision.search.minimize import answer

#: Below this many points in a step they are evaluated one call per point (the same numbers):
#: the vectorised path costs a fixed ~0.3 ms per call (measured on tiago's paths).
MIN_POINTS = 32
#: (row, joint slot) cells of one vectorised call, and of one group's :class:`~.kinbatch.PathTable`,
#: at most: a call's arrays take about 300 bytes per cell, a table's about 450 (a 15-joint
#: side: 2,184 points per call, 4,369 pairs per group; a 500-link chain: 65 points, 131 pairs).
CELLS = 1 << 16
TABLE_CELLS = 1 << 17

#: Fewer pairs than this are searched one after the other, locally and on Dask workers: a step of
#: a few pairs has too few points to vectorise (panda's 22 candidates: 1.1x the CPU in lockstep),
#: and the outcomes are the same.
MIN_TASKS = 48
#: Lockstep groups per worker (local pool process or Dask worker thread): pairs differ a lot in
#: cost, so a few groups per worker balance the load; larger groups vectorise better.
GROUPS_PER_WORKER = 2


def strided_groups(n: int, n_groups: int) -> list[list[int]]:
    """``range(n)`` in at most ``n_groups`` groups, group ``k`` holding ``k, k + G, k + 2G, ...``.

    Costly pairs come in runs (a gripper's links against one another, next in name order):
    consecutive groups put a run in one group, which then ends the search alone (on talos the
    dearest of 12 consecutive groups cost 2.6x the mean); a stride spreads each run over every
    group. Which group or worker searches a pair does not change its outcome.
    """
    g = max(1, min(int(n_groups), n))
    return [list(range(k, n, g)) for k in range(g)] if n else []


def groups(slots: list[int], cells: int = TABLE_CELLS) -> list[tuple[int, int]]:
    """``[(start, stop), ...]``: consecutive runs of pairs whose table (2 rows per pair, the
    run's longest side as slots, ``slots[i]`` for pair ``i``) stays within ``cells``."""
    out, start, longest = [], 0, 1
    for i, s in enumerate(slots):
        longest_i = max(longest, s, 1)
        if i > start and 2 * (i - start + 1) * longest_i > cells:
            out.append((start, i))
            start, longest_i = i, max(s, 1)
        longest = longest_i
    if slots:
        out.append((start, len(slots)))
    return out


class Lockstep:
    """Runs coroutines of one :class:`~.searcher.PairSearcher` in lockstep (see the module docstring)."""

    def __init__(self, searcher: Any):
        self.searcher = searcher
        self.table: PathTable | None = None
        self.row: dict[int, int] = {}
        self.steps = 0  # evaluation calls made (one per step with enough points)
        self.points = 0  # points evaluated in those calls

    def prepare(self, ks: list[int]) -> None:
        """Pack the paths of pairs ``ks`` (pair indices of the searcher) into the table (once, not per step)."""
        new = [k for k in dict.fromkeys(ks) if k not in self.row]
        if new:
            known = sorted(self.row, key=self.row.__getitem__)
            allk = known + new
            self.table = PathTable([self.searcher.path(k) for k in allk])
            self.row = {k: i for i, k in enumerate(allk)}

    def run(self, coroutines: list[Generator]) -> list:
        """The return values of ``coroutines``, each driven to its end."""
        results: list = [None] * len(coroutines)
        pending: dict[int, tuple] = {}
        for i, co in enumerate(coroutines):
            try:
                pending[i] = next(co)
            except StopIteration as e:
                results[i] = e.value
        while pending:
            items = list(pending.items())
            answers = self.evaluate([r for _, r in items])
            for (i, _), a in zip(items, answers):
                try:
                    pending[i] = coroutines[i].send(a)
                except StopIteration as e:
                    results[i] = e.value
                    del pending[i]
        return results

    def evaluate(self, requests: list[tuple]) -> list:
        """The answers to ``requests`` (:data:`~.minimize.Request`), each what :func:`.answer` gives."""
        out: list = [None] * len(requests)
        batch = []  # (request index, its point rows)
        n = 0
        for ri, req in enumerate(requests):
            kind, fun, x, _ = req
            if getattr(fun, "lockstep", None) is None:
                out[ri] = answer(req)
                continue
            m = len(x) if kind == "many" else 1
            batch.append(ri)
            n += m
        if n < MIN_POINTS:
            for ri in batch:
                out[ri] = answer(requests[ri])
            return out
        self.prepare([requests[ri][1].lockstep[1] for ri in batch])
        table = self.table
        assert table is not None
        owner = []  # per point: its function's ``(checker, pair index, element)``
        grad_rows: list[int] = []
        block_row, block_len, xs = [], [], []
        i = 0
        for ri in batch:
            kind, fun, x, need = requests[ri]
            lk = fun.lockstep
            m = len(x) if kind == "many" else 1
            block_row.append(self.row[lk[1]])
            block_len.append(m)
            xs.append(x.ravel())
            if m == 1:
                owner.append(lk)
                if need and kind == "one":
                    grad_rows.append(i)
            else:
                owner.extend([lk] * m)
            i += m
        pid = np.repeat(np.array(block_row, dtype=np.int64), block_len)
        kp = table.ncols[pid]  # each point's columns, in the order of its x
        X = np.zeros((n, table.K + 1))
        flat = np.concatenate(xs)
        if len(flat):
            starts = np.cumsum(kp) - kp
            X[np.repeat(np.arange(n), kp), np.arange(len(flat)) - np.repeat(starts, kp)] = flat
        res: list = [None] * n
        grads: dict[int, np.ndarray | None] = {}
        size = max(1, CELLS // (2 * table.L))  # points per vectorised call: bounded memory
        for c0 in range(0, n, size):
            c1 = min(n, c0 + size)
            part = [j - c0 for j in grad_rows if c0 <= j < c1]
            self._compute(table, pid[c0:c1], X[c0:c1], owner[c0:c1], part, c0, res, grads)
        self.steps += 1
        self.points += n
        dist = [r[0] for r in res]
        i = 0
        for ri in batch:
            kind, fun, x, need = requests[ri]
            if kind == "many":
                out[ri] = dist[i : i + len(x)]
                i += len(x)
            else:
                out[ri] = (dist[i], grads.get(i) if need else None)
                i += 1
        return out

    @staticmethod
    def _compute(table, pid, X, owner, grad_rows, at, res, grads) -> None:
        """Distances (and gradients of ``grad_rows``) of one slice of a step's points, into ``res[at + j]``."""
        n = len(pid)
        T1, T2, Ax, Pt = forward(table, pid, X)
        by_checker: dict[int, tuple[Any, list[int]]] = {}
        for j, (checker, _, _) in enumerate(owner):
            by_checker.setdefault(id(checker), (checker, []))[1].append(j)
        for checker, idx in by_checker.values():
            qs = [(T1[j], T2[j], owner[j][1], owner[j][2]) for j in idx]
            many = getattr(checker, "distances_link_poses", None)
            if many is None:  # a checker with the one-query form only: the same numbers
                one = checker.distance_link_poses
                many = lambda qs, one=one: [  # noqa: E731
                    (float(pd.distance), pd.point1, pd.point2) for pd in (one(*q) for q in qs)
                ]
            for j, r in zip(idx, many(qs)):
                res[at + j] = r
        if grad_rows:
            gr = np.array(grad_rows, dtype=np.int64)
            sel = np.concatenate([gr, gr + n])
            g = gradients(
                table,
                pid[gr],
                Ax[..., sel],
                Pt[..., sel],
                np.array([res[at + j][0] for j in grad_rows]),
                np.array([res[at + j][1] for j in grad_rows], dtype=np.float64).reshape(-1, 3),
                np.array([res[at + j][2] for j in grad_rows], dtype=np.float64).reshape(-1, 3),
            )
            grads.update(zip((at + j for j in grad_rows), g))
