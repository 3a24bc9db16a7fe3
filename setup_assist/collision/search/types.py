"""Types of the targeted search: its options, one pair's task and outcome, and where a witness collides.

The search (:mod:`setup_assist.collision.search`) is shared by the collision matrix's
falsification of Never candidates and by ``setup-assist audit``; these types are what both
give it and get back (frozen, picklable: they cross to worker processes and Dask workers).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, slots=True)
class SearchOptions:
    """How hard the targeted search looks at one pair.

    Attributes:
        seed: Seed of the per-pair generators (:func:`~setup_assist.collision.search.searcher.pair_rng`).
        backend: Collision backend (``coal`` or ``fcl``).
        restarts: Random restarts per pair.
        max_iter: Local optimiser iterations per restart.
        patience: Restarts in a row without improvement after which a far-apart pair is left
            (see :func:`~setup_assist.collision.search.minimize.minimize_signed_distance`).
        min_depth: [m] once a collision is found, push on until the penetration reaches this.
        margin: [m] a collision-free pair closer than this on the search geometry is re-measured
            on the meshes (a near miss).
        decomposition: For the ``decomposed`` geometry: the convex decomposition (``.pieces``).
        max_evaluations: Cap on one pair's distance evaluations (the search and the mesh
            refinement together; a search that follows single shape pairs adds one final
            evaluation of the whole pair); None = only ``restarts`` x ``max_iter`` bound it. A
            capped search is marked ``exhausted``, like one cut by a deadline, but unlike a
            time cap the count does not depend on the machine or its load.
    """

    seed: int = 0
    backend: str = "coal"
    restarts: int = 32
    max_iter: int = 60
    patience: int = 4
    min_depth: float = 1e-3
    margin: float = 0.005
    decomposition: Any = field(default=None, compare=False, repr=False)
    max_evaluations: int | None = None


@dataclass(frozen=True, slots=True)
class Task:
    """One pair to search: its index in the checkers and, if stage 1 has one, a colliding sample."""

    index: int  # pair index in the checkers
    link1: str
    link2: str
    stage1_witness: tuple[float, ...] | None  # a colliding sample of stage 1 (search geometry)
    stage1_by: str | None  # sampling / default_state


@dataclass(frozen=True, slots=True)
class Contact:
    """Where a witness collides.

    Attributes:
        depth: [m] penetration depth (>= 0), or None when not measurable (overlapping triangle
            meshes without a penetrating convex counterpart).
        element1: Label of the colliding collision element of ``link1`` (e.g. ``link3[0]``).
        element2: Label of the colliding collision element of ``link2``.
        geometry: Geometry the elements were found colliding on (``mesh`` for an unsafe verdict).
        depth_geometry: Geometry the depth was measured on: triangle meshes have no
            penetration depth, so for mesh contacts it comes from the search geometry (hulls)
            in the same configuration when that penetrates.
    """

    depth: float | None
    element1: str
    element2: str
    geometry: str
    depth_geometry: str = ""

    def describe(self) -> str:
        """``a x b, 1.23 mm deep (hull)`` or ``a x b, overlapping``."""
        if self.depth is None:
            return f"{self.element1} x {self.element2}, overlapping"
        return f"{self.element1} x {self.element2}, {self.depth * 1000:.2f} mm deep ({self.depth_geometry or self.geometry})"

    def to_dict(self) -> dict:
        """JSON form."""
        return {
            "depth": self.depth,
            "element1": self.element1,
            "element2": self.element2,
            "geometry": self.geometry,
            "depth_geometry": (self.depth_geometry or self.geometry) if self.depth is not None else None,
        }


@dataclass(frozen=True, slots=True)
class Outcome:
    """What the search found for one pair (see :meth:`~setup_assist.collision.search.searcher.PairSearcher.run`)."""

    witness: tuple[float, ...] | None = None
    contact: Contact | None = None
    found_by: str | None = None
    hull_witness: tuple[float, ...] | None = None
    hull_contact: Contact | None = None
    min_distance: float | None = None
    closest: tuple[float, ...] | None = None
    evaluations: int = 0
    exhausted: bool = False
