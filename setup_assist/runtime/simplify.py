"""Path simplification bounded by work, not by wall-clock time.

MoveIt's ``simplifySolution`` runs OMPL's ``PathSimplifier::simplify`` with the planning time
left as its termination condition. OMPL runs the first round of its loop whatever the clock says
(``atLeastOnce``) and checks the clock between the steps of every later round, so a later round
can be cut at a different step on a loaded machine and give another path for the same seed.
Here the same OMPL steps run in the same order (partial shortcutting, B-spline smoothing with
repair, vertex reduction, collapsing close vertices), each with its path-size-bound number of
attempts, for at most :data:`MAX_ROUNDS` rounds or until a round stops improving, as OMPL's
loop does: the result is OMPL's ``simplify`` with unlimited time, and the same seed gives the
same path whatever the load.

The clock is only a safety net (:func:`simplify_cap`): when it is hit, simplification stops
early and the outcome says so, so that the caller reports it (a note in the result facts)
instead of returning a silently different path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

#: Rounds of OMPL's simplification loop at most; one round is what ``simplify`` does per pass
#: of its outer loop. On every panda query measured (about 90, free space, a wall, random boxes,
#: paths of 4 to 500 states) and on a 2-D zig-zag maze, OMPL's loop stopped by itself after round 1.
MAX_ROUNDS = 6
#: ``partialShortcutPath`` passes per round while they shorten the path (OMPL: 1 + 5).
SHORTCUT_PASSES = 6
#: ``reduceVertices`` passes per round after the first while they remove vertices (OMPL: 5).
REDUCE_PASSES = 5
#: ``smoothBSpline`` subdivide-and-smooth steps (OMPL's ``simplify``: 3).
BSPLINE_STEPS = 3
#: Sampling attempts of ``checkAndRepair`` (OMPL's ``MAX_VALID_SAMPLE_ATTEMPTS``).
REPAIR_ATTEMPTS = 100
#: The safety-net cap is this many times the planning time, at least :data:`MIN_CAP_S`.
CAP_FACTOR = 1.0
MIN_CAP_S = 5.0


@dataclass(frozen=True)
class SimplifyOutcome:
    """What :func:`simplify_path` did.

    Attributes:
        rounds: Rounds run (the last may be cut by the cap).
        converged: A round stopped improving the path before :data:`MAX_ROUNDS`.
        capped: The wall-clock safety net stopped simplification early (the path then depends
            on the machine's speed: report it).
        valid: The repaired path was valid after every smoothing step (OMPL's return value).
        cap_s: The safety-net cap [s].
    """

    rounds: int
    converged: bool
    capped: bool
    valid: bool
    cap_s: float

    def note(self) -> str | None:
        """The note for the result facts when the safety net was hit (None otherwise)."""
        if not self.capped:
            return None
        return (
            f"path simplification hit its {self.cap_s:g} s safety cap in round {self.rounds} of at most {MAX_ROUNDS}: "
            "the path is less simplified than usual and may differ between runs with the same seed"
        )


def simplify_cap(planning_time: float) -> float:
    """The safety-net wall-clock cap [s] for simplifying a solution planned with ``planning_time`` s."""
    return max(MIN_CAP_S, CAP_FACTOR * float(planning_time))


def simplify_path(si, path, cap_s: float, clock=time.perf_counter) -> SimplifyOutcome:
    """Simplify an OMPL ``PathGeometric`` in place by a fixed amount of work.

    Args:
        si: The path's ``SpaceInformation`` (its motion validator checks every change).
        path: ``ompl.geometric.PathGeometric`` to simplify (modified).
        cap_s: Safety-net wall-clock cap [s]; checked between steps only.
        clock: Seconds clock (tests replace it).

    Returns:
        What was done; ``capped`` True when the cap stopped it.
    """
    import ompl.geometric as og

    if path.getStateCount() < 3:
        return SimplifyOutcome(0, True, False, True, cap_s)
    ps = og.PathSimplifier(si)
    metric = si.getStateSpace().isMetricSpace()
    t_end = clock() + cap_s
    state = {"rounds": 0, "valid": True}

    def step(fn, *args):
        if clock() > t_end:
            raise _Capped
        return fn(*args)

    def repair() -> None:
        # OMPL's checkAndRepair; on a valid path it only checks it, as check() does. Its
        # std::pair result cannot be converted by the ompl 2.0.1 bindings (TypeError after the
        # repair ran), so the outcome is read with check().
        if step(path.check):
            return
        try:
            step(path.checkAndRepair, REPAIR_ATTEMPTS)
        except TypeError:
            pass
        state["valid"] = bool(path.check()) and state["valid"]

    try:
        while state["rounds"] < MAX_ROUNDS:
            state["rounds"] += 1
            if metric:
                for _ in range(SHORTCUT_PASSES):
                    if not step(ps.partialShortcutPath, path):
                        break
                step(ps.smoothBSpline, path, BSPLINE_STEPS, path.length() / 100.0)
                repair()
            more = step(ps.reduceVertices, path)
            step(ps.collapseCloseVertices, path)
            for _ in range(REDUCE_PASSES):
                if not more:
                    break
                more = step(ps.reduceVertices, path)
            if metric:
                repair()
            if not more:
                return SimplifyOutcome(state["rounds"], True, False, state["valid"] or path.check(), cap_s)
    except _Capped:
        return SimplifyOutcome(state["rounds"], False, True, state["valid"] or path.check(), cap_s)
    return SimplifyOutcome(state["rounds"], False, False, state["valid"] or path.check(), cap_s)


class _Capped(Exception):
    """The safety-net cap was reached between two steps."""
