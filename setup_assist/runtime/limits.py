"""joint_limits.yaml over the URDF, as MoveIt's ``robot_description_planning`` reads it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from setup_assist.errors import Diagnostic
from setup_assist.runtime.yamlsrc import YamlDoc

#: MoveGroupInterface's defaults when joint_limits.yaml has no scaling factors.
DEFAULT_SCALING = 0.1


@dataclass(frozen=True)
class Limits:
    """Joint limits as MoveIt's time parameterization sees them.

    Attributes:
        joint_names: Active joints (full configuration order).
        position: ``(n_dof, 2)`` bounds [rad]/[m] (URDF, overridden by ``has_position_limits``).
        velocity: ``(n_dof,)`` max |velocity| [rad/s]/[m/s] before scaling.
        acceleration: ``(n_dof,)`` max |acceleration| [rad/s²]/[m/s²] before scaling; NaN where
            joint_limits.yaml gives none (time parameterization then refuses).
        velocity_scaling: ``default_velocity_scaling_factor``.
        acceleration_scaling: ``default_acceleration_scaling_factor``.
        deceleration: ``(n_dof,)`` max |deceleration| (``has_deceleration_limits``, Pilz reads it;
            the sign in the file does not matter); NaN where absent (Pilz then uses the acceleration).
        jerk: ``(n_dof,)`` max |jerk| (``has_jerk_limits``, Ruckig reads it); NaN where absent.
    """

    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    velocity_scaling: float = DEFAULT_SCALING
    acceleration_scaling: float = DEFAULT_SCALING
    deceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for name in ("deceleration", "jerk"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(n, np.nan))


def _num(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def _boolish(v) -> bool | None:
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)) and v in (0, 1):
        return bool(v)
    if isinstance(v, str) and v.strip().lower() in ("true", "false", "1", "0"):
        return v.strip().lower() in ("true", "1")
    return None


def read_limits(model, doc: YamlDoc | None, planned: set[str] | None = None) -> tuple[Limits, list[Diagnostic]]:
    """Limits from joint_limits.yaml over the URDF (MoveIt's ``robot_description_planning``).

    ``planned``: the joints of the SRDF's groups. Missing entries and accelerations are only
    reported for them (MSA writes only group joints; a joint in no group is never planned).
    None: every active joint.

    Findings: bad types (``joint-limits-schema``), unknown joints (``joint-limits-unknown-joint``),
    non-positive limits (``velocity-limit-nonpositive``, ``acceleration-limit-nonpositive``),
    missing accelerations (``acceleration-limits-missing``), bad scaling factors
    (``scaling-factor-range``) and position overrides wider than the URDF (``joint-limits-position-wider``).
    """
    diags: list[Diagnostic] = []
    names = model.active_joint_names
    pos = model.bounds.copy()
    vel = np.array([j.limit.velocity if j.limit is not None else math.inf for j in model.active_joints], dtype=float)
    acc = np.full(len(names), np.nan)
    dec = np.full(len(names), np.nan)
    jerk = np.full(len(names), np.nan)
    vs = as_ = DEFAULT_SCALING
    if doc is None:
        return Limits(names, pos, vel, acc, vs, as_, dec, jerk), diags
    p = doc.path
    data = doc.data
    if not isinstance(data, dict):
        diags.append(
            Diagnostic(
                "error", "joint-limits-schema", "joint_limits.yaml must be a mapping with a 'joint_limits' key", p, 1
            )
        )
        return Limits(names, pos, vel, acc, vs, as_, dec, jerk), diags
    for key in ("default_velocity_scaling_factor", "default_acceleration_scaling_factor"):
        if key in data:
            v = _num(data[key])
            if v is None or not (0.0 < v <= 1.0):
                diags.append(
                    Diagnostic(
                        "error",
                        "scaling-factor-range",
                        f"{key} must be a number in (0, 1], got {data[key]!r}",
                        p,
                        doc.line(key),
                    )
                )
                continue
            if key.startswith("default_velocity"):
                vs = v
            else:
                as_ = v
    jl = data.get("joint_limits")
    if jl is None:
        diags.append(
            Diagnostic("error", "joint-limits-schema", "joint_limits.yaml has no 'joint_limits' mapping", p, 1)
        )
        jl = {}
    if not isinstance(jl, dict):
        diags.append(
            Diagnostic(
                "error",
                "joint-limits-schema",
                "'joint_limits' must be a mapping of joint name -> limits",
                p,
                doc.line("joint_limits"),
            )
        )
        jl = {}
    mimic = {j.name for j in model.mimic_joints}
    for jn, ent in jl.items():
        ln = doc.line("joint_limits", jn)
        if not model.has_joint(jn):
            diags.append(
                Diagnostic(
                    "error",
                    "joint-limits-unknown-joint",
                    f"joint_limits.yaml names joint '{jn}', which the URDF does not have",
                    p,
                    ln,
                )
            )
            continue
        if not isinstance(ent, dict):
            diags.append(Diagnostic("error", "joint-limits-schema", f"limits of '{jn}' must be a mapping", p, ln))
            continue
        for k, v in ent.items():
            kl = doc.line("joint_limits", jn, k)
            if k.startswith("has_") and _boolish(v) is None:
                diags.append(
                    Diagnostic("error", "joint-limits-schema", f"{jn}.{k} must be true/false, got {v!r}", p, kl)
                )
            elif (k.startswith("max_") or k.startswith("min_")) and _num(v) is None:
                diags.append(Diagnostic("error", "joint-limits-schema", f"{jn}.{k} must be a number, got {v!r}", p, kl))
            elif k not in _LIMIT_KEYS:
                diags.append(
                    Diagnostic(
                        "warning",
                        "joint-limits-unknown-key",
                        f"{jn}: unknown key '{k}' (known: {', '.join(sorted(_LIMIT_KEYS))})",
                        p,
                        kl,
                    )
                )
        if jn not in names:
            continue  # fixed or mimic joints: MoveIt reads them, we have no variable for them
        i = names.index(jn)
        for flag, key, code, out, why in (
            (
                "has_velocity_limits",
                "max_velocity",
                "velocity-limit-nonpositive",
                vel,
                "time parameterization divides by it",
            ),
            (
                "has_acceleration_limits",
                "max_acceleration",
                "acceleration-limit-nonpositive",
                acc,
                "has_acceleration_limits is true",
            ),
        ):
            if not _boolish(ent.get(flag)):
                continue
            x = _num(ent.get(key))
            if x is None:
                continue
            if x <= 0:
                diags.append(
                    Diagnostic(
                        "error",
                        code,
                        f"{jn}: {key} is {x:g}; it must be > 0 ({why})",
                        p,
                        doc.line("joint_limits", jn, key),
                    )
                )
            else:
                out[i] = x
        # Pilz writes max_deceleration negative; the magnitude is what limits the motion
        for flag, key, out in (("has_deceleration_limits", "max_deceleration", dec), ("has_jerk_limits", "max_jerk", jerk)):
            x = _num(ent.get(key)) if _boolish(ent.get(flag)) else None
            if x is not None and x != 0:
                out[i] = abs(x)
        if _boolish(ent.get("has_position_limits")):
            lo, hi = _num(ent.get("min_position")), _num(ent.get("max_position"))
            if lo is not None and hi is not None:
                if lo > hi:
                    diags.append(
                        Diagnostic(
                            "error", "joint-limits-schema", f"{jn}: min_position {lo:g} > max_position {hi:g}", p, ln
                        )
                    )
                else:
                    if lo < pos[i, 0] - 1e-9 or hi > pos[i, 1] + 1e-9:
                        diags.append(
                            Diagnostic(
                                "warning",
                                "joint-limits-position-wider",
                                f"{jn}: position limits [{lo:g}, {hi:g}] are wider than the URDF's [{pos[i, 0]:g}, {pos[i, 1]:g}]",
                                p,
                                ln,
                            )
                        )
                    pos[i] = (lo, hi)
    relevant = [n for n in names if planned is None or n in planned]
    missing_acc = [n for n in relevant if not np.isfinite(acc[names.index(n)])]
    if missing_acc:
        diags.append(
            Diagnostic(
                "warning",
                "acceleration-limits-missing",
                f"no acceleration limit for {', '.join(missing_acc)} (has_acceleration_limits false or absent): time "
                "parameterization (TOTG) fails or falls back to a default; set has_acceleration_limits: true and max_acceleration",
                p,
                doc.line("joint_limits"),
            )
        )
    not_listed = [n for n in relevant if n not in jl and n not in mimic]
    if not_listed and isinstance(jl, dict):
        diags.append(
            Diagnostic(
                "warning",
                "joint-limits-joint-missing",
                f"joint_limits.yaml has no entry for {', '.join(not_listed)}",
                p,
                doc.line("joint_limits"),
            )
        )
    return Limits(names, pos, vel, acc, vs, as_, dec, jerk), diags


_LIMIT_KEYS = {
    "has_position_limits",
    "min_position",
    "max_position",
    "has_velocity_limits",
    "max_velocity",
    "has_acceleration_limits",
    "max_acceleration",
    "has_deceleration_limits",
    "max_deceleration",
    "has_jerk_limits",
    "max_jerk",
    "has_effort_limits",
    "max_effort",
    "angle_wraparound",
    "has_soft_limits",
    "k_position",
    "k_velocity",
    "soft_lower_limit",
    "soft_upper_limit",
}
