"""The ACM of a generated package: computed by the collision stage, or reused from the old SRDF.

Also the named-pose check: every pose we write must be within the joint limits (checked in
:mod:`.semantics`) and free of collisions between the pairs the ACM leaves enabled.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from setup_assist.errors import Diagnostic, SetupAssistError
from setup_assist.model import RobotModel
from setup_assist.srdf import REASONS, DisabledPair, Srdf

log = logging.getLogger(__name__)


class PoseCollisionError(SetupAssistError):
    """A named pose puts links in collision.

    Attributes:
        group: The pose's group.
        pose: The pose's name.
        pairs: ``(link1, link2)`` of the colliding pairs.
    """

    def __init__(
        self,
        group: str,
        pose: str,
        pairs: tuple[tuple[str, str], ...],
        *,
        path: str | None = None,
        line: int | None = None,
        inferred: bool = False,
    ):
        self.group, self.pose, self.pairs = group, pose, pairs
        shown = ", ".join(f"{a}/{b}" for a, b in pairs[:6]) + (" ..." if len(pairs) > 6 else "")
        if inferred:
            msg = (
                f"inferred pose '{pose}' of group '{group}' (MoveIt's default state) is in collision ({shown}), and "
                f"no collision-free configuration of the group's joints was found near it; give named_poses.{pose} "
                "for the group in a spec file, or disable those pairs (User entries) if the contact is intended"
            )
        else:
            msg = (
                f"named pose '{pose}' of group '{group}' is in collision ({shown}); change its joint values"
                + (" in the spec" if path else "")
                + ", or disable those pairs (User entries) if the contact is intended"
            )
        super().__init__(msg, path=path, line=line)


@dataclass(frozen=True)
class AcmOutcome:
    """The ACM to write and where it came from.

    Attributes:
        pairs: Every ``disable_collisions`` entry (sorted, ``link1 < link2``).
        source: ``computed`` (sampled now) or ``reused`` (taken from the old SRDF).
        counts: Entries per reason.
        matrix: The collision stage's result when computed (for ``--json``), else None.
        kept_user: User entries carried over from the old SRDF.
        diagnostics: Findings (User entries naming links that no longer exist, ...).
    """

    pairs: tuple[DisabledPair, ...]
    source: str
    counts: dict[str, int]
    matrix: Any = None
    kept_user: int = 0
    diagnostics: tuple[Diagnostic, ...] = ()


def _counts(pairs: Iterable[DisabledPair]) -> dict[str, int]:
    out: dict[str, int] = {}
    for p in pairs:
        r = p.reason or ""
        out[r] = out.get(r, 0) + 1
    return dict(sorted(out.items()))


def user_pairs(existing: Srdf | None) -> list[DisabledPair]:
    """Entries of ``existing`` MoveIt reads as ``User`` (reason User or unknown; not reason-less)."""
    if existing is None:
        return []
    out = []
    for d in existing.disabled:
        if d.reason is None or d.reason in REASONS[:4]:
            continue
        out.append(DisabledPair(*d.key, "User"))
    return out


def compute_acm(
    model: RobotModel,
    collision_options: Any,
    *,
    existing: Srdf | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    on_stage: Callable[[str, int, int], None] | None = None,
) -> AcmOutcome:
    """Sample the ACM with the collision stage; keep the old SRDF's User entries.

    ``on_stage(stage, done, total)`` reports the later stages (the targeted search of Never pairs).
    """
    from setup_assist.collision import compute_collision_matrix

    matrix = compute_collision_matrix(model, collision_options, on_progress=on_progress, on_stage=on_stage)
    computed = {(a, b): DisabledPair(a, b, r) for a, b, r in matrix.disabled}
    diags: list[Diagnostic] = list(matrix.diagnostics)
    kept = 0
    links = set(model.link_names)
    for u in user_pairs(existing):
        if u.link1 not in links or u.link2 not in links:
            diags.append(
                Diagnostic(
                    "warning", "stale-user-pair", f"dropped User entry {u.link1}/{u.link2}: link no longer in the URDF"
                )
            )
            continue
        computed[u.key] = u  # the user's decision wins over the computed reason
        kept += 1
    pairs = tuple(computed[k] for k in sorted(computed))
    return AcmOutcome(pairs, "computed", _counts(pairs), matrix, kept, tuple(diags))


def reuse_acm(existing: Srdf) -> AcmOutcome:
    """Take every ``disable_collisions`` entry of the old SRDF as it is (incl. User ones)."""
    out: dict[tuple[str, str], DisabledPair] = {}
    for d in existing.disabled:
        reason = d.reason if d.reason in REASONS else ("User" if d.reason else d.reason)
        out.setdefault(d.key, DisabledPair(*d.key, reason))
    pairs = tuple(out[k] for k in sorted(out))
    return AcmOutcome(pairs, "reused", _counts(pairs), None, sum(1 for p in pairs if p.reason == "User"))


def check_poses(
    model: RobotModel,
    poses: Iterable[tuple[str, str, Mapping[str, float]]],
    disabled: Iterable[DisabledPair],
    *,
    geometry: str = "mesh",
    backend: str = "coal",
    lines: Mapping[tuple[str, str], int | None] | None = None,
    spec_path: str | None = None,
    checker: Any = None,
    inferred: Iterable[tuple[str, str]] = (),
    base: np.ndarray | None = None,
) -> None:
    """Raise :class:`PoseCollisionError` for the first pose whose enabled pairs collide.

    Args:
        model: The robot.
        poses: ``(group, name, {joint: value})``; joints not given take MoveIt's default values.
        disabled: The ACM; these pairs are not checked.
        geometry: Collision geometry (``mesh`` = what MoveIt checks at run time).
        backend: Collision backend.
        lines: ``{(group, name): line}`` of poses that come from the spec (for the message).
        spec_path: The spec file.
        checker: A checker over exactly the pairs ``disabled`` leaves enabled, on ``geometry``
            (:attr:`HomePlacer.checker <setup_assist.emit.poses.HomePlacer.checker>`); None: build one.
        inferred: ``(group, name)`` of inferred poses no free configuration was found for (their
            error says so and what to do).
        base: The robot's state the poses are applied to (the package's start state); None:
            MoveIt's default state.
    """
    poses = list(poses)
    if not poses:
        return
    if checker is None:
        from setup_assist.emit.poses import pose_checker

        checker = pose_checker(model, disabled, geometry=geometry, backend=backend)
    if checker is None:
        return
    pairs = list(checker.pairs)
    inferred = set(inferred)
    q = np.stack([model.configuration_from_dict(dict(values), base) for _, _, values in poses])
    hits = np.asarray(checker.collide(q), dtype=bool)
    names = getattr(checker, "pairs", pairs)
    for k, (group, name, _) in enumerate(poses):
        if hits[k].any():
            bad = tuple(tuple(names[i]) for i in np.flatnonzero(hits[k]))
            line = (lines or {}).get((group, name))
            raise PoseCollisionError(
                group,
                name,
                bad,  # type: ignore[arg-type]
                path=spec_path if line is not None else None,
                line=line,
                inferred=(group, name) in inferred,
            )
