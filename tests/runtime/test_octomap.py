"""A sensed world: a point cloud becomes an octomap (MoveIt's PointCloudOctomapUpdater), self filter included."""

from __future__ import annotations

import json

import numpy as np
import pytest

from setup_assist.cli import main
from setup_assist.runtime.scene import SceneObject, pose_matrix

ARM = [0.6, 0.0, -1.6, 0.0, 2.2, 0.785]  # joints 2..7: the hand low, beside the table
START = {"panda_joint1": -1.0, **{f"panda_joint{i + 2}": v for i, v in enumerate(ARM)}}
GOAL = {"panda_joint1": 1.0, **{f"panda_joint{i + 2}": v for i, v in enumerate(ARM)}}
#: The table top the cloud is sampled from: x 0.3..0.8, y -0.25..0.25, surface at z = 0.295.
TABLE = SceneObject("table", "box", (0.5, 0.5, 0.02), pose_matrix((0.55, 0.0, 0.285), (0, 0, 0, 1)))


def _joints(d):
    return ",".join(f"{k}={v}" for k, v in d.items())


def _q(pm, d):
    q = pm.start_state().copy()
    for k, v in d.items():
        q[pm.limits.joint_names.index(k)] = v
    return q


def _arm_points(pm, q, rng, per_link=150):
    """Points on the robot's own links at ``q`` (mesh vertices), as a camera sees the arm."""
    from setup_assist.collision.shapes import robot_shapes

    T = pm.kin.forward(q[None])[0]
    out = []
    for s in robot_shapes(pm.model, "mesh")[0]:
        if len(s.vertices):
            P = T[pm.kin.link_names.index(s.body)] @ s.origin
            v = s.vertices[rng.choice(len(s.vertices), min(per_link, len(s.vertices)), replace=False)]
            out.append(v @ P[:3, :3].T + P[:3, 3])
    return np.concatenate(out)


def _write_ply(path, pts):
    head = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(pts)}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    path.write_bytes(head.encode() + np.asarray(pts, dtype="<f4").tobytes())


def _sensors(pkg, padding_offset):
    (pkg / "config" / "sensors_3d.yaml").write_text(
        "sensors:\n  - camera\n"
        "camera:\n  sensor_plugin: occupancy_map_monitor/PointCloudOctomapUpdater\n"
        "  point_cloud_topic: /camera/points\n  max_range: 5.0\n  point_subsample: 1\n"
        f"  padding_offset: {padding_offset}\n  padding_scale: 1.0\n  max_update_rate: 1.0\n"
        "  filtered_cloud_topic: filtered_cloud\n"
        "octomap_resolution: 0.02\noctomap_frame: panda_link0\n"
    )


@pytest.fixture
def sensed(tmp_path, panda_pkg, panda_pm):
    import shutil

    pkg = tmp_path / "panda_moveit_config"
    shutil.copytree(panda_pkg, pkg)
    rng = np.random.default_rng(7)
    xs, ys = np.meshgrid(np.arange(0.30, 0.80, 0.01), np.arange(-0.25, 0.25, 0.01))
    table = np.c_[xs.ravel(), ys.ravel(), np.full(xs.size, 0.295)]
    cloud = np.concatenate([table, _arm_points(panda_pm, _q(panda_pm, START), rng)])
    ply = tmp_path / "cloud.ply"
    _write_ply(ply, cloud)
    return pkg, ply


def _plan(pkg, ply, erd, tmp_path, *extra):
    out = tmp_path / "plan.json"
    args = ["plan", str(pkg), "--group", "arm", "--start-joints", _joints(START), "--goal-joints", _joints(GOAL),
            "--pointcloud", str(ply), "--json", str(out), "--time", "5", "--seed", "3", "-q", *extra]
    for p in erd.package_paths:
        args += ["--package-path", p]
    rc = main(args)
    return rc, json.loads(out.read_text()) if out.exists() else None


