"""Falsify Never candidates with the targeted search (one implementation for the matrix and the audit).

The collision stage writes ``Never`` only after uniform sampling *and* this search failed to
find a collision. It is the very search ``setup-assist audit`` runs on a Never entry
(:class:`~setup_assist.collision.search.searcher.PairSearcher`: the joints on the kinematic path between the
two links, random restarts, a projected-gradient optimiser on the signed distance, the same
per-pair generator :func:`~setup_assist.collision.search.searcher.pair_rng`), so with the same seed and
restarts an audit of the generated SRDF repeats the falsification exactly, and cannot call a
Never we wrote unsafe unless it spends more restarts, more samples or another geometry.

The search runs on the Never geometry (an outer bound of what MoveIt checks: hulls, or covering
convex pieces). A collision found there refutes the Never whether or not the URDF's meshes
confirm it (a Never must hold on the outer bound); the mesh check only says how real it is.

Determinism: no time limit; the budget is ``restarts`` x ``max_iter`` per pair (the audit's
defaults in the collision stage: 32 x 60, patience 4), and every pair has its own generator, so
results do not depend on ``jobs``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from setup_assist.collision.search.run import run_searches
from setup_assist.collision.search.searcher import make_searcher
from setup_assist.collision.search.types import SearchOptions, Task
from setup_assist.model import RobotModel


@dataclass(frozen=True, slots=True)
class Falsification:
    """The targeted search's result for one Never candidate.

    Attributes:
        link1, link2: The pair (``link1 < link2``).
        collides: A collision was found on the search geometry: the pair is not Never.
        witness: ``(n_dof,)`` colliding configuration (active joints, model order), or None.
        witness_geometry: ``mesh`` when the URDF's meshes collide there too, else the search
            geometry (``hull``/``decomposed``); None without a witness.
        depth: [m] penetration depth at the witness measured on ``witness_geometry`` (None
            when not measurable there).
        element1, element2: Colliding collision elements (labels), or None.
        closest_distance: [m] closest approach found without collision (None with a witness).
        evaluations: Distance evaluations the search spent.
    """

    link1: str
    link2: str
    collides: bool
    witness: tuple[float, ...] | None
    witness_geometry: str | None
    depth: float | None
    element1: str | None
    element2: str | None
    closest_distance: float | None
    evaluations: int


def falsify_pairs(
    model: RobotModel,
    pairs: list[tuple[str, str]],
    *,
    geometry: str = "hull",
    backend: str = "coal",
    decomposition: Any = None,
    seed: int = 0,
    restarts: int = 32,
    max_iter: int = 60,
    patience: int = 4,
    jobs: int = 1,
    on_progress: Callable[[int, int], None] | None = None,
    universe: list[tuple[str, str]] | None = None,
    mesh_checker: Any = None,
    executor: Any = None,
) -> list[Falsification]:
    """Run the targeted search on every pair of ``pairs`` (one result each, same order).

    Args:
        model: The robot (meshes loaded).
        pairs: Never candidates, ``(link1, link2)`` with ``link1 < link2``.
        geometry: The Never geometry the search runs on.
        backend: ``coal`` or ``fcl``.
        decomposition: For ``geometry="decomposed"``.
        seed: Seed of the per-pair generators (the collision stage's seed).
        restarts: Restarts per pair (the audit's ``--restarts``).
        max_iter: Optimiser iterations per restart.
        patience: Restarts without improvement after which a far-apart pair (> 5 cm) is left.
        jobs: Worker processes.
        on_progress: ``callback(done_pairs, total_pairs)``.
        universe: The pairs of ``mesh_checker`` (a superset of ``pairs``; default ``pairs``).
        mesh_checker: A :class:`~setup_assist.collision.search.checking.PairChecker` on the meshes for
            ``universe`` to reuse (default: one built on first use).
        executor: A remote executor (Dask) to run the searches on (None or local: ``jobs``
            forked processes); the results are the same.
    """
    if not pairs:
        return []
    opts = SearchOptions(
        seed=int(seed),
        backend=backend,
        restarts=int(restarts),
        max_iter=int(max_iter),
        patience=int(patience),
        decomposition=decomposition,
    )
    universe = list(universe or pairs)
    index = {p: i for i, p in enumerate(universe)}
    searcher = make_searcher(model, universe, geometry, opts, mesh=mesh_checker)
    tasks = [Task(index[(a, b)], a, b, None, None) for a, b in pairs]
    outcomes = run_searches(searcher, tasks, jobs=jobs, on_progress=on_progress, executor=executor)
    out = []
    for (a, b), o in zip(pairs, outcomes):
        # a witness confirmed on the meshes, else one on the search geometry only, else none
        q, c, where = (
            (o.witness, o.contact, "mesh") if o.witness is not None else (o.hull_witness, o.hull_contact, geometry)
        )
        if q is not None:
            out.append(
                Falsification(
                    a,
                    b,
                    True,
                    tuple(q),
                    where,
                    c.depth if c else None,
                    c.element1 if c else None,
                    c.element2 if c else None,
                    None,
                    o.evaluations,
                )
            )
        else:
            d = o.min_distance
            out.append(
                Falsification(
                    a,
                    b,
                    False,
                    None,
                    None,
                    None,
                    None,
                    None,
                    None if d is None or not np.isfinite(d) else float(d),
                    o.evaluations,
                )
            )
    return out
