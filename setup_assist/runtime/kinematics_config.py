"""kinematics.yaml: per-group IK solver settings."""

from __future__ import annotations

from dataclasses import dataclass

from setup_assist.errors import Diagnostic
from setup_assist.runtime.yamlsrc import YamlDoc


@dataclass(frozen=True)
class KinematicsSettings:
    """A group's entry of kinematics.yaml."""

    solver: str
    timeout: float = 0.005
    attempts: int = 1
    search_resolution: float = 0.005


def read_kinematics(doc: YamlDoc | None) -> tuple[dict[str, KinematicsSettings], list[Diagnostic]]:
    """Per-group solver settings from kinematics.yaml (types checked)."""
    out: dict[str, KinematicsSettings] = {}
    diags: list[Diagnostic] = []
    if doc is None or doc.data is None:
        return out, diags
    p = doc.path
    data = doc.data
    if isinstance(data, dict) and "/**" in data:  # ROS 2 parameter-file style
        data = (data.get("/**") or {}).get("ros__parameters", {}).get("robot_description_kinematics", data)
    if not isinstance(data, dict):
        diags.append(
            Diagnostic("error", "kinematics-schema", "kinematics.yaml must map group name -> solver settings", p, 1)
        )
        return out, diags
    for g, ent in data.items():
        ln = doc.line(g)
        if not isinstance(ent, dict):
            diags.append(Diagnostic("error", "kinematics-schema", f"entry of group '{g}' must be a mapping", p, ln))
            continue
        solver = ent.get("kinematics_solver")
        if not isinstance(solver, str) or not solver:
            diags.append(
                Diagnostic(
                    "error", "kinematics-schema", f"group '{g}': 'kinematics_solver' (a plugin name) is required", p, ln
                )
            )
            continue
        vals = {}
        for key, kind in (
            ("kinematics_solver_timeout", float),
            ("kinematics_solver_search_resolution", float),
            ("kinematics_solver_attempts", int),
        ):
            if key in ent:
                v = ent[key]
                ok = (isinstance(v, (int, float)) and not isinstance(v, bool)) and (
                    kind is float or float(v).is_integer()
                )
                if not ok or v <= 0:
                    diags.append(
                        Diagnostic(
                            "error",
                            "kinematics-schema",
                            f"group '{g}': {key} must be a positive number, got {v!r}",
                            p,
                            doc.line(g, key),
                        )
                    )
                    continue
                vals[key] = kind(v)
        out[g] = KinematicsSettings(
            solver=solver,
            timeout=vals.get("kinematics_solver_timeout", 0.005),
            attempts=vals.get("kinematics_solver_attempts", 1),
            search_resolution=vals.get("kinematics_solver_search_resolution", 0.005),
        )
    return out, diags