def test_plan_avoids_the_sensed_table_and_filters_the_arm(sensed, panda_pm, panda_erd, tmp_path):
    from setup_assist.runtime import StateValidity

    pkg, ply = sensed
    _sensors(pkg, 0.1)
    table = StateValidity(panda_pm, [TABLE])  # the table as a box: a check that does not use the octomap
    s, g = _q(panda_pm, START), _q(panda_pm, GOAL)
    straight = s + np.linspace(0, 1, 200)[:, None] * (g - s)
    assert table.valid(s[None])[0] and table.valid(g[None])[0]
    assert not table.valid(straight).all()  # the direct motion goes through the table: the plan must not

    rc, res = _plan(pkg, ply, panda_erd, tmp_path)
    assert rc == 0, res.get("message")
    om = res["octomap"]
    assert om["points_self_filtered"] > 500 and om["cells_occupied"] > 500
    assert om["sources"]["padding_offset"].startswith("config/sensors_3d.yaml:8 (camera)")
    assert om["sources"]["octomap_resolution"].startswith("config/sensors_3d.yaml:12") and om["resolution"] == 0.02
    names = res["joint_names"]
    path = np.array([p["positions"] for p in res["points"]])
    Q = np.repeat(panda_pm.start_state()[None], len(path), 0)
    for k, n in enumerate(names):
        Q[:, panda_pm.limits.joint_names.index(n)] = path[:, k]
    dense = np.concatenate([a + np.linspace(0, 1, 20)[:, None] * (b - a) for a, b in zip(Q[:-1], Q[1:])])
    assert table.valid(dense).all()  # the sensed table was avoided


def test_no_padding_leaves_the_arm_in_the_map(sensed, panda_erd, tmp_path, capsys):
    pkg, ply = sensed
    _sensors(pkg, 0.0)  # a YAML float: MoveIt (rclcpp) refuses the integer 0 for a double
    rc, _ = _plan(pkg, ply, panda_erd, tmp_path)
    err = capsys.readouterr().err
    assert rc == 1
    assert "start state is invalid: link panda_link0 collides with the octomap near" in err, err
    assert "link panda_hand collides with the octomap" in err


def test_octomap_matches_moveit_semantics(panda_pm):
    """Clipping at max_range, free rays carving earlier cells, the self filter's padding."""
    from setup_assist.runtime.octomap import SensorView, build_octomap, ray_keys
    from setup_assist.runtime.pointcloud import PointCloud
    from setup_assist.runtime.sensors3d import OctomapParams

    keys = ray_keys(np.zeros(3) + 0.05, np.array([[0.95, 0.05, 0.05]]), 0.1)
    assert len(keys) == 9  # cells 0..8 along x; the end cell (9) is not on the ray, as octomap's computeRayKeys
    far = np.array([[3.0, 0.0, 1.5], [0.0, 3.0, 1.5]])  # beyond a 2 m max_range from the sensor at (0,0,1.5)
    c = lambda k: (k + 0.5) * 0.05  # noqa: E731 - a cell centre
    wall = np.array([[c(20), c(j), c(k)] for j in range(-6, 6) for k in range(24, 36)])
    pose = pose_matrix((0.0, 0.0, 1.5), (0, 0, 0, 1))
    p = OctomapParams(max_range=2.0, resolution=0.05, padding_offset=0.05)
    q = panda_pm.start_state()
    cloud = PointCloud(np.concatenate([wall, far]) - [0, 0, 1.5], len(wall) + 2, 1, None, "t", "test")
    om = build_octomap(panda_pm.model, q, [SensorView(cloud, pose, "test")], p)
    assert om.stats["points_clipped"] == 2 and len(om.keys) == len(wall)
    assert np.all(np.abs(om.centers[:, 0] - 1.025) < 1e-9)
    # a second cloud from the same sensor sees through the wall's upper half: rays to points behind it make it free
    behind = np.array([[c(30), c(j), c(k)] for j in range(-6, 6) for k in range(30, 36)])
    c2 = PointCloud(behind - [0, 0, 1.5], len(behind), 1, None, "t2", "test")
    v1 = SensorView(cloud, pose, "test")
    om2 = build_octomap(panda_pm.model, q, [v1] + [SensorView(c2, pose, "test")] * 3, p)
    wall_left = om2.centers[np.abs(om2.centers[:, 0] - 1.025) < 1e-9]
    assert 0 < len(wall_left) < len(wall)  # three misses outweigh one hit on the carved cells
    # the self filter: a point on the robot's base, kept with padding 0 only when it is outside the link
    from setup_assist.collision.octree import contained

    T = panda_pm.kin.forward(q[None])[0][panda_pm.kin.link_names.index("panda_link0")]
    pt = (T @ [0.0, 0.0, 0.05, 1.0])[:3]
    assert contained(panda_pm.model, q, pt[None], scale=1.0, padding=0.0)[0]
    out = pt - [0.3, 0.0, 0.0]  # 30 cm behind the base's origin: 14.6 cm behind its hull
    assert not contained(panda_pm.model, q, out[None], scale=1.0, padding=0.1)[0]
    assert contained(panda_pm.model, q, out[None], scale=1.0, padding=0.2)[0]
    assert contained(panda_pm.model, q, out[None], scale=5.0, padding=0.0)[0]  # padding_scale grows it about its centre


