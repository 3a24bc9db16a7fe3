"""Targeted witness search: minimise a pair's signed distance within joint bounds.

Uniform sampling needs about ``1/p`` samples to hit a pair that collides with probability
``p``; a rare collision (``p`` = 0.1 %) costs thousands of samples. The targeted search
instead follows the distance downhill: random restarts (each starting from the best of a
few uniform probes) and a bounded quasi-Newton optimiser (L-BFGS-B) on the signed distance,
with the analytic gradient when the caller provides one and finite differences otherwise.

The search knows nothing about robots: it minimises ``fun(x) -> (value, gradient | None)``
over a box, so it can be tested on analytic functions.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np

#: ``fun(x (k,)) -> (signed distance [m], gradient (k,) or None)``; a ``fun.value_only(x) -> float``
#: attribute, when present, is used where no gradient is needed (the uniform probes and the
#: finite differences), and a ``fun.values(X (m, k)) -> list[float]`` attribute evaluates many
#: points in one call, each value exactly ``value_only`` of its row (see :meth:`_Tracker.values`).
DistanceFunction = Callable[[np.ndarray], "tuple[float, np.ndarray | None]"]

#: What the search's coroutines (:func:`search_steps`) yield: ``("one", fun, x, need_grad)``
#: asks for ``(value, gradient or None)`` of one point (``fun.value_only`` when no gradient is
#: needed and it exists, else ``fun(x)``), ``("many", fun, X, False)`` for ``fun.values(X)``.
Request = tuple
Steps = Generator[Request, object, "SearchResult"]


def answer(req: Request):
    """The answer to one request of :func:`search_steps`, computed by calling its function."""
    kind, fun, x, need_grad = req
    if kind == "many":
        return fun.values(x)
    vo = None if need_grad else getattr(fun, "value_only", None)
    return (vo(x), None) if vo is not None else fun(x)


def drive(steps: Generator, evaluate: Callable[[Request], object] = answer):
    """Run a coroutine of the search to its end, answering each request with ``evaluate``; its result."""
    try:
        req = next(steps)
        while True:
            req = steps.send(evaluate(req))
    except StopIteration as e:
        return e.value


@dataclass(frozen=True, slots=True)
class SearchResult:
    """Outcome of :func:`minimize_signed_distance`.

    Attributes:
        x: ``(k,)`` best point found (lowest signed distance).
        value: Signed distance at ``x`` [m] (negative = penetration).
        evaluations: Calls of ``fun`` (probes, optimiser steps and finite differences).
        restarts: Restarts started.
        hit: ``value < hit_below``: a collision was found.
        first_hit_evaluation: Evaluations spent when the first collision was seen (None: no hit).
        x_before_hit: The last collision-free point evaluated before the first hit (None if
            none): with ``x`` it gives a direction into the collision.
        exhausted: Stopped by the deadline or the evaluation cap rather than by the restart count.
    """

    x: np.ndarray
    value: float
    evaluations: int
    restarts: int
    hit: bool
    first_hit_evaluation: int | None
    exhausted: bool
    x_before_hit: np.ndarray | None = None


#: Iterations without progress after which a collision-free restart is ended (``stall``).
#: Measured on the Never candidates of every example-robot-data robot with meshes
#: (``benchmarks/bench_stall.py``: the same 189 collisions with 0.70x the evaluations at 15;
#: 7 loses one). Traced on panda's leftfinger/link3 pair, 6 of its first 8 restarts settled
#: within 10 iterations and spent the remaining ~50 of ``max_iter`` on sub-millimetre changes.
STALL_ITERATIONS = 15
#: [m] Progress that counts for ``stall``.
STALL_TOL = 1e-4


class _Stop(Exception):
    pass


class _Tracker:
    """Wraps ``fun``: counts calls, keeps the best point, stops at depth / deadline / cap."""

    def __init__(self, fun: DistanceFunction, lo, hi, min_depth, deadline, max_evaluations, fd_step, hit_below):
        self.fun, self.lo, self.hi, self.hit_below = fun, lo, hi, hit_below
        self.min_depth, self.deadline, self.max_evaluations = min_depth, deadline, max_evaluations
        self.fd_step = fd_step
        self.n = 0
        self.best_x: np.ndarray | None = None
        self.best_v = np.inf
        self.first_hit: int | None = None
        self.exhausted = False
        self.last_free: np.ndarray | None = None
        self.before_hit: np.ndarray | None = None
        self.batch: int | None = None  # rows per ``fun.values`` call (see :meth:`values`)

    def _check_limits(self) -> None:
        if self.max_evaluations is not None and self.n >= self.max_evaluations:
            self.exhausted = True
            raise _Stop
        if self.deadline is not None and time.monotonic() > self.deadline:
            self.exhausted = True
            raise _Stop

    def value(self, x: np.ndarray, need_grad: bool = True):
        """Coroutine: ``(value, gradient or None)`` of ``x`` (clipped), recorded."""
        if self.max_evaluations is not None or self.deadline is not None:
            self._check_limits()
        x = np.minimum(np.maximum(x, self.lo), self.hi)  # _clip, inlined: one evaluation each
        v, g = yield ("one", self.fun, x, need_grad)
        v = float(v)
        self._record(x, v)
        return v, g

    def _record(self, x: np.ndarray, v: float) -> None:
        """Count one evaluation of ``x`` with value ``v``: best point, first hit, depth stop."""
        self.n += 1
        if v < self.best_v:
            self.best_v, self.best_x = v, x.copy()
        if v < self.hit_below:
            if self.first_hit is None:
                self.first_hit = self.n
                self.before_hit = self.last_free
        else:
            self.last_free = x
        if v <= -self.min_depth:
            raise _Stop

    def values(self, X: np.ndarray):
        """Coroutine: values (no gradients) of the rows of ``X (m, k)``, as ``[value(x, need_grad=False)[0] ...]``.

        With ``fun.values`` the rows are evaluated :attr:`batch` at a time (None: all at once) and
        then recorded one by one, in row order, with the same checks before each as
        :meth:`value`: the evaluation count, the best point, the first hit and every stop
        (depth, cap, deadline) come out as with one call per row. Rows past a stop are at most
        computed, never counted. Without ``fun.values`` it is exactly one :meth:`value` per row.
        """
        many = getattr(self.fun, "values", None)
        if many is None or len(X) == 0:
            one = []
            for x in X:
                one.append((yield from self.value(x, need_grad=False))[0])
            return one
        Xc = _clip(np.asarray(X, dtype=float), self.lo, self.hi)
        step = len(Xc) if self.batch is None or self.batch < 1 else int(self.batch)
        out: list[float] = []
        for s in range(0, len(Xc), step):
            self._check_limits()
            rows = Xc[s : s + step]
            if self.max_evaluations is not None:
                rows = rows[: max(1, self.max_evaluations - self.n)]
            vals = yield ("many", self.fun, rows, False)
            for i, v in enumerate(vals):
                if i:
                    self._check_limits()
                v = float(v)
                self._record(rows[i], v)
                out.append(v)
        return out

    def value_and_grad(self, x: np.ndarray):
        """Coroutine: value and gradient (forward differences when ``fun`` gives none)."""
        v, g = yield from self.value(x)
        if g is None:  # forward differences, stepping inwards at the bounds
            g = np.empty(len(x))
            steps = []
            for i in range(len(x)):
                h = self.fd_step[i]
                xi = x.copy()
                xi[i] = x[i] + h if x[i] + h <= self.hi[i] else x[i] - h
                steps.append(xi)
            vals = (yield from self.values(np.array(steps))) if steps else []
            for i, (xi, vi) in enumerate(zip(steps, vals)):
                g[i] = (vi - v) / (xi[i] - x[i])
        return v, np.asarray(g, dtype=float)


def _clip(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``np.clip(x, lo, hi)`` (the same values, NaN included) without its Python-level overhead."""
    return np.minimum(np.maximum(x, lo), hi)


