"""Checks of the sensed world: ``sensors_3d.yaml`` (static) and, with ``--pointcloud``, the octomap.

- the static checks say what keeps MoveIt's occupancy map monitor from loading a sensor
  (:func:`setup_assist.runtime.sensors3d.sensor_findings`);
- with point clouds, the octomap is built as the package's point cloud updater builds it, the
  dynamic checks then plan in that sensed world, and the start state in collision with the map
  (the robot's own arm seen as an obstacle: the self filter's padding too small) is an error at
  ``padding_offset``'s line.
"""

from __future__ import annotations

from dataclasses import dataclass

#: ``(id, severity, stage, title)`` rows registered in :data:`setup_assist.validate.checks.CHECKS`.
ROWS = [
    ("sensors3d-schema", "error", "files", "sensors_3d.yaml is not the 'sensors: [names]' + one mapping per name shape MoveIt 2 reads"),
    ("sensors3d-unknown-plugin", "error", "files", "a sensor's sensor_plugin is not an octomap updater MoveIt has"),
    ("sensors3d-missing-param", "error", "files", "a sensor lacks a parameter its updater requires (the updater is not loaded)"),
    ("sensors3d-invalid-param", "error", "files", "a sensor parameter has the wrong type or an out-of-range value"),
    ("sensors3d-unknown-param", "warning", "files", "a sensor parameter its updater does not read (a typo is silently ignored)"),
    ("sensors3d-octomap-param", "error", "files", "octomap_resolution or octomap_frame has the wrong type or value"),
    ("octomap-start-collision", "error", "collision", "with --pointcloud: the start state collides with the octomap (the self filter leaves the robot in the map)"),
]


@dataclass(frozen=True)
class SensingOptions:
    """``--pointcloud`` files and the sensor pose (see :func:`setup_assist.runtime.octomap.octomap_from_files`)."""

    pointclouds: tuple[str, ...] = ()
    sensor_origin: str | None = None
    sensor_frame: str | None = None


def check_sensors(ctx) -> None:
    """Findings of ``sensors_3d.yaml`` (none when the package has no such file)."""
    from setup_assist.runtime.sensors3d import sensor_findings

    for f in sensor_findings(ctx.layout):
        ctx.add(f.code, f.message, f.path, f.line, f.severity)


def check_octomap(ctx, sensing: SensingOptions, geometry: str) -> None:
    """Build the octomap at the start state; make it part of the dynamic checks' world.

    Raises:
        UsageError: an unreadable cloud, a bad sensor origin or frame (the user's input, not the package's).
    """
    from setup_assist.runtime.octomap import octomap_from_files
    from setup_assist.runtime.scene import PlanningScene
    from setup_assist.runtime.validity import StateValidity, ValidityOptions

    pm = ctx.pm
    q0 = pm.start_state()
    om = octomap_from_files(pm, q0, sensing.pointclouds, origin=sensing.sensor_origin, frame=sensing.sensor_frame)
    ctx.validity = StateValidity(pm, PlanningScene(octomap=om), ValidityOptions(geometry=geometry))
    if ctx.validity.in_collision(q0[None])[0]:
        why = ctx.validity.explain(q0) or "in collision"
        path, line = om.params.locations.get("padding_offset", (None, None))
        ctx.add(
            "octomap-start-collision",
            f"the start state collides with the octomap built from the point cloud: {why}. The self filter "
            f"(padding_offset {om.params.padding_offset:g}, padding_scale {om.params.padding_scale:g}) leaves points of "
            "the robot in the map; MoveIt then refuses to plan from the current state (START_STATE_IN_COLLISION): "
            "raise padding_offset (MoveIt's Setup Assistant writes 0.1), or check the sensor's pose",
            path,
            line,
        )


__all__ = ["ROWS", "SensingOptions", "check_octomap", "check_sensors"]
