"""The limits Pilz plans under: pilz_cartesian_limits.yaml and the group's joint limits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import PlanningError

CARTESIAN_KEYS = ("max_trans_vel", "max_trans_acc", "max_trans_dec", "max_rot_vel")


@dataclass(frozen=True)
class CartesianLimits:
    """``cartesian_limits`` of pilz_cartesian_limits.yaml (magnitudes; the file writes ``max_trans_dec`` < 0)."""

    max_trans_vel: float
    max_trans_acc: float
    max_trans_dec: float
    max_rot_vel: float


def read_cartesian_limits(layout) -> CartesianLimits:
    """pilz_cartesian_limits.yaml of the package.

    Raises:
        PlanningError: the file is missing, or a limit is absent, not a number or zero
            (Pilz's LIN and CIRC refuse to start then).
    """
    doc = layout.yaml.get("pilz_cartesian_limits")
    where = layout.root / "config" / "pilz_cartesian_limits.yaml"
    if doc is None or not isinstance(doc.data, dict):
        raise PlanningError(
            "Pilz LIN/CIRC need config/pilz_cartesian_limits.yaml with cartesian_limits: max_trans_vel, "
            "max_trans_acc, max_trans_dec, max_rot_vel",
            path=where,
        )
    data = doc.data
    prefix: tuple = ("cartesian_limits",)
    cl = data.get("cartesian_limits")
    if cl is None and isinstance(data.get("robot_description_planning"), dict):
        cl = data["robot_description_planning"].get("cartesian_limits")
        prefix = ("robot_description_planning", "cartesian_limits")
    if not isinstance(cl, dict):
        raise PlanningError("pilz_cartesian_limits.yaml has no 'cartesian_limits' mapping", path=doc.path, line=1)
    vals = {}
    for k in CARTESIAN_KEYS:
        v = cl.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v == 0:
            raise PlanningError(
                f"cartesian_limits.{k} must be a non-zero number, got {v!r} (Pilz needs all of {', '.join(CARTESIAN_KEYS)})",
                path=doc.path,
                line=doc.line(*prefix, k) or doc.line(*prefix),
            )
        vals[k] = abs(float(v))
    return CartesianLimits(**vals)


@dataclass(frozen=True)
class JointLimitsPilz:
    """Per-joint limits of a group's variables as Pilz's JointLimitsContainer holds them.

    ``deceleration`` falls back to ``acceleration`` where joint_limits.yaml has none
    (``JointLimitsAggregator``).
    """

    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    deceleration: np.ndarray

    def most_strict(self) -> tuple[float, float, float]:
        """``getCommonLimit``: the smallest velocity, acceleration and deceleration of the group."""
        return float(self.velocity.min()), float(self.acceleration.min()), float(self.deceleration.min())


def group_joint_limits(pm, group: str) -> JointLimitsPilz:
    """The group's joint limits for Pilz.

    Raises:
        PlanningError: a joint has no velocity or acceleration limit (Pilz refuses to initialize).
    """
    g = pm.group(group)
    lim = pm.limits
    idx = g.indices
    vel, acc, dec = lim.velocity[idx], lim.acceleration[idx], lim.deceleration[idx]
    path = pm.layout.paths.get("joint_limits") or pm.layout.root / "config" / "joint_limits.yaml"
    bad_v = [n for n, v in zip(g.variables, vel) if not (np.isfinite(v) and v > 0)]
    if bad_v:
        raise PlanningError(
            f"Pilz: velocity limit not set for joint(s) {', '.join(bad_v)} of group '{group}'", path=path
        )
    bad_a = [n for n, a in zip(g.variables, acc) if not (np.isfinite(a) and a > 0)]
    if bad_a:
        raise PlanningError(
            f"Pilz: acceleration limit not set for joint(s) {', '.join(bad_a)} of group '{group}' "
            "(set has_acceleration_limits: true and max_acceleration in joint_limits.yaml)",
            path=path,
        )
    dec = np.where(np.isfinite(dec) & (dec > 0), dec, acc)
    return JointLimitsPilz(g.variables, lim.position[idx].copy(), vel.copy(), acc.copy(), dec)