def _tiny(d: list[float]) -> bool:
    """``float(np.abs(d).max()) < 1e-9`` for a non-empty list, exactly: ``-1e-9 < v < 1e-9`` is
    ``abs(v) < 1e-9`` for every float (signed zeros and infinities included) and False for NaN,
    as a NaN makes numpy's maximum NaN and the comparison False."""
    for v in d:
        if not -1e-9 < v < 1e-9:
            return False
    return True


def minimize_signed_distance(
    fun: DistanceFunction | list, bounds: np.ndarray, rng: np.random.Generator, **options
) -> SearchResult:
    """Look for ``x`` within ``bounds`` with ``fun(x) < 0`` (a collision), as deep as ``min_depth``.

    Each restart evaluates ``probes`` uniform points, starts L-BFGS-B from the best one and
    runs at most ``max_iter`` iterations. The search stops at the first restart that ends in
    collision (after pushing the penetration towards ``min_depth``), after ``restarts``
    restarts, or at ``deadline`` / ``max_evaluations``.

    The keyword ``options`` and their defaults are :func:`search_steps`'; this drives its
    coroutine with one evaluation per request (see :func:`drive`).
    """
    return drive(search_steps(fun, bounds, rng, **options))


def search_steps(
    fun: DistanceFunction | list,
    bounds: np.ndarray,
    rng: np.random.Generator,
    *,
    restarts: int = 32,
    max_iter: int = 60,
    probes: int = 8,
    min_depth: float = 1e-3,
    starts: np.ndarray | None = None,
    deadline: float | None = None,
    max_evaluations: int | None = None,
    hit_below: float = 0.0,
    patience: int | None = 4,
    improve_tol: float = 1e-3,
    patience_above: float = 0.05,
    method: str = "spg",
    stall: int | None = STALL_ITERATIONS,
    stall_tol: float = STALL_TOL,
    probe_batch: int | None = None,
) -> Steps:
    """:func:`minimize_signed_distance` as a coroutine: it yields the evaluations it needs.

    Each request (see :data:`Request`) is answered by ``send`` with what :func:`answer` would
    compute; the search's decisions depend only on those answers, so a driver may compute
    them in any grouping (many pairs' searches in lockstep, one vectorised call per step)
    and the result is the same as :func:`minimize_signed_distance`'s. Its return value (the
    ``StopIteration``'s) is the :class:`SearchResult`. ``method="lbfgsb"`` answers its own
    requests (scipy calls back): only the restarts' probes are yielded.

    Args:
        fun: Signed distance and optional gradient; or a list of such functions whose minimum
            is the distance (one per pair of collision elements): restart ``r`` then follows
            piece ``r % len(fun)``. Each piece is smooth where the minimum has kinks, and a
            collision hiding behind another piece's local minimum gets its own descent.
        bounds: ``(k, 2)`` lower/upper bound per variable.
        rng: Random generator (the only source of randomness).
        restarts: Number of local optimisations.
        max_iter: L-BFGS-B iterations per restart.
        probes: Uniform points evaluated to pick each restart's start.
        min_depth: [m] stop as soon as the penetration is at least this deep.
        starts: ``(m, k)`` points to start the first ``m`` restarts from (no probes for those).
        deadline: ``time.monotonic()`` value after which the search stops.
        max_evaluations: Cap on calls of ``fun``.
        hit_below: Values below this count as collision (the collision stage's contact
            tolerance: touching counts).
        patience: Stop after this many restarts in a row improved the best value by less than
            ``improve_tol`` (the same local minimum keeps coming back); None = never.
        improve_tol: [m] see ``patience``.
        patience_above: [m] ``patience`` only applies while the best value is above this: pairs
            that come closer get every restart (measured on anymal_c: the rare collisions hide
            behind local minima a few mm away, found by ~1 restart in 3).
        method: Local optimiser: ``spg`` (spectral projected gradient, default: about 10 µs of
            overhead per step) or ``lbfgsb`` (scipy's L-BFGS-B: fewer steps on smooth functions
            but 50-400 µs of overhead per step here, more than a distance query).
        stall: End a restart (``spg``) that has not lowered its own best value by ``stall_tol``
            within this many iterations while still collision-free: it sits in a local minimum
            (see :data:`STALL_ITERATIONS`); None = run every restart to ``max_iter``.
        stall_tol: [m] see ``stall``.
        probe_batch: With ``fun.values``: evaluate a restart's probes (and a finite-difference
            gradient's points) this many per call (None: all in one call). The result is the
            same for every value (tested): only the grouping of the computation changes.
    """
    bounds = np.asarray(bounds, dtype=float).reshape(-1, 2)
    lo, hi = bounds[:, 0].copy(), bounds[:, 1].copy()
    k = len(lo)
    fd_step = np.maximum(1e-6, 1e-4 * (hi - lo))
    pieces = list(fun) if isinstance(fun, (list, tuple)) else [fun]
    tr = _Tracker(pieces[0], lo, hi, min_depth, deadline, max_evaluations, fd_step, hit_below)
    tr.batch = probe_batch
    if starts is None:
        given = np.empty((0, k))
    else:
        st = np.asarray(starts, dtype=float)
        given = st.reshape(st.shape[0] if st.ndim == 2 else 1, k)  # reshape(-1, 0) is ambiguous
    started = 0
    no_gain = 0
    try:
        if k == 0:  # nothing moves the pair: one evaluation (per piece) decides
            started = 1
            for piece in pieces:
                tr.fun = piece
                yield from tr.value(np.zeros(0))
            restarts = 0
        for r in range(restarts):
            started += 1
            before = tr.best_v
            tr.fun = pieces[r % len(pieces)]
            if r < len(given):
                x0 = _clip(given[r], lo, hi)
                tr.fun = pieces[0]
            else:
                cand = lo + (hi - lo) * rng.random((max(1, probes), k))
                vals = yield from tr.values(cand)
                x0 = cand[int(np.argmin(vals))]
            if method == "spg":
                yield from _spg(tr, x0, lo, hi, max_iter, stall, stall_tol)
            else:
                from scipy.optimize import minimize  # imported only here: 0.3 s, more than a whole spg search

                _local(minimize, tr, x0, bounds, max_iter)
            if tr.best_v < hit_below:
                break
            no_gain = no_gain + 1 if before - tr.best_v < improve_tol else 0
            if patience is not None and no_gain >= patience and tr.best_v >= patience_above:
                break
    except _Stop:
        pass
    if tr.best_x is None:
        best_x, best_v = (lo + hi) / 2.0, np.inf
    else:
        best_x, best_v = tr.best_x, tr.best_v
    return SearchResult(
        x=best_x,
        value=float(best_v),
        evaluations=tr.n,
        restarts=started,
        hit=bool(best_v < hit_below),
        first_hit_evaluation=tr.first_hit,
        exhausted=tr.exhausted,
        x_before_hit=None if tr.before_hit is None else tr.before_hit.copy(),
    )