def test_cli_errors(sensed, panda_erd, tmp_path):
    pkg, ply = sensed
    base = ["plan", str(pkg), "--group", "arm", "--goal-joints", _joints(GOAL), "-q"]
    for p in panda_erd.package_paths:
        base += ["--package-path", p]
    assert main([*base, "--sensor-origin", "0,0,1"]) == 2
    assert main([*base, "--pointcloud", str(ply), "--sensor-origin", "0,0"]) == 2
    assert main([*base, "--pointcloud", str(ply), "--sensor-frame", "no_such_link"]) == 2
    bad = tmp_path / "bad.pcd"
    bad.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n0 0 0\n")
    assert main([*base, "--pointcloud", str(bad)]) == 2
    v = ["validate", str(pkg), "--no-dynamic", "-q", *[a for p in panda_erd.package_paths for a in ("--package-path", p)]]
    assert main([*v, "--sensor-frame", "panda_hand"]) == 2  # needs --pointcloud
    assert main([*v, "--pointcloud", str(bad)]) == 2
    assert main([*v, "--pointcloud", str(ply)]) == 0  # the default padding filters the arm out: clean


SENSORS_BAD = """\
sensors:
  - kinect
  - depth
  - listed_only
  - {sensor_plugin: occupancy_map_monitor/PointCloudOctomapUpdater}
kinect:
  sensor_plugin: occupancy_map_monitor/PointCloudOctomapUpdater
  point_cloud_topic: /camera/points
  max_range: -1.0
  point_subsample: 0.5
  padding_ofset: 0.1
  padding_scale: 1.0
  max_update_rate: 1.0
  filtered_cloud_topic: filtered_cloud
depth:
  sensor_plugin: occupancy_map_monitor/DepthCameraUpdater
octomap_resolution: 0
"""


def test_an_integer_where_an_updater_reads_a_double_is_an_error(tmp_path):
    """rclcpp refuses `max_range: 5` where PointCloudOctomapUpdater reads a double; the offline map
    then uses the default, as for any value MoveIt would not take."""
    from types import SimpleNamespace

    from setup_assist.runtime.sensors3d import octomap_params, sensor_findings

    (tmp_path / "config").mkdir()
    body = (
        "sensors:\n  - camera\ncamera:\n  sensor_plugin: occupancy_map_monitor/PointCloudOctomapUpdater\n"
        "  point_cloud_topic: /camera/points\n  max_range: 5\n  point_subsample: 1\n  padding_offset: 0.1\n"
        "  padding_scale: 1.0\n  max_update_rate: 1.0\n  filtered_cloud_topic: filtered_cloud\noctomap_resolution: 1\n"
    )
    (tmp_path / "config" / "sensors_3d.yaml").write_text(body)
    lay = SimpleNamespace(root=tmp_path, launch_calls=())
    got = {(f.code, f.line) for f in sensor_findings(lay)}
    assert got == {("sensors3d-invalid-param", 6), ("sensors3d-octomap-param", 12)}
    assert octomap_params(lay).sources["max_range"].startswith("default")
    (tmp_path / "config" / "sensors_3d.yaml").write_text(body.replace(": 5\n", ": 5.0\n").replace(": 1\n", ": 1.0\n", 2))
    assert [(f.code, f.line) for f in sensor_findings(lay)] == [("sensors3d-invalid-param", 7)]  # point_subsample 1.0


