"""Validate a MoveIt config package: static checks, then planning with the bundled runtime.

:func:`validate_config` never raises for a problem *in* the package (it becomes a finding with
a check id from :data:`CHECKS`); it raises :class:`~setup_assist.errors.ConfigPackageError`
(exit code 2) only when the directory cannot be read as a package at all.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.runtime.package import PackageOptions, discover_package
from setup_assist.validate.checks import CHECKS, CheckInfo
from setup_assist.validate.dynamic import DynamicOptions, GroupDynamics, run_dynamic
from setup_assist.validate.execution import (
    check_adapters,
    check_execution_dynamic,
    check_execution_static,
    check_pilz_dynamic,
)
from setup_assist.validate.moveit_cpp import check_moveit_cpp
from setup_assist.validate.report import ValidationReport, format_text, sort_findings, to_junit
from setup_assist.validate.sensing import SensingOptions, check_octomap, check_sensors
from setup_assist.validate.static import (
    Context,
    check_controllers_file,
    check_files,
    check_kinematics_file,
    check_model,
    check_ompl_file,
    check_pose_collisions,
    check_srdf_alone,
    check_urdf,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ValidateOptions:
    """Options of :func:`validate_config`.

    Attributes:
        package: How to find the URDF's package and meshes (``--package-path``, ``--xacro-arg``).
        dynamic: Run the planning checks.
        collision: Check named poses for collisions (needs the collision checker).
        geometry: Robot collision geometry for collision checks (``mesh`` as MoveIt).
        dynamic_options: Queries, seed, time per query.
        sensing: Point clouds (``--pointcloud``): the octomap joins the collision and dynamic checks.
        requests: A folder of request files (``--requests``) planned in the dynamic stage.
        task: A pick-and-place task file to solve as a dynamic check (``--task``).
    """

    package: PackageOptions = field(default_factory=PackageOptions)
    dynamic: bool = True
    collision: bool = True
    geometry: str = "mesh"
    dynamic_options: DynamicOptions = field(default_factory=DynamicOptions)
    sensing: SensingOptions | None = None
    requests: str | None = None
    task: str | None = None


def validate_config(pkg_dir: str | Path, options: ValidateOptions | None = None, on_progress=None) -> ValidationReport:
    """Run every check on the package at ``pkg_dir``.

    Raises:
        ConfigPackageError: ``pkg_dir`` is not a directory.
        UsageError: bad ``--package-path``.
    """
    options = options or ValidateOptions()
    layout = discover_package(pkg_dir, options.package)
    ctx = Context(layout)
    check_files(ctx)
    check_kinematics_file(ctx)
    check_controllers_file(ctx)
    check_sensors(ctx)  # 22b
    # robot
    if layout.urdf_path is not None:
        from setup_assist.runtime.robot import load_robot_for_layout

        try:
            ctx.model = load_robot_for_layout(layout, load_meshes=True)
            ctx.stages.add("urdf")
        except SetupAssistError as e:
            hint = ""
            uri = getattr(e, "uri", None)
            if isinstance(uri, str) and "://" not in uri and not uri.startswith("/"):
                hint = (
                    f" (loaded as {layout.urdf_rule}: the relative mesh path '{uri}' resolves against that file's "
                    "directory; MoveIt's resource retriever resolves only package:// and file:// URIs, so write "
                    "package://<package>/... in the URDF)"
                )
            ctx.add("urdf-load", f"the robot description does not load: {e.message}{hint}", e.path or layout.urdf_path, e.line)
    # SRDF
    if layout.srdf_path is not None:
        from setup_assist.runtime.package import load_layout_srdf

        try:
            ctx.srdf = load_layout_srdf(layout)  # xacro-expanded and lenient, as MoveIt loads it
            ctx.stages.add("srdf")
        except SetupAssistError as e:
            ctx.add("srdf-parse", e.message, e.path or layout.srdf_path, e.line)
    check_ompl_file(ctx)
    check_moveit_cpp(ctx)  # 22b
    check_adapters(ctx)
    if ctx.srdf is not None:
        check_srdf_alone(ctx)
    if ctx.model is not None:
        check_urdf(ctx)
        ctx.extend(d for d in ctx.model.diagnostics if d.code in ("absurd-joint-range", "degenerate-collision-mesh"))
    if ctx.model is not None and ctx.srdf is not None:
        from setup_assist.runtime.robot import build_planning_model

        pm = build_planning_model(layout, model=ctx.model, srdf=ctx.srdf)
        ctx.pm = pm
        ctx.extend(pm.diagnostics[len(layout.diagnostics) :])
        ctx.stages.add("model")
        check_model(ctx)
        if options.collision:
            from setup_assist.runtime.validity import StateValidity, ValidityOptions

            try:
                ctx.validity = StateValidity(pm, (), ValidityOptions(geometry=options.geometry))
                ctx.stages.add("collision")
            except SetupAssistError as e:
                ctx.add("collision-check-unavailable", f"collision checks skipped: {e.message}")
        if ctx.validity is not None:
            check_pose_collisions(ctx)
        if ctx.validity is not None and options.sensing is not None:  # 22b: the dynamic checks plan in the sensed world
            check_octomap(ctx, options.sensing, options.geometry)
        check_execution_static(ctx)
    elif ctx.model is not None:
        from setup_assist.runtime.robot import read_limits

        ctx.extend(read_limits(ctx.model, layout.yaml.get("joint_limits"))[1])
    dyn: dict[str, GroupDynamics] = {}
    if options.dynamic and ctx.validity is not None:
        ctx.stages.add("dynamic")
        dyn = run_dynamic(ctx, options.dynamic_options, on_progress=on_progress)
        check_execution_dynamic(ctx)
        check_pilz_dynamic(ctx)
        if options.requests is not None:
            from setup_assist.validate.requests import check_requests

            check_requests(ctx, options.requests, seed=options.dynamic_options.seed)
    task_solution = None
    if options.task and options.dynamic and ctx.validity is not None:
        from setup_assist.validate.task import check_task

        task_solution = check_task(ctx, options.task, geometry=options.geometry)
    files = {k: str(v) for k, v in layout.paths.items() if v is not None and Path(v).is_file()}
    if layout.urdf_path is not None:
        files["urdf"] = str(layout.urdf_path)
    sources = {k: v for k, v in layout.sources.items() if k in files or k == "robot_name"}
    if ctx.pm is not None and ctx.pm.initial is not None:
        sources["start_state"] = ctx.pm.initial.source
    return ValidationReport(
        package=str(layout.root),
        robot_name=layout.robot_name,
        findings=sort_findings(_dedupe(ctx.findings)),
        stages=frozenset(ctx.stages),
        dynamic=dyn,
        files=files,
        sources=sources,
        task=task_solution,
    )


def _dedupe(findings):
    seen, out = set(), []
    for f in findings:
        key = (f.severity, f.code, f.message, f.path, f.line)
        if key not in seen:
            seen.add(key)
            out.append(f)
    return out


__all__ = [
    "CHECKS",
    "CheckInfo",
    "DynamicOptions",
    "GroupDynamics",
    "ValidateOptions",
    "ValidationReport",
    "format_text",
    "to_junit",
    "validate_config",
]
