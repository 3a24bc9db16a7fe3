"""sensors_3d.yaml as occupancy_map_monitor's updaters read it (rules: tests/emit/moveit_rules.py)."""

from __future__ import annotations

import yaml
from emit_helpers import REPO, generate
from moveit_rules import load_package, sensor_reads

from setup_assist.emit import load_spec
from setup_assist.model import PackageMap

SPEC = """\
sensors:
  - name: head_cloud
    type: point_cloud
    point_cloud_topic: /head/points
    filtered_cloud_topic: head_filtered
  - name: wrist_depth
    type: depth_image
    image_topic: /wrist/depth/image_raw
    filtered_cloud_topic: wrist_filtered
    padding_offset: 0.00001
"""


def test_every_sensor_key_written_is_read_by_moveit(tmp_path, demo_model):
    """Each updater loads, and reads every key the package writes, with the type it reads.

    DepthImageOctomapUpdater stops reading at its first missing key (skip_vertical_pixels comes
    before filtered_cloud_topic): without the skip keys written, filtered_cloud_topic was ignored.
    """
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(SPEC)
    pkg = tmp_path / "demo_arm_moveit_config"
    generate(demo_model, pkg, spec=load_spec(spec_file), samples=300)
    pm = PackageMap.from_options([f"demo_arm_description={REPO / 'robots/demo_arm'}", f"demo_arm_moveit_config={pkg}"])
    loaded = load_package(pkg, "demo_arm", pm.find)
    assert loaded.sensors_3d is not None and loaded.sensors_3d["sensors"] == ["head_cloud", "wrist_depth"]
    for name in loaded.sensors_3d["sensors"]:
        r = sensor_reads(loaded.sensors_3d[name])
        assert r.loaded and not r.type_errors, (name, r)
        assert r.never_read == [], f"{name}: MoveIt never reads {r.never_read}"
    depth = loaded.sensors_3d["wrist_depth"]
    assert depth["filtered_cloud_topic"] == "wrist_filtered" and depth["padding_offset"] == 1e-05
    # MoveIt's own defaults (DepthImageOctomapUpdater's constructor): writing them changes nothing else
    assert (depth["skip_vertical_pixels"], depth["skip_horizontal_pixels"]) == (4, 6)


def test_sensor_rules_see_what_moveit_drops():
    """The rule itself: a missing depth key ends the reading; a point cloud needs every key; types are strict."""
    depth = {
        "sensor_plugin": "occupancy_map_monitor/DepthImageOctomapUpdater",
        "image_topic": "/d",
        "queue_size": 5,
        "near_clipping_plane_distance": 0.3,
        "far_clipping_plane_distance": 5.0,
        "shadow_threshold": 0.2,
        "padding_scale": 4.0,
        "padding_offset": 0.03,
        "max_update_rate": 1.0,
        "filtered_cloud_topic": "f",
    }
    r = sensor_reads(depth)
    assert r.loaded and r.never_read == ["filtered_cloud_topic"]
    cloud = yaml.safe_load(
        "sensor_plugin: occupancy_map_monitor/PointCloudOctomapUpdater\npoint_cloud_topic: /p\nmax_range: 5\n"
        "padding_offset: 0.1\npadding_scale: 1.0\npoint_subsample: 1\nmax_update_rate: 1.0\n"
    )
    r = sensor_reads(cloud)
    assert not r.loaded and r.type_errors == ["max_range: int 5, read as float"]  # and filtered_cloud_topic missing