MSA_DEPTH = """\
sensors:
  - kinect_depthimage
kinect_depthimage:
  sensor_plugin: occupancy_map_monitor/DepthImageOctomapUpdater
  image_topic: /head_mount_kinect/depth_registered/image_raw
  queue_size: 5
  near_clipping_plane_distance: 0.3
  far_clipping_plane_distance: 5.0
  shadow_threshold: 0.2
  padding_scale: 4.0
  padding_offset: 0.03
  max_update_rate: 1.0
  filtered_cloud_topic: filtered_cloud
"""


def test_depth_updater_reads_its_keys_until_the_first_missing_one(tmp_path):
    """DepthImageOctomapUpdater::setParams is one && chain whose result it ignores: MSA's file (no
    skip_*_pixels) loads, but its filtered_cloud_topic is never read. A warning, not an error."""
    from types import SimpleNamespace

    from setup_assist.runtime.sensors3d import sensor_findings

    (tmp_path / "config").mkdir()
    f = tmp_path / "config" / "sensors_3d.yaml"
    lay = SimpleNamespace(root=tmp_path, launch_calls=())
    f.write_text(MSA_DEPTH)
    (w,) = sensor_findings(lay)
    assert (w.code, w.severity, w.line) == ("sensors3d-missing-param", "warning", 3)
    assert "no 'skip_vertical_pixels'" in w.message and "filtered_cloud_topic is never read" in w.message
    f.write_text(MSA_DEPTH.replace("  filtered_cloud_topic", "  skip_vertical_pixels: 4\n  skip_horizontal_pixels: 6\n  filtered_cloud_topic"))
    assert sensor_findings(lay) == []  # what generate writes
    # shadow_threshold missing: the integer padding_scale after it is never read, so no type error
    f.write_text(MSA_DEPTH.replace("  shadow_threshold: 0.2\n", "").replace("padding_scale: 4.0", "padding_scale: 4"))
    (w,) = sensor_findings(lay)
    assert w.severity == "warning" and "padding_scale, padding_offset, max_update_rate, filtered_cloud_topic are never read" in w.message
    f.write_text(MSA_DEPTH.replace("queue_size: 5", "queue_size: 5.0"))  # read: rclcpp refuses it, not loaded
    assert [(x.code, x.line, x.severity) for x in sensor_findings(lay)] == [("sensors3d-invalid-param", 6, "error")]


def test_sensors_3d_findings(tmp_path):
    from types import SimpleNamespace

    from setup_assist.runtime.sensors3d import octomap_params, sensor_findings

    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "sensors_3d.yaml").write_text(SENSORS_BAD)
    lay = SimpleNamespace(root=tmp_path, launch_calls=())
    got = {(f.code, f.line, f.severity) for f in sensor_findings(lay)}
    assert got == {
        ("sensors3d-octomap-param", 17, "error"),
        ("sensors3d-schema", 4, "error"),  # listed_only has no mapping
        ("sensors3d-schema", 5, "error"),  # the ROS 1 list-of-mappings form
        ("sensors3d-invalid-param", 9, "error"),  # max_range -1
        ("sensors3d-invalid-param", 10, "error"),  # point_subsample 0.5
        ("sensors3d-missing-param", 6, "error"),  # padding_offset (misspelt)
        ("sensors3d-unknown-param", 11, "warning"),  # padding_ofset
        ("sensors3d-unknown-plugin", 16, "error"),
    }
    p = octomap_params(lay)  # invalid values fall back to the defaults, and say so
    assert (p.max_range, p.point_subsample, p.padding_offset, p.resolution) == (5.0, 1, 0.1, 0.1)
    assert p.sources["padding_offset"].startswith("default") and p.sensor == "kinect"
    (tmp_path / "config" / "sensors_3d.yaml").write_text("sensors: []\n")
    assert sensor_findings(lay) == []
    (tmp_path / "launch").mkdir()
    (tmp_path / "launch" / "demo.launch.py").write_text(
        'move_group = Node(parameters=[{"octomap_frame": "world", "octomap_resolution": 0.05}])\n'
    )
    p = octomap_params(lay)
    assert (p.frame, p.resolution) == ("world", 0.05)
    assert p.sources["octomap_resolution"] == "launch/demo.launch.py:1 (move_group parameter)"


