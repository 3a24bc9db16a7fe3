"""Reproducible uniform configuration sampling, as MoveIt samples for the collision matrix.

Active joints are uniform within their bounds (soft ∩ hard; continuous joints in [-π, π]);
mimic joints are derived by the kinematics. Every batch has its own generator derived from
``(seed, phase, index)`` with :class:`numpy.random.SeedSequence`, so a batch's samples never
depend on how many processes run or in which order batches finish.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import threading
from dataclasses import dataclass, field
from typing import Any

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


# ---------------------------------------------------------------------------------------------
# seeded chunks, the task that evaluates them, and the streaming fold of their results
#
# A *chunk* is a fixed piece of one seeded batch: ``(index, n, lo, hi)`` = samples ``lo:hi`` of
# ``sample_batch(bounds, n, seed, phase, index)``. Chunks are fixed by the sample count alone
# (never by the number of workers); a *task* evaluates a run of consecutive chunks and folds
# them into one :class:`Tally`. Folding is associative and order-preserving (sums, minima,
# the earliest witness, axis tables appended in order then capped), so however chunks are
# grouped into tasks and whichever worker runs them, the totals are identical.


@dataclass(frozen=True)
class SamplingContext:
    """What every worker needs: the engine (kinematics, shapes, hulls), the bounds and the seed."""

    engine: Any
    bounds: np.ndarray
    seed: int
    token: int = field(default_factory=lambda: int.from_bytes(os.urandom(8), "little"))

    @functools.cached_property
    def fingerprint(self) -> str:
        """Content key of the engine, bounds and seed (not the token): a Dask worker keeps the
        context under it between runs (:func:`setup_assist.executors.context_fingerprint`)."""
        data = pickle.dumps((self.engine, self.bounds, self.seed), protocol=pickle.HIGHEST_PROTOCOL)
        return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class RoundData:
    """Shared by the tasks of one round: the active pairs and the fixed separating-axis cache."""

    phase: int
    active: np.ndarray
    axes: dict
    token: int
    collect_axes: bool


@dataclass
class Tally:
    """Folded results of consecutive chunks, per active pair of the round.

    Attributes:
        samples: Samples evaluated.
        collisions: ``(k,) int64`` samples in collision.
        hit: ``(m,) int64`` active slots that collided at least once, ascending.
        rows: ``(m, n_dof)`` the earliest colliding configuration of each ``hit`` slot.
        min_bound: ``(k,) float`` smallest distance the narrow phase measured (0 when collided).
        axes: New separating axes, appended in chunk order, at most ``cap`` per shape pair.
    """

    samples: int
    collisions: np.ndarray
    hit: np.ndarray
    rows: np.ndarray
    min_bound: np.ndarray
    axes: dict

    def fold(self, later: Tally, cap: int) -> Tally:
        """This tally followed by ``later`` (the same round)."""
        from setup_assist.collision.engine import merge_axis_tables

        new = np.setdiff1d(later.hit, self.hit, assume_unique=True)
        keep = np.isin(later.hit, new)
        hit = np.concatenate([self.hit, later.hit[keep]])
        rows = np.concatenate([self.rows, later.rows[keep]])
        order = np.argsort(hit, kind="stable")
        return Tally(
            self.samples + later.samples,
            self.collisions + later.collisions,
            hit[order],
            rows[order],
            np.minimum(self.min_bound, later.min_bound),
            merge_axis_tables(self.axes, later.axes, cap),
        )


_ENGINES: dict[tuple[int, int], Any] = {}


def _engine_of(ctx: SamplingContext, rnd: RoundData):
    """This thread's engine for ``ctx``, with the round's axis cache in place."""
    key = (ctx.token, threading.get_ident())
    eng = _ENGINES.get(key)
    if eng is None:
        if any(k[0] == ctx.token for k in _ENGINES):  # another thread of this worker owns ctx.engine
            eng = pickle.loads(pickle.dumps(ctx.engine))
        else:
            eng = ctx.engine
        for k in [k for k in _ENGINES if k[0] != ctx.token]:  # one computation per worker at a time
            del _ENGINES[k]
        _ENGINES[key] = eng
        eng._round_token = None
    if eng._round_token != rnd.token:
        eng.set_axes(rnd.axes)
        eng._round_token = rnd.token
    eng.collect_axes = rnd.collect_axes
    return eng


def run_chunks(ctx: SamplingContext, rnd: RoundData, chunks: tuple[tuple[int, int, int, int], ...]) -> Tally:
    """Evaluate ``chunks`` (consecutive, in order) on the round's active pairs: one :class:`Tally`."""
    eng = _engine_of(ctx, rnd)
    cap = eng.AXES_PER_PAIR
    k = len(rnd.active)
    out = Tally(0, np.zeros(k, np.int64), np.zeros(0, np.int64), np.zeros((0, len(ctx.bounds))), np.full(k, np.inf), {})
    for index, n, lo, hi in chunks:
        q = sample_batch(ctx.bounds, n, ctx.seed, rnd.phase, index)[lo:hi]
        st = eng.chunk_stats(q, rnd.active)
        hit = np.flatnonzero(st.first >= 0)
        t = Tally(len(q), st.collisions, hit, q[st.first[hit]], st.min_bound, st.axes)
        out = out.fold(t, cap)
    return out


def forget(ctx: SamplingContext) -> None:
    """Drop this process's engines of ``ctx`` (after an inline computation)."""
    for k in [k for k in _ENGINES if k[0] == ctx.token]:
        del _ENGINES[k]
