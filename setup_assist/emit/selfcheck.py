"""``generate`` proves its own output loads: the package read back as MoveIt will read it.

:func:`check_package_loads` runs after the files are written. It finds the files with
moveit_configs_utils' rules (:func:`setup_assist.runtime.package.discover_package`: the config
package answers to its ``package.xml`` name), expands ``config/<robot>.urdf.xacro`` (or the
``.setup_assistant`` description) with the xacro args recorded in ``.setup_assistant`` and no
others, with packages found the way ROS would find the installed ones (the config package, the
description package, and the ``--package-path`` flags), loads the result and the SRDF, and
checks that every group, link and joint the SRDF names is there, and that the result has the
very collision geometry the ACM was computed for.
"""

from __future__ import annotations

import logging
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.model import RobotModel

log = logging.getLogger(__name__)


class GeneratedPackageError(SetupAssistError):
    """The package just written does not load as MoveIt will load it (exit 1)."""

    exit_code = 1


def check_package_loads(root: Path, package_paths: tuple[str, ...], model: RobotModel) -> None:
    """Load the package at ``root`` as MoveIt will; raise :class:`GeneratedPackageError` if it does not.

    Args:
        root: The written package.
        package_paths: ``--package-path`` values standing for the installed packages.
        model: The robot the package was generated from (the loaded one must match it).
    """
    from setup_assist.runtime.package import PackageOptions, discover_package
    from setup_assist.runtime.robot import build_planning_model, load_robot_for_layout
    from setup_assist.srdf import parse_srdf

    def fail(what: str, e: SetupAssistError | None = None, *, path: str | None = None, line: int | None = None):
        where = e.path if e is not None and e.path else path
        return GeneratedPackageError(
            f"the generated package does not load as MoveIt will load it: {what}",
            path=str(where) if where else str(root),
            line=e.line if e is not None else line,
        )

    layout = discover_package(root, PackageOptions(package_paths=package_paths))
    errors = [d for d in layout.diagnostics if d.severity == "error"]
    if errors:
        d = errors[0]
        raise fail(d.message, path=d.path, line=d.line)
    try:
        loaded = load_robot_for_layout(layout, load_meshes=False)
    except SetupAssistError as e:
        raise fail(f"{layout.urdf_rule}: {e.message}", e) from e
    if loaded.name != model.name:
        raise fail(f"{layout.urdf_rule} is robot '{loaded.name}', not '{model.name}'", path=str(layout.urdf_path))
    missing = sorted({ln.name for ln in model.links} - {ln.name for ln in loaded.links})
    missing += sorted({j.name for j in model.joints} - {j.name for j in loaded.joints})
    if missing:
        raise fail(
            f"{layout.urdf_rule} lacks {', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''} of the robot",
            path=str(layout.urdf_path),
        )
    differs = _collision_difference(model, loaded)
    if differs:
        raise fail(
            f"{layout.urdf_rule} has other collision geometry than the robot the collision matrix was computed "
            f"for ({differs}); the matrix would not fit what MoveIt checks",
            path=str(layout.urdf_path),
        )
    assert layout.srdf_path is not None  # discovery reported an error otherwise
    try:
        srdf = parse_srdf(layout.srdf_path)
        pm = build_planning_model(layout, model=loaded, srdf=srdf, load_meshes=False)
    except SetupAssistError as e:
        raise fail(e.message, e) from e
    errors = [d for d in pm.diagnostics if d.severity == "error"]
    if errors:
        d = errors[0]
        raise fail(d.message, path=d.path, line=d.line)
    log.info("self-check: %s loads (%s, %s)", root, layout.urdf_rule, layout.srdf_rule)


def _collision_difference(model: RobotModel, loaded: RobotModel) -> str:
    """``''`` when both have the same collision geometry (mesh files compared by content), else
    the first difference. A collision only ``loaded`` has is allowed when ``model`` dropped empty
    meshes (``loaded`` is read without loading meshes, so it keeps them)."""
    from collections import Counter

    from setup_assist.fileio import sha256_file

    hashes: dict[str, str] = {}

    def signature(m: RobotModel) -> Counter:
        out: Counter = Counter()
        for ln in m.links:
            for c in ln.collisions:
                h = None
                if c.kind == "mesh" and c.mesh_path:
                    h = hashes.get(c.mesh_path) or hashes.setdefault(c.mesh_path, sha256_file(c.mesh_path))
                out[(ln.name, c.kind, tuple(c.origin.ravel().tolist()), tuple(c.size), tuple(c.scale), h)] += 1
        return out

    a, b = signature(model), signature(loaded)
    missing, extra = a - b, b - a
    if missing:
        link, kind = next(iter(missing))[:2]
        return f"link '{link}': a {kind} of the robot is not there or differs"
    dropped_empty = any(getattr(d, "code", "") == "empty-collision-mesh" for d in model.diagnostics)
    if extra and not dropped_empty:
        link, kind = next(iter(extra))[:2]
        return f"link '{link}': an extra {kind}"
    return ""
