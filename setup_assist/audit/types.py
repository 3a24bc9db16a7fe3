"""Result and option types of the SRDF audit (frozen dataclasses).

An audit judges every ``<disable_collisions>`` entry of an SRDF against the current URDF:
is switching off collision checking for that pair still justified? The answer is one
:class:`EntryAudit` per entry, collected in an :class:`AuditReport`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from setup_assist.collision.search.types import Contact

Geometry = Literal["mesh", "hull", "decomposed"]

#: Every verdict, most severe first (the table and JSON are sorted in this order).
VERDICTS = (
    "unsafe",  # the pair collides on the URDF's collision geometry: here is a configuration
    "near_miss",  # no collision found, but the pair comes closer than the margin
    "hides_collisions",  # Default / Always / User: justified, but the pair collides elsewhere (severity by rate)
    "not_adjacent",  # reason Adjacent, but the links are no longer adjacent
    "not_default",  # reason Default, but the pair no longer collides in the default state
    "not_always",  # reason Always, but the pair is no longer (almost) always in collision
    "missing_link",  # a link of the entry does not exist in the URDF
    "no_geometry",  # a link of the entry has no collision geometry (the entry does nothing)
    "duplicate",  # the pair was already listed earlier in the SRDF (or pairs a link with itself)
    "hull_only",  # collides only on conservative geometry (hulls); not on the URDF's meshes
    "user",  # reason User (a deliberate human choice): not searched unless asked
    "confirmed",  # disabling is justified: adjacent / default / always, or no collision found
)
Verdict = Literal[
    "unsafe",
    "near_miss",
    "hides_collisions",
    "not_adjacent",
    "not_default",
    "not_always",
    "missing_link",
    "no_geometry",
    "duplicate",
    "hull_only",
    "user",
    "confirmed",
]
#: Verdicts that say the entry no longer matches the robot (the entry is stale).
STALE_VERDICTS = frozenset({"not_adjacent", "not_default", "not_always", "missing_link", "no_geometry", "duplicate"})

#: Reasons whose entries get a witness search (see docs/audit.md). ``None`` = no reason attribute.
SEARCHED_REASONS = ("Never", None)


#: ``hides_collisions`` severity by the share of uniform samples in which the pair collides on the meshes.
SEVERITY_LEVELS = (("high", 0.01), ("medium", 0.001), ("low", 0.0))
#: A Default entry colliding in at least this share overlaps by construction (the matrix keeps it Default).
OVERLAP_FRACTION = 0.5


def hide_severity(fraction: float) -> str:
    """``high`` (>= 1 %), ``medium`` (>= 0.1 %) or ``low`` for a pair colliding in ``fraction`` of samples."""
    return next(name for name, lo in SEVERITY_LEVELS if fraction >= lo)


def severity_rank(verdict: str) -> int:
    """Position of ``verdict`` in :data:`VERDICTS` (0 = most severe)."""
    return VERDICTS.index(verdict)


@dataclass(frozen=True, slots=True)
class AuditOptions:
    """How hard to look, and where.

    Attributes:
        samples: Uniform samples of stage 1 (the ACM sampler, all pairs at once).
        seed: Seed of every random step; same inputs + seed = same report.
        geometry: Geometry the search runs on. Witnesses are always re-verified on ``mesh``
            (the URDF's collision geometry, what MoveIt checks) before an entry is called unsafe.
        backend: Collision backend of the ACM stage (``coal`` or ``fcl``).
        margin: [m] closest approach below which a collision-free pair is a near miss.
        restarts: Random restarts of the targeted search per pair (stage 2).
        max_iter: Local optimiser iterations per restart.
        budget_s: [s] wall-clock cap of the whole targeted search (stage 2); None = no cap.
            The search is bounded by ``restarts`` and ``max_iter``: results are deterministic
            unless this cap cuts it short (recorded per entry as ``budget_exhausted``).
        jobs: Worker processes (None = all cores).
        min_depth: [m] once a search finds a collision, it keeps pushing until the penetration
            reaches this depth (or the optimiser stops), so witnesses are not razor-thin.
        check_user: Also search ``User`` entries (and reasons MoveIt does not know).
        min_collision_fraction: Always threshold of the ACM stage.
        decomposition: For ``geometry="decomposed"``: the convex decomposition (``.pieces``).
        patience: The search gives up on a pair after this many restarts in a row without
            improvement while it stays more than 5 cm apart (see
            :func:`~setup_assist.collision.search.minimize.minimize_signed_distance`).
        executor: Where stage 1's sampling runs (:mod:`setup_assist.executors`; None = local, ``jobs``).
        max_evaluations: Cap on each pair's distance evaluations in the targeted search (None =
            none). Unlike ``budget_s`` it gives the same report on any machine under any load; a
            pair it cuts short is ``budget_exhausted`` too (see docs/audit.md).
    """

    samples: int = 10_000
    seed: int = 0
    geometry: Geometry = "hull"
    backend: str = "coal"
    margin: float = 0.005
    restarts: int = 32
    max_iter: int = 60
    budget_s: float | None = 60.0
    jobs: int | None = None
    min_depth: float = 1e-3
    check_user: bool = False
    min_collision_fraction: float = 0.95
    decomposition: Any = field(default=None, compare=False, repr=False)
    patience: int = 4
    executor: Any = field(default=None, compare=False, repr=False)
    max_evaluations: int | None = None

    def __post_init__(self) -> None:
        if self.samples < 0:
            raise ValueError(f"samples must be >= 0, got {self.samples}")
        if self.geometry not in ("mesh", "hull", "decomposed"):
            raise ValueError(f"geometry must be one of mesh, hull, decomposed; got {self.geometry!r}")
        if self.backend not in ("coal", "fcl"):
            raise ValueError(f"backend must be coal or fcl, got {self.backend!r}")
        if not self.margin >= 0.0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")
        if self.restarts < 0 or self.max_iter < 1:
            raise ValueError("restarts must be >= 0 and max_iter >= 1")
        if self.budget_s is not None and not self.budget_s >= 0.0:
            raise ValueError(f"budget_s must be >= 0, got {self.budget_s}")
        if self.max_evaluations is not None and self.max_evaluations < 1:
            raise ValueError(f"max_evaluations must be >= 1, got {self.max_evaluations}")
        if self.jobs is not None and self.jobs < 1:
            raise ValueError(f"jobs must be >= 1, got {self.jobs}")
        if not 0.0 < self.min_collision_fraction <= 1.0:
            raise ValueError(f"min_collision_fraction must be in (0, 1], got {self.min_collision_fraction}")


@dataclass(frozen=True, slots=True)
class EntryAudit:
    """The verdict on one ``<disable_collisions>`` entry.

    Attributes:
        link1, link2, reason: As written in the SRDF (``reason`` None when absent).
        line: Line of the entry in the SRDF.
        verdict: One of :data:`VERDICTS`.
        message: One sentence saying why.
        current_reason: What the ACM stage calls the pair now (``Adjacent``, ``Default``,
            ``Always``, ``Never``; None = collides sometimes; ``""`` when not computed).
        witness: ``{joint: value}`` (all active joints) of a colliding configuration
            (unsafe, hull_only) or None.
        contact: Where the witness collides (None without a witness).
        closest: ``{joint: value}`` of the closest collision-free configuration found
            (near misses and confirmed searched entries) or None.
        min_distance: [m] closest approach found (negative: penetration depth of the witness,
            0 when its depth is not measurable);
            None when not measured.
        samples: Uniform samples the pair was checked in (stage 1).
        p_upper_95: 95 % upper bound on the probability that a uniformly random
            configuration puts the pair in collision, ``1 - 0.05**(1/samples)``, for entries
            never seen colliding in uniform samples (None otherwise).
        collisions: How many of the ``samples`` collided.
        searched: Whether the entry got a witness search.
        search_evaluations: Distance evaluations of the targeted search (stage 2).
        found_by: ``sampling`` / ``targeted`` / ``default_state`` for witnesses, else None.
        budget_exhausted: The time cap cut this entry's targeted search short.
        hidden_collisions: Default / Always / User entries: uniform samples in which the pair
            collides on the meshes (what disabling it hides), of ``hidden_samples``; None when
            not measured.
        hidden_samples: See ``hidden_collisions``.
        severity: ``hides_collisions`` only: ``high``/``medium``/``low`` (:func:`hide_severity`).
    """

    link1: str
    link2: str
    reason: str | None
    line: int | None
    verdict: str
    message: str
    current_reason: str | None = ""
    witness: dict[str, float] | None = None
    contact: Contact | None = None
    closest: dict[str, float] | None = None
    min_distance: float | None = None
    samples: int = 0
    p_upper_95: float | None = None
    collisions: int = 0
    searched: bool = False
    search_evaluations: int = 0
    found_by: str | None = None
    budget_exhausted: bool = False
    hidden_collisions: int | None = None
    hidden_samples: int | None = None
    severity: str | None = None

    @property
    def hidden_fraction(self) -> float | None:
        """``hidden_collisions / hidden_samples`` or None."""
        if self.hidden_collisions is None or not self.hidden_samples:
            return None
        return self.hidden_collisions / self.hidden_samples

    @property
    def key(self) -> tuple[str, str]:
        """The pair sorted (``link1 < link2``)."""
        return (self.link1, self.link2) if self.link1 <= self.link2 else (self.link2, self.link1)

    def to_dict(self) -> dict:
        """JSON form (the fields of the issue plus the extras above)."""
        return {
            "link1": self.link1,
            "link2": self.link2,
            "reason": self.reason,
            "line": self.line,
            "verdict": self.verdict,
            "message": self.message,
            "current_reason": self.current_reason if self.current_reason != "" else None,
            "witness": self.witness,
            "contact": self.contact.to_dict() if self.contact else None,
            "closest": self.closest,
            "min_distance": self.min_distance,
            "samples": self.samples,
            "p_upper_95": self.p_upper_95,
            "collisions": self.collisions,
            "searched": self.searched,
            "search_evaluations": self.search_evaluations,
            "found_by": self.found_by,
            "budget_exhausted": self.budget_exhausted,
            "hidden_collisions": self.hidden_collisions,
            "hidden_samples": self.hidden_samples,
            "hidden_fraction": None if self.hidden_fraction is None else round(self.hidden_fraction, 6),
            "severity": self.severity,
        }


@dataclass(frozen=True)
class AuditReport:
    """Every entry's verdict plus what produced them.

    Attributes:
        robot: URDF robot name.
        srdf_path: The audited SRDF.
        srdf_robot: ``<robot name>`` of the SRDF.
        entries: One per ``disable_collisions`` entry, in file order.
        options: The options used.
        uniform_samples: Samples of stage 1.
        diagnostics: Non-fatal findings (SRDF for another robot, ...).
        timing: [s] per phase (``sampling``, ``search``, ``verify``, ``total``): the only
            field that differs between runs with the same seed.
    """

    robot: str
    srdf_path: str | None
    srdf_robot: str
    entries: tuple[EntryAudit, ...]
    options: AuditOptions
    uniform_samples: int = 0
    diagnostics: tuple = ()
    timing: dict = field(default_factory=dict, compare=False)

    @property
    def unsafe(self) -> tuple[EntryAudit, ...]:
        """Entries whose pair collides on the URDF's collision geometry."""
        return tuple(e for e in self.entries if e.verdict == "unsafe")

    @property
    def has_unsafe(self) -> bool:
        """Whether any entry is unsafe (exit code 1)."""
        return any(e.verdict == "unsafe" for e in self.entries)

    def counts(self) -> dict[str, int]:
        """``{verdict: count}`` over the entries (verdicts that occur only)."""
        out: dict[str, int] = {}
        for e in self.entries:
            out[e.verdict] = out.get(e.verdict, 0) + 1
        return {v: out[v] for v in VERDICTS if v in out}

    def sorted_entries(self) -> list[EntryAudit]:
        """Entries by severity, then by pair, then by line."""
        return sorted(self.entries, key=lambda e: (severity_rank(e.verdict), e.key, e.line or 0))
