"""``--pointcloud`` / ``--sensor-origin`` / ``--sensor-frame``: shared by plan, validate and task.

Two functions for a command to call::

    add_pointcloud_arguments(parser)                # the options, in their own group
    octomap = octomap_from_args(args, pm, q0, world)   # None without --pointcloud

The clouds' points are in the sensor's frame (as a ``PointCloud2`` with the sensor's
``frame_id``). The sensor's pose is ``--sensor-origin`` in ``--sensor-frame`` (default: the
planning frame), else the PCD file's ``VIEWPOINT`` in that frame, else the frame itself.
"""

from __future__ import annotations

import argparse

from setup_assist.errors import UsageError


def add_pointcloud_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the sensed-world options on ``parser`` (their own argument group)."""
    g = parser.add_argument_group(
        "sensed world (octomap)",
        "a point cloud becomes an occupancy map as MoveIt's PointCloudOctomapUpdater builds it, with the package's "
        "sensors_3d.yaml parameters (max_range, point_subsample, padding_offset, padding_scale) and octomap_resolution/"
        "octomap_frame; the robot's own links (padded) are filtered out at the start state",
    )
    g.add_argument(
        "--pointcloud",
        action="append",
        default=[],
        metavar="FILE",
        help="a PLY or PCD file (ASCII or binary), points in the sensor frame; repeatable (integrated in order)",
    )
    g.add_argument(
        "--sensor-origin",
        metavar="x,y,z[,qx,qy,qz,qw]",
        help="the sensor's pose in --sensor-frame (default: a PCD file's VIEWPOINT, else the frame's origin)",
    )
    g.add_argument(
        "--sensor-frame",
        metavar="F",
        help="frame --sensor-origin is given in: the planning frame (default) or a robot link at the start state",
    )


def octomap_from_args(args: argparse.Namespace, pm, q0, world=()):
    """The :class:`~setup_assist.runtime.octomap.Octomap` of ``--pointcloud`` (None without it).

    Args:
        args: Parsed options (of :func:`add_pointcloud_arguments`).
        pm: The planning model (its package gives the sensors_3d.yaml parameters).
        q0: The start state: the robot's pose for the self filter and for link frames.
        world: Scene objects (or a scene); their shapes are filtered out of the clouds too.

    Raises:
        UsageError: a bad file, origin or frame, or --sensor-origin/--sensor-frame without --pointcloud.
    """
    files = list(getattr(args, "pointcloud", None) or [])
    if not files:
        if getattr(args, "sensor_origin", None) or getattr(args, "sensor_frame", None):
            raise UsageError("--sensor-origin / --sensor-frame need --pointcloud")
        return None
    from setup_assist.runtime.octomap import octomap_from_files

    return octomap_from_files(pm, q0, files, origin=args.sensor_origin, frame=args.sensor_frame, world=world)


def describe_octomap(om) -> str:
    """One line for the text output."""
    s = om.stats
    return (
        f"octomap: {len(om.keys)} occupied cells of {om.resolution:g} m from {s['points_read']} points "
        f"({s['points_self_filtered']} on the robot filtered out, {s['points_clipped']} beyond max_range "
        f"{om.params.max_range:g} m; padding_offset {om.params.padding_offset:g} from {om.params.sources['padding_offset']})"
    )


__all__ = ["add_pointcloud_arguments", "describe_octomap", "octomap_from_args"]