def test_validate_reports_the_arm_in_the_octomap(sensed, panda_erd):
    from setup_assist.runtime import PackageOptions
    from setup_assist.validate import ValidateOptions, validate_config
    from setup_assist.validate.sensing import SensingOptions

    pkg, ply = sensed
    opts = lambda: ValidateOptions(  # noqa: E731
        package=PackageOptions(package_paths=panda_erd.package_paths), dynamic=False,
        sensing=SensingOptions((str(ply),)),
    )
    _sensors(pkg, 0.0)  # a YAML float: MoveIt (rclcpp) refuses the integer 0 for a double
    r = validate_config(pkg, opts())
    f = [x for x in r.findings if x.code == "octomap-start-collision"]
    assert len(f) == 1 and f[0].severity == "error" and f[0].line == 8 and f[0].path.endswith("sensors_3d.yaml")
    assert "panda_link0 collides with the octomap" in f[0].message
    _sensors(pkg, 0.1)
    r = validate_config(pkg, opts())
    assert not [x for x in r.findings if x.code.startswith(("octomap", "sensors3d"))]


def test_attached_object_against_the_octomap(panda_pm):
    """An attached object is filtered out of the cloud (MoveIt excludes attached bodies) and checked against the map."""
    from dataclasses import replace

    from setup_assist.runtime import StateValidity
    from setup_assist.runtime.octomap import SensorView, build_octomap, exclude_shapes
    from setup_assist.runtime.pointcloud import PointCloud
    from setup_assist.runtime.scene import PlanningScene
    from setup_assist.runtime.sensors3d import OctomapParams

    q = _q(panda_pm, START)
    hand = panda_pm.kin.forward(q[None])[0][panda_pm.kin.link_names.index("panda_hand")][:3, 3]
    touch = ("panda_hand", "panda_leftfinger", "panda_rightfinger")

    def rod_scene(length):  # a 4 x 4 cm rod hanging from 6 cm under the hand
        c = hand - [0.0, 0.0, 0.06 + length / 2]
        rod = SceneObject("rod", "box", (0.04, 0.04, length), pose_matrix(c, (0, 0, 0, 1)))
        return PlanningScene.of([rod], panda_pm).attach(panda_pm, "rod", "panda_hand", q, touch_links=touch), c

    short, c = rod_scene(0.2)  # its end 26 cm under the hand
    xs, ys = np.meshgrid(np.arange(-0.15, 0.15, 0.01), np.arange(-0.15, 0.15, 0.01))
    floor = np.c_[hand[0] + xs.ravel(), hand[1] + ys.ravel(), np.full(xs.size, hand[2] - 0.30)]
    on_rod = np.c_[np.full(20, c[0] + 0.02), np.full(20, c[1]), c[2] + np.linspace(-0.09, 0.09, 20)]
    pts = np.concatenate([floor, on_rod])
    params = OctomapParams(resolution=0.02, padding_offset=0.01)
    om = build_octomap(panda_pm.model, q, [SensorView(PointCloud(pts, len(pts), 1, None, "t", "t"), np.eye(4), "t")],
                       params, exclude=exclude_shapes(short))
    assert om.stats["points_self_filtered"] == 20  # the rod's own points are not obstacles; the floor's stay
    assert StateValidity(panda_pm, replace(short, octomap=om)).valid(q[None])[0]
    long, _ = rod_scene(0.3)  # reaches 36 cm under the hand: 6 cm into the floor
    why = StateValidity(panda_pm, replace(long, octomap=om)).explain(q)
    assert why is not None and why.startswith("attached object 'rod' collides with the octomap near"), why
    assert "link" not in why  # the robot itself is clear