def _local(minimize, tr: _Tracker, x0: np.ndarray, bounds: np.ndarray, max_iter: int) -> None:
    """One bounded L-BFGS-B run from ``x0`` (``_Stop`` propagates)."""
    minimize(
        lambda x: drive(tr.value_and_grad(x)),
        x0,
        jac=True,
        method="L-BFGS-B",
        bounds=[tuple(b) for b in bounds],
        options={"maxiter": max_iter, "ftol": 1e-12, "gtol": 1e-10},
    )


def _spg(
    tr: _Tracker,
    x0: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    max_iter: int,
    stall: int | None = None,
    stall_tol: float = STALL_TOL,
):
    """Coroutine: spectral projected gradient with a non-monotone line search (Birgin, Martinez, Raydan 2000).

    Projected steps ``P(x - a g) - x`` with the Barzilai-Borwein step length ``a = s·s / s·y``;
    a step is accepted when it is below the largest of the last 10 values plus an Armijo term.
    Cheap per iteration (a few numpy operations on ``k``-vectors), robust on the kinked,
    bounded distance functions of the audit. ``_Stop`` propagates. With ``stall``, the run ends
    once ``stall`` iterations in a row have not lowered its best value by ``stall_tol`` while
    that value is still collision-free (above ``tr.hit_below``): a penetration keeps being
    deepened to ``min_depth`` as before.
    """
    width = float(np.max(hi - lo)) if len(lo) else 1.0
    x = _clip(np.asarray(x0, float), lo, hi)
    f, g = yield from tr.value_and_grad(x)
    gn = float(np.abs(g).max()) if len(g) else 0.0
    if gn == 0.0:
        return
    a_max = 10.0 * width / gn
    a = min(0.2 / gn, a_max)  # first step moves about 0.2 rad (or m)
    hist = [f]
    run_best, run_best_at = f, 0
    for it in range(max_iter):
        if stall is not None and run_best >= tr.hit_below and it - run_best_at >= stall:
            return
        d = _clip(x - a * g, lo, hi) - x
        if _tiny(d.tolist()):  # ``np.abs(d).max() < 1e-9``, NaN included, for a tenth of the time
            return
        gd = float(g @ d)
        fmax = max(hist[-10:])
        lam = 1.0
        while True:
            xn = x + d if lam == 1.0 else x + lam * d  # 1.0 * d is d, bit for bit (NaN included)
            fn, gn_vec = yield from tr.value_and_grad(xn)
            if fn <= fmax + 1e-4 * lam * gd or lam < 1e-6:
                break
            # safeguarded quadratic interpolation of the step
            q = -0.5 * gd * lam * lam / (fn - f - lam * gd) if fn - f - lam * gd > 0 else lam / 2.0
            lam = min(max(q, 0.1 * lam), 0.5 * lam)
        if lam < 1e-6 and fn > fmax:
            return
        s, y = xn - x, gn_vec - g
        sy = float(s @ y)
        a = min(max(float(s @ s) / sy, 1e-10), a_max) if sy > 0 else a_max
        x, f, g = xn, fn, gn_vec
        hist.append(f)
        if f < run_best - stall_tol:
            run_best, run_best_at = f, it + 1
