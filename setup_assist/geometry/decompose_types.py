"""The decomposition stage's options and results (frozen, JSON round-trippable).

:class:`DecomposeOptions` goes into :func:`~setup_assist.geometry.decompose.decompose_robot`;
:class:`DecompositionResult` (one :class:`ElementReport` per mesh element) comes out.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.geometry.hull import ConvexPiece
from setup_assist.model.types import RobotModel


@dataclass(frozen=True)
class DecomposeOptions:
    """Options of :func:`decompose_robot`.

    Attributes:
        threshold: CoACD concavity threshold (smaller: more, tighter pieces); CoACD's default.
        max_pieces: At most this many pieces per mesh (CoACD ``max_convex_hull``); None: no limit.
        max_vertices_per_piece: Cap on each piece's vertices (CoACD ``decimate`` +
            ``max_ch_vertex``; decimated pieces may cut slightly into the mesh); None: no cap.
        face_cap: Meshes with more faces are simplified (quadric decimation) to this many
            before CoACD; the fidelity is still measured against the full mesh.
        time_budget_s: Per-mesh budget for analysis + CoACD [s]; over it, the worker is killed
            and the mesh falls back to its hull (recorded). None: no limit.
        convex_tolerance: A mesh with ``hull volume / volume <= 1 + tol`` (open meshes: no
            vertex deeper than ``tol`` × its size below the hull) is convex: its hull is used.
        jobs: Worker processes (None: one per CPU).
        cache_dir: Cache root (None: ``$XDG_CACHE_HOME/setup_assist``, i.e. ``~/.cache/setup_assist``).
        use_cache: Read and write the cache.
        seed: CoACD seed, also seeds the fidelity sampling.
        fidelity_samples: Points sampled per surface for the distance figures.
        max_uncovered: When the original mesh sticks out of the CoACD pieces by more than this
            fraction of its size (``uncovered_max``), the pieces are rejected and the hull is
            used (fallback ``uncovered``): pieces that miss part of the link could hide real
            contacts. Above 1 % a warning is recorded either way.
    """

    threshold: float = 0.05
    max_pieces: int | None = None
    max_vertices_per_piece: int | None = None
    face_cap: int = 20000
    time_budget_s: float | None = 120.0
    convex_tolerance: float = 0.02
    jobs: int | None = None
    cache_dir: str | Path | None = None
    use_cache: bool = True
    seed: int = 0
    fidelity_samples: int = 2000
    max_uncovered: float = 0.05

    def __post_init__(self) -> None:
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold}")
        if self.max_pieces is not None and self.max_pieces < 1:
            raise ValueError(f"max_pieces must be >= 1, got {self.max_pieces}")
        if self.max_vertices_per_piece is not None and self.max_vertices_per_piece < 4:
            raise ValueError(f"max_vertices_per_piece must be >= 4, got {self.max_vertices_per_piece}")
        if self.face_cap < 100:
            raise ValueError(f"face_cap must be >= 100, got {self.face_cap}")
        if self.time_budget_s is not None and self.time_budget_s <= 0.0:
            raise ValueError(f"time_budget_s must be positive, got {self.time_budget_s}")
        if self.convex_tolerance < 0.0:
            raise ValueError(f"convex_tolerance must be >= 0, got {self.convex_tolerance}")
        if self.jobs is not None and self.jobs < 1:
            raise ValueError(f"jobs must be >= 1, got {self.jobs}")
        if self.max_uncovered < 0.0:
            raise ValueError(f"max_uncovered must be >= 0, got {self.max_uncovered}")
        if self.fidelity_samples < 1:
            raise ValueError(f"fidelity_samples must be >= 1, got {self.fidelity_samples}")

    def result_fields(self) -> dict[str, Any]:
        """The options that change the pieces or the figures (the cache key's options)."""
        return {
            "threshold": float(self.threshold),
            "max_pieces": self.max_pieces,
            "max_vertices_per_piece": self.max_vertices_per_piece,
            "face_cap": int(self.face_cap),
            "convex_tolerance": float(self.convex_tolerance),
            "seed": int(self.seed),
            "fidelity_samples": int(self.fidelity_samples),
            "max_uncovered": float(self.max_uncovered),
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict of every option."""
        d = asdict(self)
        d["cache_dir"] = None if self.cache_dir is None else str(self.cache_dir)
        return d


@dataclass(frozen=True)
class ElementReport:
    """Fidelity report of one mesh collision element.

    Attributes:
        link: Link name.
        index: Collision element index in the link.
        mesh_path: The mesh file.
        scale: Scale applied to it.
        method: ``coacd``, ``convex`` (already convex: its hull), ``convex-parts`` (several
            closed shells, each convex: one hull each) or ``hull`` (fallback).
        fallback: Why the hull replaced a decomposition (None if it did not).
        fallback_kind: ``flat``, ``timeout``, ``coacd-error``, ``no-pieces`` or ``uncovered``.
        pieces: Number of convex pieces.
        vertices: Total vertices over the pieces.
        max_piece_vertices: Vertices of the largest piece.
        faces: Faces of the (cleaned) mesh.
        faces_decomposed: Faces given to CoACD after simplification (None if not run).
        watertight: Whether the mesh is closed (its volume is known).
        original_volume: Mesh volume [m³] if watertight.
        hull_volume: Volume of its single convex hull [m³].
        union_volume: Volume of the union of the pieces [m³] (exact boolean union).
        outward_max: Sampled max distance [m] of the pieces' union surface from the original
            surface (how far the approximation pushes the surface out).
        outward_mean: Mean of that distance [m].
        hull_outward_max: Same as ``outward_max`` for the single hull [m].
        uncovered_max: Sampled max distance [m] of original surface points outside the pieces.
        time_s: Wall time spent on this mesh in this run [s] (0 for cache hits and repeats).
        coacd_s: Time CoACD took when the pieces were computed [s].
        cache_hit: The pieces came from the cache (or a decomposition directory).
        same_as: Label of an earlier element with the same mesh (decomposed once), if any.
        key: Cache key (mesh content + options + CoACD version).
        mesh_sha256: SHA-256 of the mesh file.
        diagnostics: Findings about this element.
    """

    link: str
    index: int
    mesh_path: str
    scale: tuple[float, float, float]
    method: str
    fallback: str | None
    fallback_kind: str | None
    pieces: int
    vertices: int
    max_piece_vertices: int
    faces: int
    faces_decomposed: int | None
    watertight: bool
    original_volume: float | None
    hull_volume: float
    union_volume: float
    outward_max: float
    outward_mean: float
    hull_outward_max: float
    uncovered_max: float
    time_s: float
    coacd_s: float
    cache_hit: bool
    same_as: str | None
    key: str
    mesh_sha256: str
    diagnostics: tuple[Diagnostic, ...] = ()

    @property
    def label(self) -> str:
        """``link[index]:mesh``."""
        return f"{self.link}[{self.index}]:mesh"

    @property
    def hull_ratio(self) -> float | None:
        """Hull volume / original volume (None if the original has no volume)."""
        return self.hull_volume / self.original_volume if self.original_volume else None

    @property
    def union_ratio(self) -> float | None:
        """Union-of-pieces volume / original volume (None if the original has no volume)."""
        return self.union_volume / self.original_volume if self.original_volume else None

    @property
    def union_hull_ratio(self) -> float | None:
        """Union-of-pieces volume / hull volume (always defined unless the hull is flat)."""
        return self.union_volume / self.hull_volume if self.hull_volume > 0.0 else None

    def to_dict(self, *, timing: bool = True) -> dict[str, Any]:
        """JSON-serialisable dict (``timing=False`` drops run-dependent fields)."""
        d = {
            "link": self.link,
            "index": self.index,
            "mesh_path": self.mesh_path,
            "scale": list(self.scale),
            "method": self.method,
            "fallback": self.fallback,
            "fallback_kind": self.fallback_kind,
            "pieces": self.pieces,
            "vertices": self.vertices,
            "max_piece_vertices": self.max_piece_vertices,
            "faces": self.faces,
            "faces_decomposed": self.faces_decomposed,
            "watertight": self.watertight,
            "original_volume": self.original_volume,
            "hull_volume": self.hull_volume,
            "union_volume": self.union_volume,
            "hull_ratio": self.hull_ratio,
            "union_ratio": self.union_ratio,
            "union_hull_ratio": self.union_hull_ratio,
            "outward_max": self.outward_max,
            "outward_mean": self.outward_mean,
            "hull_outward_max": self.hull_outward_max,
            "uncovered_max": self.uncovered_max,
            "same_as": self.same_as,
            "key": self.key,
            "mesh_sha256": self.mesh_sha256,
            "diagnostics": [x.to_dict() for x in self.diagnostics],
        }
        if timing:
            d.update(time_s=self.time_s, coacd_s=self.coacd_s, cache_hit=self.cache_hit)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any], *, cache_hit: bool = True) -> ElementReport:
        """Inverse of :meth:`to_dict` (timing fields default to a cache hit)."""
        return cls(
            link=d["link"],
            index=int(d["index"]),
            mesh_path=d["mesh_path"],
            scale=tuple(float(s) for s in d["scale"]),  # type: ignore[arg-type]
            method=d["method"],
            fallback=d["fallback"],
            fallback_kind=d["fallback_kind"],
            pieces=int(d["pieces"]),
            vertices=int(d["vertices"]),
            max_piece_vertices=int(d["max_piece_vertices"]),
            faces=int(d["faces"]),
            faces_decomposed=d["faces_decomposed"],
            watertight=bool(d["watertight"]),
            original_volume=d["original_volume"],
            hull_volume=float(d["hull_volume"]),
            union_volume=float(d["union_volume"]),
            outward_max=float(d["outward_max"]),
            outward_mean=float(d["outward_mean"]),
            hull_outward_max=float(d["hull_outward_max"]),
            uncovered_max=float(d["uncovered_max"]),
            time_s=float(d.get("time_s", 0.0)),
            coacd_s=float(d.get("coacd_s", 0.0)),
            cache_hit=bool(d.get("cache_hit", cache_hit)),
            same_as=d["same_as"],
            key=d["key"],
            mesh_sha256=d["mesh_sha256"],
            diagnostics=tuple(Diagnostic(**x) for x in d["diagnostics"]),
        )


@dataclass(frozen=True)
class DecompositionResult:
    """Convex pieces for every mesh collision element of a robot.

    Attributes:
        robot: Robot name.
        pieces: ``{(link, element index): pieces}``, each piece in the collision element's
            frame (the element's ``origin`` still applies) with the mesh scale applied.
            Primitive elements are not included (they are convex already).
        reports: One :class:`ElementReport` per mesh element, in model order.
        diagnostics: Every element's findings, in model order.
        options: The options used.
        coacd_version: Version of the ``coacd`` package.
        elapsed_s: Wall time of the whole call [s].
        source: ``computed``, or the decomposition directory it was loaded from.
    """

    robot: str
    pieces: dict[tuple[str, int], tuple[ConvexPiece, ...]]
    reports: tuple[ElementReport, ...]
    diagnostics: tuple[Diagnostic, ...]
    options: DecomposeOptions
    coacd_version: str
    elapsed_s: float
    source: str = "computed"
    _by_key: dict[tuple[str, int], ElementReport] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._by_key.update({(r.link, r.index): r for r in self.reports})

    def report(self, link: str, index: int = 0) -> ElementReport:
        """The report of element ``index`` of ``link`` (KeyError if it is not a mesh element)."""
        return self._by_key[(link, index)]

    def link_pieces(self, model: RobotModel, link: str) -> tuple[tuple[np.ndarray, ConvexPiece], ...]:
        """``(origin (4, 4) in the link frame, piece)`` for every piece of the link's mesh elements."""
        out = []
        for c in model.link(link).collisions:
            for p in self.pieces.get((link, c.index), ()):
                out.append((c.origin, p))
        return tuple(out)

    @property
    def n_pieces(self) -> int:
        """Total number of pieces."""
        return sum(len(v) for v in self.pieces.values())

    @property
    def cache_hits(self) -> int:
        """Elements whose pieces came from the cache."""
        return sum(1 for r in self.reports if r.cache_hit)

    def to_dict(self, *, timing: bool = True) -> dict[str, Any]:
        """JSON-serialisable summary (every report; no piece geometry)."""
        d: dict[str, Any] = {
            "robot": self.robot,
            "coacd_version": self.coacd_version,
            "options": {
                k: v for k, v in self.options.to_dict().items() if timing or k not in ("jobs", "cache_dir", "use_cache")
            },
            "elements": [r.to_dict(timing=timing) for r in self.reports],
            "totals": {
                "elements": len(self.reports),
                "pieces": self.n_pieces,
                "decomposed": sum(1 for r in self.reports if r.method == "coacd"),
                "convex": sum(1 for r in self.reports if r.method == "convex"),
                "convex_parts": sum(1 for r in self.reports if r.method == "convex-parts"),
                "fallbacks": sum(1 for r in self.reports if r.method == "hull"),
            },
            "diagnostics": [x.to_dict() for x in self.diagnostics],
        }
        if timing:
            d["totals"].update(cache_hits=self.cache_hits, elapsed_s=self.elapsed_s)
            d["source"] = self.source
        return d