def test_sensor_pose_from_viewpoint_or_origin(panda_pm, tmp_path):
    """Points are in the sensor frame; its pose comes from --sensor-origin, else the PCD VIEWPOINT: same map."""
    from setup_assist.runtime.octomap import octomap_from_files

    q = panda_pm.start_state()
    xs, ys = np.meshgrid(0.405 + 0.02 * np.arange(20), -0.195 + 0.02 * np.arange(20))  # off the 0.1 m cell faces
    world = np.c_[xs.ravel(), ys.ravel(), np.full(xs.size, 0.35)]
    w = pose_matrix((1.0, 0.5, 1.2), (0.2, 0.3, -0.1, 0.927))  # the camera, somewhere above
    local = (world - w[:3, 3]) @ w[:3, :3]  # the same points in the camera's frame
    ply = tmp_path / "w.ply"
    _write_ply(ply, world)
    x, y, z = w[:3, 3]
    from scipy.spatial.transform import Rotation

    qx, qy, qz, qw = Rotation.from_matrix(w[:3, :3]).as_quat()
    pcd = tmp_path / "c.pcd"
    pcd.write_text(
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {len(local)}\nHEIGHT 1\nVIEWPOINT {x} {y} {z} {qw} {qx} {qy} {qz}\nPOINTS {len(local)}\nDATA ascii\n"
        + "\n".join(" ".join(f"{v:.9g}" for v in p) for p in local) + "\n"
    )
    a = octomap_from_files(panda_pm, q, [str(ply)])
    b = octomap_from_files(panda_pm, q, [str(pcd)])
    c = octomap_from_files(panda_pm, q, [str(pcd)], origin=f"{x},{y},{z},{qx},{qy},{qz},{qw}")
    assert len(a.keys) == len(b.keys) == 16  # 4 x 4 cells of 0.1 m (the default octomap_resolution)
    assert {tuple(k) for k in a.keys} == {tuple(k) for k in b.keys} == {tuple(k) for k in c.keys}
    assert b.stats["clouds"][0]["sensor_pose_from"].endswith("VIEWPOINT")
    # a link frame: the camera on the hand, 10 cm along its z axis
    d = octomap_from_files(panda_pm, q, [str(ply)], origin="0,0,0.1", frame="panda_hand")
    assert d.stats["points_clipped"] == 0 and {tuple(k) for k in d.keys} != {tuple(k) for k in a.keys}


def test_ray_walk_is_octomaps_dda():
    """Each ray visits |dx|+|dy|+|dz| cells besides the end cell, face-connected, covering every cell the segment crosses."""
    from setup_assist.runtime.octomap import _unpack, ray_keys

    rng = np.random.default_rng(1)
    res = 0.05
    for _ in range(60):
        o, e = rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3)
        cells = {tuple(c) for c in _unpack(ray_keys(o, e[None], res))}
        start, end = tuple(np.floor(o / res).astype(int)), tuple(np.floor(e / res).astype(int))
        assert end not in cells and (start in cells or start == end)
        assert len(cells) == int(np.abs(np.subtract(end, start)).sum())
        t = np.linspace(0, 1, 20000)[:, None]
        seen = {tuple(c) for c in np.floor((o + t * (e - o)) / res).astype(int)}
        assert seen - {end} <= cells


def test_known_world_objects_are_filtered_out(panda_pm):
    """As MoveIt's planning scene monitor does: points on a --scene object do not become octomap cells."""
    from setup_assist.runtime.octomap import SensorView, build_octomap, exclude_shapes
    from setup_assist.runtime.pointcloud import PointCloud
    from setup_assist.runtime.scene import PlanningScene
    from setup_assist.runtime.sensors3d import OctomapParams

    xs, ys = np.meshgrid(np.arange(0.32, 0.78, 0.02), np.arange(-0.23, 0.23, 0.02))
    top = np.c_[xs.ravel(), ys.ravel(), np.full(xs.size, 0.294)]  # on TABLE's top face (z 0.275..0.295)
    wall = np.c_[np.full(50, 1.2), np.linspace(-0.5, 0.5, 50), np.full(50, 0.5)]  # not on any object
    pts = np.concatenate([top, wall])
    view = SensorView(PointCloud(pts, len(pts), 1, None, "t", "t"), np.eye(4), "t")
    q = panda_pm.start_state()
    p = OctomapParams(resolution=0.02, padding_offset=0.0)
    with_table = build_octomap(panda_pm.model, q, [view], p, exclude=exclude_shapes(PlanningScene.of([TABLE], panda_pm)))
    assert with_table.stats["points_self_filtered"] == len(top) and np.all(with_table.centers[:, 0] > 1.19)
    without = build_octomap(panda_pm.model, q, [view], p)
    assert without.stats["points_self_filtered"] == 0 and len(without.keys) > len(with_table.keys)
