"""An occupancy map from point clouds, built the way MoveIt's ``PointCloudOctomapUpdater`` does.

For each cloud (``cloudMsgCallback``), with the package's parameters (:mod:`.sensors3d`):

1. every ``point_subsample``-th row and column is taken; NaN (and infinite) points are skipped;
2. a point farther than ``max_range`` from the sensor is *clipped*: the cell at ``max_range``
   along its ray is free, and nothing is occupied;
3. the **self filter** (``ShapeMask``): a point inside a robot link's collision shape scaled by
   ``padding_scale`` and grown by ``padding_offset`` (at the start state; also attached objects and
   known world objects, which MoveIt's planning scene monitor excludes as well) is a *model*
   point: its cell is set to the minimum log-odds (free), never occupied;
4. the other points' cells are occupied; the cells every ray (sensor origin to a cell centre)
   passes through are free, unless seen occupied in the same cloud;
5. the cells are updated with octomap's log-odds (hit 0.7, miss 0.4, clamped to [0.12, 0.97]);
   a cell is occupied above 0.5.

Cell keys are octomap's: ``floor(coordinate / resolution)`` in the ``octomap_frame``, and rays walk
cells with the same 3-D DDA as ``OcTree::computeRayKeys`` (the end cell excluded), vectorized over
rays. The map then becomes one coal ``OcTree`` (:class:`setup_assist.collision.octree.OctreeCollider`)
that :class:`~setup_assist.runtime.validity.StateValidity` checks robot links and attached objects
against, as MoveIt's planning scene checks its ``<octomap>`` world object.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import UsageError
from setup_assist.runtime.sensors3d import OctomapParams

#: octomap's defaults (``OcTree``): hit/miss probabilities and clamping, as log-odds.
LOG_HIT = float(np.log(0.7 / 0.3))
LOG_MISS = float(np.log(0.4 / 0.6))
CLAMP_MIN = float(np.log(0.1192 / (1 - 0.1192)))
CLAMP_MAX = float(np.log(0.971 / (1 - 0.971)))
#: Most cells a ray may walk (``max_range / resolution`` beyond it is refused as a mistake).
MAX_RAY_CELLS = 20_000
#: Key offset packing three signed cell indices into one int64.
_OFF = 1 << 20


@dataclass(frozen=True)
class SensorView:
    """One cloud and where it was seen from.

    Attributes:
        cloud: The :class:`~setup_assist.runtime.pointcloud.PointCloud` (points in the sensor frame).
        pose: ``(4, 4)`` sensor frame in the planning frame.
        source: How the pose was given (``--sensor-origin``, ``VIEWPOINT``, ``identity``).
    """

    cloud: object
    pose: np.ndarray
    source: str


@dataclass(frozen=True)
class Octomap:
    """Occupied cells of the map.

    Attributes:
        keys: ``(m, 3) int64`` occupied cell indices in the ``frame`` grid.
        resolution: Cell edge [m].
        frame: ``octomap_frame`` ("" = the planning frame).
        pose: ``(4, 4)`` of ``frame`` in the planning frame.
        params: The parameters used.
        stats: Counts (points read, kept, self-filtered, clipped, cells occupied/free).
    """

    keys: np.ndarray
    resolution: float
    frame: str
    pose: np.ndarray
    params: OctomapParams
    stats: dict = field(default_factory=dict)

    @property
    def centers(self) -> np.ndarray:
        """``(m, 3)`` occupied cell centres in the planning frame [m]."""
        c = (self.keys + 0.5) * self.resolution
        return c @ self.pose[:3, :3].T + self.pose[:3, 3]

    def collider(self, model, *, geometry: str = "mesh", padding: float = 0.0, attached=(), decomposition=None):
        """The :class:`~setup_assist.collision.octree.OctreeCollider` of this map (planning frame).

        A map frame rotated against the planning frame is checked through its cell centres'
        planning-frame positions (the cells stay axis-aligned in the planning frame there).
        """
        from setup_assist.collision.octree import OctreeCollider

        return OctreeCollider(model, self.centers, self.resolution, geometry=geometry, padding=padding,
                              attached=attached, decomposition=decomposition)

    def to_dict(self) -> dict:
        """Summary for ``--json`` output."""
        p = self.params
        return {
            "cells_occupied": int(len(self.keys)),
            "resolution": self.resolution,
            "frame": self.frame or "(planning frame)",
            "parameters": {
                "max_range": p.max_range, "point_subsample": p.point_subsample, "padding_offset": p.padding_offset,
                "padding_scale": p.padding_scale, "octomap_resolution": p.resolution, "octomap_frame": p.frame,
            },
            "sources": dict(p.sources),
            "sensor": p.sensor,
            **{k: v for k, v in self.stats.items()},
        }


def _uniq(a: np.ndarray) -> np.ndarray:
    """Sorted distinct values (a sort: numpy's hash-based ``unique`` is far slower on int64 keys)."""
    a = np.sort(np.asarray(a, dtype=np.int64), kind="stable")
    return a[np.concatenate(([True], a[1:] != a[:-1]))] if len(a) else a


def _minus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sorted ``a`` without the values of sorted ``b``."""
    if not len(a) or not len(b):
        return a
    i = np.clip(np.searchsorted(b, a), 0, len(b) - 1)
    return a[b[i] != a]


def _pack(k: np.ndarray) -> np.ndarray:
    k = np.asarray(k, dtype=np.int64) + _OFF
    return (k[:, 0] << 42) | (k[:, 1] << 21) | k[:, 2]


def _unpack(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, dtype=np.int64)
    return np.stack([(p >> 42) & 0x1FFFFF, (p >> 21) & 0x1FFFFF, p & 0x1FFFFF], axis=1) - _OFF


def ray_keys(origin: np.ndarray, ends: np.ndarray, res: float) -> np.ndarray:
    """Packed keys of the cells the segments ``origin -> ends[i]`` pass through, end cells excluded.

    The 3-D DDA of ``OcTree::computeRayKeys`` (Amanatides & Woo), run for all rays at once.
    """
    o = np.asarray(origin, dtype=np.float64) / res
    e = np.asarray(ends, dtype=np.float64).reshape(-1, 3) / res
    if not len(e):
        return np.zeros(0, dtype=np.int64)
    cur = np.floor(np.broadcast_to(o, e.shape)).astype(np.int64)
    end = np.floor(e).astype(np.int64)
    d = e - o
    length = np.linalg.norm(d, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = d / np.where(length > 0, length, 1.0)[:, None]
        step = np.sign(u).astype(np.int64)
        bound = np.where(step > 0, cur + 1, cur).astype(np.float64)
        tmax = np.where(step != 0, (bound - o) / u, np.inf)
        tdelta = np.where(step != 0, 1.0 / np.abs(u), np.inf)
    n_steps = int(np.abs(end - cur).sum(axis=1).max())
    if n_steps > 3 * MAX_RAY_CELLS:
        raise UsageError(f"a ray crosses {n_steps} cells; lower max_range or raise octomap_resolution")
    active = np.any(cur != end, axis=1)
    out = [_pack(cur[active])]
    rows = np.arange(len(e))
    for it in range(n_steps):
        if it % 32 == 31:  # keep memory to the distinct cells, not rays x steps
            out = [_uniq(np.concatenate(out))]
        idx = rows[active]
        if not len(idx):
            break
        ax = np.argmin(tmax[idx], axis=1)
        passed = tmax[idx, ax] > length[idx]  # beyond the end point: done (octomap stops there too)
        cur[idx, ax] += step[idx, ax]
        tmax[idx, ax] += tdelta[idx, ax]
        done = passed | np.all(cur[idx] == end[idx], axis=1)
        active[idx[done]] = False
        keep = idx[~done]
        if len(keep):
            out.append(_pack(cur[keep]))
    return _uniq(np.concatenate(out)) if out else np.zeros(0, dtype=np.int64)


def build_octomap(
    model,
    q: np.ndarray,
    views: Sequence[SensorView],
    params: OctomapParams,
    *,
    frame_pose: np.ndarray | None = None,
    exclude: Sequence = (),
) -> Octomap:
    """Integrate ``views`` in order into one map, as MoveIt's updater does for each message.

    Args:
        model: The robot (for the self filter).
        q: The configuration the robot was in when the clouds were taken (the start state).
        views: Clouds with their sensor poses (planning frame).
        params: From :func:`setup_assist.runtime.sensors3d.octomap_params`.
        frame_pose: ``(4, 4)`` of ``octomap_frame`` in the planning frame (identity if None).
        exclude: Extra shapes to filter out of the clouds (see
            :func:`setup_assist.collision.octree.contained`: attached and world objects).
    """
    from setup_assist.collision.octree import contained

    res = float(params.resolution)
    Tm = np.eye(4) if frame_pose is None else np.asarray(frame_pose, dtype=np.float64)
    Tm_inv = np.linalg.inv(Tm)
    lo_keys = np.zeros(0, dtype=np.int64)
    lo_vals = np.zeros(0, dtype=np.float64)
    stats = {"points_read": 0, "points_used": 0, "points_self_filtered": 0, "points_clipped": 0, "points_nan": 0}
    for v in views:
        pts = v.cloud.subsampled(int(params.point_subsample))
        stats["points_read"] += int(len(v.cloud.points))
        fin = np.all(np.isfinite(pts), axis=1)
        stats["points_nan"] += int((~fin).sum())
        pts = pts[fin]
        dist = np.linalg.norm(pts, axis=1)  # in the sensor frame: distance from the sensor
        clip = dist > params.max_range
        S = Tm_inv @ np.asarray(v.pose, dtype=np.float64)  # sensor frame -> map frame
        origin = S[:3, 3]
        world_pts = pts @ v.pose[:3, :3].T + v.pose[:3, 3]
        inside = np.zeros(len(pts), dtype=bool)
        inside[~clip] = contained(model, q, world_pts[~clip], scale=params.padding_scale,
                                  padding=params.padding_offset, extra=exclude)
        map_pts = pts @ S[:3, :3].T + S[:3, 3]
        occ = _uniq(_pack(np.floor(map_pts[~clip & ~inside] / res)))
        mdl = _uniq(_pack(np.floor(map_pts[inside] / res)))
        cp = pts[clip]
        cp = cp / np.linalg.norm(cp, axis=1)[:, None] * params.max_range if len(cp) else cp
        clp = _uniq(_pack(np.floor((cp @ S[:3, :3].T + S[:3, 3]) / res)))
        stats["points_used"] += int((~clip & ~inside).sum())
        stats["points_self_filtered"] += int(inside.sum())
        stats["points_clipped"] += int(clip.sum())
        targets = np.concatenate([occ, mdl, clp])
        free = _uniq(np.concatenate([ray_keys(origin, (_unpack(targets) + 0.5) * res, res), clp]))
        occ = _minus(occ, mdl)
        free = _minus(free, occ)
        lo_keys, lo_vals = _update(lo_keys, lo_vals, free, LOG_MISS)
        lo_keys, lo_vals = _update(lo_keys, lo_vals, occ, LOG_HIT)
        lo_keys, lo_vals = _update(lo_keys, lo_vals, mdl, CLAMP_MIN - CLAMP_MAX)
    occupied = lo_keys[lo_vals > 0.0]
    stats["cells_free"] = int((lo_vals <= 0.0).sum())
    return Octomap(_unpack(occupied), res, params.frame, Tm, params, stats)


def _update(keys: np.ndarray, vals: np.ndarray, new: np.ndarray, delta: float) -> tuple[np.ndarray, np.ndarray]:
    """``updateNode(key, delta)`` for every key of ``new`` (unknown cells start at log-odds 0), clamped."""
    if not len(new):
        return keys, vals
    allk = _uniq(np.concatenate([keys, new]))
    out = np.zeros(len(allk))
    out[np.searchsorted(allk, keys)] = vals
    i = np.searchsorted(allk, new)
    out[i] = np.clip(out[i] + delta, CLAMP_MIN, CLAMP_MAX)
    return allk, out


def _collision_shape(o, body: str | None = None):
    from setup_assist.collision.checker import WorldObject

    return WorldObject(body or o.name, o.kind, tuple(o.size), np.asarray(o.pose, dtype=float), o.vertices, o.faces).shape()


def attached_shapes(scene) -> list:
    """``(link, Shape)`` of every attached object's shapes (poses in the link frame)."""
    out = []
    for a in getattr(scene, "attached", ()) or ():
        for o in a.shapes:
            out.append((a.link, _collision_shape(o, a.name)))
    return out


def exclude_shapes(scene) -> list:
    """Shapes MoveIt's planning scene monitor masks out of the clouds besides the robot's links:
    attached objects (on their link) and world objects (planning frame)."""
    world = getattr(scene, "world", scene)
    return attached_shapes(scene) + [(None, _collision_shape(o)) for o in world or ()]


def scene_collider(pm, scene, octomap: Octomap, geometry: str, padding: float):
    """The octree collider of ``octomap`` for ``pm``'s robot and ``scene``'s attached objects."""
    from setup_assist.errors import PlanningError, SetupAssistError

    try:
        return octomap.collider(pm.model, geometry=geometry, padding=padding, attached=attached_shapes(scene))
    except SetupAssistError as e:
        raise PlanningError(f"cannot build the octomap collision check: {e.message}") from e


def parse_sensor_origin(text: str) -> np.ndarray:
    """``x,y,z[,qx,qy,qz,qw]`` → ``(4, 4)``.

    Raises:
        UsageError: not 3 or 7 numbers, or a zero quaternion.
    """
    from setup_assist.runtime.scene import pose_matrix

    try:
        vals = [float(x) for x in text.replace(" ", ",").split(",") if x]
    except ValueError:
        vals = []
    if len(vals) not in (3, 7) or not all(np.isfinite(vals)):
        raise UsageError(f"--sensor-origin {text!r}: expected x,y,z or x,y,z,qx,qy,qz,qw (finite numbers)")
    try:
        return pose_matrix(vals[:3], vals[3:] if len(vals) == 7 else (0, 0, 0, 1))
    except ValueError as e:
        raise UsageError(f"--sensor-origin {text!r}: {e}") from None


def octomap_from_files(pm, q0, files, *, origin: str | None = None, frame: str | None = None, world=()) -> Octomap:
    """The map of the cloud ``files`` for ``pm``'s package, the robot at ``q0`` (the start state).

    The clouds' points are in the sensor's frame; the sensor's pose is ``origin``
    (``x,y,z[,qx,qy,qz,qw]``) in ``frame`` (default the planning frame), else a PCD file's
    ``VIEWPOINT`` in that frame, else the frame itself. ``world``'s objects are filtered out too.

    Raises:
        UsageError: a bad file, origin or frame.
    """
    from setup_assist.runtime.pointcloud import read_pointcloud
    from setup_assist.runtime.sensors3d import octomap_params

    frames = tuple({v.parent_frame for v in pm.srdf.virtual_joints} | {pm.model.root_link, "world"})
    params = octomap_params(pm.layout)
    base = frame_pose(pm.model, q0, frame or "", frames, "--sensor-frame")
    sensor = parse_sensor_origin(origin) if origin else None
    views = []
    for f in files:
        cloud = read_pointcloud(f)
        if sensor is not None:
            views.append(SensorView(cloud, base @ sensor, "--sensor-origin"))
        elif cloud.viewpoint is not None:
            views.append(SensorView(cloud, base @ cloud.viewpoint, f"{f} VIEWPOINT"))
        else:
            views.append(SensorView(cloud, base, frame or "the planning frame"))
    mframe = frame_pose(pm.model, q0, params.frame, frames, f"octomap_frame ({params.sources.get('octomap_frame')})")
    om = build_octomap(pm.model, q0, views, params, frame_pose=mframe, exclude=exclude_shapes(world))
    om.stats["clouds"] = [{"file": str(v.cloud.path), "format": v.cloud.format, "sensor_pose_from": v.source} for v in views]
    return om


def frame_pose(model, q: np.ndarray, frame: str, planning_frames: Sequence[str], what: str) -> np.ndarray:
    """``(4, 4)`` of ``frame`` (a planning frame name or a robot link at ``q``) in the planning frame."""
    if not frame or frame in planning_frames:
        return np.eye(4)
    if not model.has_link(frame):
        raise UsageError(
            f"{what} '{frame}' is neither the planning frame ({', '.join(planning_frames)}) nor a link of the robot"
        )
    from setup_assist.model import Kinematics

    kin = Kinematics.from_model(model)
    return kin.forward(np.asarray(q, dtype=np.float64)[None])[0][kin.link_names.index(frame)]


__all__ = ["Octomap", "SensorView", "attached_shapes", "exclude_shapes", "octomap_from_files", "scene_collider", "build_octomap", "frame_pose", "parse_sensor_origin", "ray_keys"]
