"""Checks of kinematics.yaml on its own (types, solver names, timeouts)."""

from __future__ import annotations

import logging

from setup_assist.validate.checks import (
    KNOWN_KINEMATICS_PLUGINS,
)
from setup_assist.validate.context import Context

log = logging.getLogger(__name__)


def check_kinematics_file(ctx: Context) -> None:
    """kinematics.yaml types, solver names and timeouts."""
    from setup_assist.runtime.robot import read_kinematics

    doc = ctx.layout.yaml.get("kinematics")
    if doc is None:
        return
    kin, diags = read_kinematics(doc)
    ctx.extend(diags)
    for g, ks in kin.items():
        line = doc.line(g, "kinematics_solver") or doc.line(g)
        if ks.solver == "None":
            ctx.add(
                "kinematics-solver-none",
                f"group '{g}': kinematics_solver is 'None' (MSA's unset default); pick e.g. kdl_kinematics_plugin/KDLKinematicsPlugin",
                doc.path,
                line,
            )
        elif ks.solver not in KNOWN_KINEMATICS_PLUGINS and "ikfast" not in ks.solver.lower():
            ctx.add(
                "kinematics-solver-unknown",
                f"group '{g}': kinematics_solver '{ks.solver}' is not a known plugin (known: {', '.join(KNOWN_KINEMATICS_PLUGINS)}, *_ikfast_plugin/...)",
                doc.path,
                line,
            )
        if ks.timeout < 0.001 or ks.timeout > 5.0:
            ctx.add(
                "kinematics-timeout",
                f"group '{g}': kinematics_solver_timeout {ks.timeout:g} s is implausible (typical 0.005-0.1)",
                doc.path,
                doc.line(g, "kinematics_solver_timeout"),
            )
