"""OMPL planning under path constraints: joint-space rejection, or OMPL's ProjectedStateSpace.

What MoveIt's OMPL interface does with ``path_constraints`` (planning_context_manager.cpp,
model_based_planning_context.cpp, ompl_constraints.cpp) and what this module does:

* Every state the planner checks must satisfy the constraints (MoveIt's StateValidityChecker
  calls ``KinematicConstraintSet::decide``). Here: :class:`~setup_assist.runtime.validity.StateValidity`
  with ``constraints`` (the same test, batched), so motions, the dense re-check and IK all honour them.
* Joint constraints: MoveIt samples with a JointConstraintSampler inside the allowed intervals.
  Here the planner's bounds of a constrained (non-continuous) joint are narrowed to its interval,
  so uniform sampling samples only there.
* Position / orientation constraints: with ``enforce_constrained_state_space: true`` for the group
  in ompl_planning.yaml (and one position and/or one orientation constraint), MoveIt plans in
  OMPL's ``ProjectedStateSpace`` (sampled states and every interpolated state are projected onto
  the constraint by Newton steps). Without it, MoveIt plans in its PoseModelStateSpace when the
  group has an IK solver (interpolating tip poses and solving IK), else in joint space with
  rejection (``enforce_joint_model_state_space: true`` forces that). Here: the ProjectedStateSpace
  of OMPL's Python bindings in both cases when the group has a kinematics.yaml entry (unless
  ``enforce_joint_model_state_space``, or the group has no more joints than 3 per constraint),
  else joint-space rejection. The projection's function is
  the real constraint (MoveIt's own constraint function, used only under
  ``enforce_constrained_state_space``, approximates an orientation constraint by the rotation
  vector within twice each tolerance and supports box regions only, then rejects what violates
  the real constraint): here it is the amount each error exceeds its tolerance shrunk by
  :data:`MARGIN`, so projected states satisfy the real constraint with a little room for the
  time parameterization's blends.
"""

from __future__ import annotations

import math

import numpy as np

from setup_assist.runtime.ompl_planners import weak_call

#: Projection targets ``tolerance × (1 - MARGIN)`` so that blends and chords stay inside.
MARGIN = 0.15
#: Newton's stopping residual of the projection (OMPL's default 1e-4; the margin leaves room).
PROJECTION_TOLERANCE = 1e-3
#: Finite-difference step of the constraint Jacobian [rad]/[m].
FD_STEP = 1e-6


def constraint_mode(pm, group: str, constraints) -> str | None:
    """``projected``, ``rejection`` or None (no constraints) for a group's OMPL problem."""
    if not constraints:
        return None
    if not (constraints.position or constraints.orientation):
        return "rejection"
    gs = pm.group_planners.get(group)
    extra = gs.extra if gs is not None else {}
    if 3 * (len(constraints.position) + len(constraints.orientation)) >= len(pm.group(group).variables):
        return "rejection"  # OMPL's projected space needs a manifold of positive dimension
    if _flag(extra.get("enforce_constrained_state_space")):
        return "projected"
    if _flag(extra.get("enforce_joint_model_state_space")):
        return "rejection"
    return "projected" if group in pm.kinematics else "rejection"


def _flag(v) -> bool:
    return v is True or (isinstance(v, str) and v.strip().lower() == "true")


def narrow_bounds(pm, constraints, idx, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Planner bounds of constrained non-continuous joints narrowed to their allowed interval."""
    if not constraints:
        return lo, hi
    lo, hi = lo.copy(), hi.copy()
    col = {int(j): k for k, j in enumerate(idx)}
    for c in constraints.joint:
        k = col.get(c.index)
        if k is None or c.continuous:
            continue
        a, b = max(lo[k], c.position - c.tolerance_below), min(hi[k], c.position + c.tolerance_above)
        if a <= b:
            lo[k], hi[k] = a, b
    return lo, hi


class ConstraintPenalty:
    """Penalties (3 per position / orientation constraint) ≥ 0, zero where the constraint holds
    with the margin; batched over configurations of the group's variables."""

    def __init__(self, pm, constraints, base: np.ndarray, idx):
        self.pm = pm
        self.c = constraints
        self.base = np.asarray(base, dtype=float)
        self.idx = np.asarray(idx)
        self.m = 3 * (len(constraints.position) + len(constraints.orientation))
        links = [c.link_index for c in (*constraints.position, *constraints.orientation)]
        links += [c.frame_index for c in (*constraints.position, *constraints.orientation) if c.frame_index is not None]
        from setup_assist.runtime.constraints import LinkPoses

        self.fk = LinkPoses(pm, links)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        Q = np.repeat(self.base[None], len(X), axis=0)
        Q[:, self.idx] = X
        T = self.fk.forward(Q)
        out = np.zeros((len(X), self.m))
        k = 0
        for c in self.c.position:
            P = c.points(T)
            best = None
            for r in c.regions:
                e = _region_excess(r, P)
                best = e if best is None else np.where(e.sum(axis=1, keepdims=True) < best.sum(axis=1, keepdims=True), e, best)
            out[:, k : k + 3] = best
            k += 3
        for c in self.c.orientation:
            tol = np.minimum(np.asarray(c.tolerance), math.pi) * (1.0 - MARGIN)
            out[:, k : k + 3] = np.maximum(0.0, c.errors_fk(T) - tol)
            k += 3
        return out

    def one(self, x: np.ndarray) -> np.ndarray:
        """:meth:`__call__` for one configuration (the same values, without batch overhead)."""
        q = self.base.copy()
        q[self.idx] = x
        P = self.fk.single(q)
        out = np.empty(self.m)
        k = 0
        for c in self.c.position:
            T = P[c.link_index]
            p = T[:3, :3] @ c.offset + T[:3, 3]
            if c.frame_index is not None:
                F = P[c.frame_index]
                p = F[:3, :3].T @ (p - F[:3, 3])
            best = None
            for r in c.regions:
                e = _region_excess(r, p[None])[0]
                if best is None or e.sum() < best.sum():
                    best = e
            out[k : k + 3] = best
            k += 3
        for c in self.c.orientation:
            Rf = None if c.frame_index is None else P[c.frame_index][:3, :3]
            e = c.errors_one(P[c.link_index][:3, :3], Rf)
            for a in range(3):
                t = min(c.tolerance[a], math.pi) * (1.0 - MARGIN)
                out[k + a] = e[a] - t if e[a] > t else 0.0
            k += 3
        return out

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Forward differences, the ``n + 1`` configurations in one batch."""
        n = len(x)
        X = np.repeat(np.asarray(x, dtype=float)[None], n + 1, axis=0)
        X[1:] += FD_STEP * np.eye(n)
        F = self(X)
        return ((F[1:] - F[0]) / FD_STEP).T


def _region_excess(r, P: np.ndarray) -> np.ndarray:
    from setup_assist.runtime.constraints import BOX, SPHERE

    local = (P - r.pose[:3, 3]) @ r.pose[:3, :3]
    d = np.asarray(r.dims)
    out = np.zeros((len(P), 3))
    if r.kind == BOX:
        out[:] = np.maximum(0.0, np.abs(local) - d / 2.0 * (1.0 - MARGIN))
    elif r.kind == SPHERE:
        out[:, 0] = np.maximum(0.0, np.linalg.norm(local, axis=1) - d[0] * (1.0 - MARGIN))
    else:  # cylinder (height, radius) about z
        out[:, 0] = np.maximum(0.0, np.hypot(local[:, 0], local[:, 1]) - d[1] * (1.0 - MARGIN))
        out[:, 2] = np.maximum(0.0, np.abs(local[:, 2]) - d[0] / 2.0 * (1.0 - MARGIN))
    return out


def make_ompl_constraint(penalty: ConstraintPenalty, n: int):
    """An ``ompl.base.Constraint`` evaluating ``penalty`` (function and finite-difference Jacobian)."""
    import ompl.base as ob

    class _Constraint(ob.Constraint):
        def __init__(self):
            super().__init__(n, penalty.m)
            self.penalty = penalty

        def function(self, x, out):
            out[:] = self.penalty.one(np.asarray(x))

        def jacobian(self, x, out):
            out[:, :] = self.penalty.jacobian(np.asarray(x))

    return _Constraint()


class ProjectedProblem:
    """OMPL objects for one group in OMPL's ProjectedStateSpace (same interface as the planner's
    joint-space problem: ``si``, ``ss``, ``space``, ``seg``, ``n``, ``idx``, ``state``, ``values``,
    ``motion_valid``)."""

    def __init__(self, pm, group: str, base: np.ndarray, validity, lvsf: float, lo: np.ndarray, hi: np.ndarray):
        import ompl.base as ob
        import ompl.geometric as og

        g = pm.group(group)
        self.idx = g.indices
        self.n = len(self.idx)
        self.base = np.array(base, dtype=float)
        self.validity = validity
        amb = ob.RealVectorStateSpace(self.n)
        b = ob.RealVectorBounds(self.n)
        for i in range(self.n):
            b.setLow(i, float(lo[i]))
            b.setHigh(i, float(hi[i]))
        amb.setBounds(b)
        self.ambient = amb
        self.constraint = make_ompl_constraint(ConstraintPenalty(pm, validity.constraints, base, self.idx), self.n)
        # Newton stops within PROJECTION_TOLERANCE of the margin: still inside the real tolerance
        self.constraint.setTolerance(PROJECTION_TOLERANCE)
        self.space = ob.ProjectedStateSpace(amb, self.constraint)
        self.space.setLongestValidSegmentFraction(min(max(lvsf, 1e-9), 0.999))
        self.si = ob.ConstrainedSpaceInformation(self.space)
        self.ss = og.SimpleSetup(self.si)
        self.ss.setStateValidityChecker(weak_call(self, "_state_valid"))
        self.seg = lvsf * amb.getMaximumExtent()
        # the projection's own step: a fraction of the segment length, so geodesics are dense
        self.space.setDelta(max(1e-3, min(0.05, self.seg)))

    def full(self, x) -> np.ndarray:
        q = self.base.copy()
        q[self.idx] = x
        return q

    def values(self, s) -> list[float]:
        return [self.space.getValueAddressAtIndex(s, i) for i in range(self.n)]

    def _state_valid(self, s) -> bool:
        return bool(self.validity.valid(self.full(self.values(s))[None])[0])

    def motion_valid(self, s1, s2) -> bool:
        """The straight joint-space line checked at OMPL's resolution (the simplifier's shortcut test)."""
        return self.validity.line_valid(self.base, self.idx, self.values(s1), self.values(s2), self.seg)

    def state(self, x):
        s = self.space.allocState()
        s.copy([float(v) for v in x])
        return s

    def densify_path(self, path) -> None:
        """States along the manifold between the waypoints (OMPL's geodesic interpolation)."""
        path.interpolate()
