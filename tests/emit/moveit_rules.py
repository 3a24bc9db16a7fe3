"""A small pure-Python re-implementation of how ``moveit_configs_utils`` loads a config package.

Written from ``moveit_configs_utils/moveit_configs_builder.py`` (MoveIt 2 main; reference §3 of
../shared/docs/moveit_reference.md), independently of the generator, so tests can assert that a
generated package loads the way MoveIt would load it. ``load_yaml`` of a missing file raises in
MoveIt (``ParameterBuilderFileNotFoundError``): here :class:`LoaderError`.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

DEFAULT_PIPELINES = ("chomp", "ompl", "pilz_industrial_motion_planner", "stomp")  # default_configs/*_planning.yaml


class LoaderError(Exception):
    """What MoveIt would raise (a missing required file, an ambiguous controllers file, ...)."""


@dataclass
class Loaded:
    """What ``MoveItConfigsBuilder(robot_name, package_name=...).to_moveit_configs()`` would read."""

    urdf_path: Path
    urdf_rule: str
    xacro_args: dict[str, str]
    srdf_path: Path
    srdf_rule: str
    kinematics: dict
    joint_limits: dict
    pilz_cartesian_limits: dict
    controllers_file: Path | None
    trajectory_execution: dict
    pipelines: list[str]
    default_pipeline: str
    pipeline_params: dict[str, dict | None]
    sensors_3d: dict | None
    warnings: list[str] = field(default_factory=list)
    moveit_cpp: dict | None = None  # .moveit_cpp(): load_yaml(config/moveit_cpp.yaml), raises if absent


def _load_yaml(path: Path):
    if not path.is_file():
        raise LoaderError(f"file not found: {path}")
    return yaml.safe_load(path.read_text())


def _matches(folder: Path, pattern: re.Pattern) -> list[str]:
    if not folder.exists():
        return []
    return [m.group(1) for c in sorted(folder.iterdir()) if c.is_file() and (m := pattern.search(c.name))]


def load_package(pkg: Path, robot_name: str, share_dir: Callable[[str], Path]) -> Loaded:
    """Apply the builder's rules to ``pkg`` for ``robot_name``; ``share_dir(name)`` = ament lookup."""
    warnings: list[str] = []
    sa_file = pkg / ".setup_assistant"
    urdf_pkg = urdf_rel = None
    rule = ""
    xacro_args: dict[str, str] = {}
    srdf_rel = None
    modified = Path("config") / f"{robot_name}.urdf.xacro"
    if (pkg / modified).exists():
        urdf_pkg, urdf_rel, rule = pkg, modified, "modified urdf.xacro"
    if sa_file.exists():
        config = (_load_yaml(sa_file) or {}).get("moveit_setup_assistant_config", {})
        urdf_config = config.get("urdf", config.get("URDF"))
        if urdf_config:
            if urdf_pkg is None:
                urdf_pkg, urdf_rel, rule = (
                    share_dir(urdf_config["package"]),
                    Path(urdf_config["relative_path"]),
                    ".setup_assistant urdf",
                )
            if xa := urdf_config.get("xacro_args"):
                xacro_args = dict(arg.split(":=") for arg in xa.split(" ") if arg)
        srdf_config = config.get("srdf", config.get("SRDF"))
        if srdf_config:
            srdf_rel = Path(srdf_config["relative_path"])
    if not urdf_pkg or not urdf_rel:
        warnings.append("Cannot infer URDF")
        urdf_pkg, urdf_rel, rule = pkg, Path("config") / f"{robot_name}.urdf", "fallback"
    srule = ".setup_assistant srdf"
    if not srdf_rel:
        warnings.append("Cannot infer SRDF")
        srdf_rel, srule = Path("config") / f"{robot_name}.srdf", "fallback"
    srdf_path = pkg / srdf_rel
    if not srdf_path.is_file():
        raise LoaderError(f"SRDF not found: {srdf_path}")
    kinematics = _load_yaml(pkg / "config" / "kinematics.yaml")
    joint_limits = _load_yaml(pkg / "config" / "joint_limits.yaml")

    # trajectory_execution
    folder = pkg / "config"
    names = _matches(folder, re.compile(r"^(.*)_controllers.yaml$"))
    controllers_file = None
    te: dict = {"moveit_manage_controllers": True}
    if not names:
        warnings.append("no *_controllers.yaml")
    else:
        chosen = (
            names[0] if len(names) == 1 else next((n for n in ("moveit", "moveit2", robot_name) if n in names), None)
        )
        if chosen is None:
            raise LoaderError(f"Unable to guess which parameter file to load: {names}")
        controllers_file = folder / f"{chosen}_controllers.yaml"
        te.update(_load_yaml(controllers_file))

    # planning pipelines (load_all=True)
    pipelines = _matches(folder, re.compile(r"^(.*)_planning.yaml$"))
    for p in DEFAULT_PIPELINES:
        if p not in pipelines:
            pipelines.append(p)
    default = "ompl" if "ompl" in pipelines else pipelines[0]
    params: dict[str, dict | None] = {}
    for p in pipelines:
        f = folder / f"{p}_planning.yaml"
        params[p] = _load_yaml(f) if f.exists() else None  # None: moveit_configs_utils' default file
    if params.get("ompl") is not None and "planner_configs" not in params["ompl"]:
        warnings.append("ompl without planner_configs: ompl_defaults.yaml merged")

    sensors = None
    sf = folder / "sensors_3d.yaml"
    if sf.exists():
        data = _load_yaml(sf)
        if len(data["sensors"]) > 0 and data["sensors"][0]:
            sensors = data
    pilz = _load_yaml(folder / "pilz_cartesian_limits.yaml")  # pilz is a default pipeline: required
    return Loaded(
        pkg / urdf_rel if urdf_pkg == pkg else urdf_pkg / urdf_rel,
        rule,
        xacro_args,
        srdf_path,
        srule,
        kinematics,
        joint_limits,
        pilz,
        controllers_file,
        te,
        pipelines,
        default,
        params,
        sensors,
        warnings,
        _load_yaml(folder / "moveit_cpp.yaml") if (folder / "moveit_cpp.yaml").exists() else None,
    )


#: What occupancy_map_monitor's updaters read in ``setParams`` (moveit2 humble, jazzy and main), in
#: that order, with the parameter type rclcpp insists on (an integer where a double is read throws
#: InvalidParameterTypeException: the updater is not loaded).
SENSOR_READS: dict[str, tuple[tuple[str, type], ...]] = {
    "occupancy_map_monitor/PointCloudOctomapUpdater": (
        ("point_cloud_topic", str),
        ("max_range", float),
        ("padding_offset", float),
        ("padding_scale", float),
        ("point_subsample", int),
        ("max_update_rate", float),
        ("filtered_cloud_topic", str),
    ),
    "occupancy_map_monitor/DepthImageOctomapUpdater": (
        ("image_topic", str),
        ("queue_size", int),
        ("near_clipping_plane_distance", float),
        ("far_clipping_plane_distance", float),
        ("shadow_threshold", float),
        ("padding_scale", float),
        ("padding_offset", float),
        ("max_update_rate", float),
        ("skip_vertical_pixels", int),
        ("skip_horizontal_pixels", int),
        ("filtered_cloud_topic", str),
        ("ns", str),
    ),
}


@dataclass
class SensorRead:
    """What the updater makes of one ``sensors_3d.yaml`` sensor mapping."""

    loaded: bool
    read: list[str]
    never_read: list[str]  # written, but MoveIt never reads it
    type_errors: list[str]


def sensor_reads(body: dict) -> SensorRead:
    """Apply the updater's ``setParams`` to a sensor's mapping.

    PointCloudOctomapUpdater requires every key (one missing: not loaded; ``ns`` is optional).
    DepthImageOctomapUpdater reads its keys in ONE ``a && b && ...`` chain whose result it ignores:
    the first missing key ends the reading, every later key keeps the C++ default (still loaded).
    """
    keys = SENSOR_READS[body["sensor_plugin"]]
    depth = "Depth" in body["sensor_plugin"]
    read: list[str] = []
    errors: list[str] = []
    loaded = True
    for k, typ in keys:
        if k not in body:
            if depth:
                break
            loaded = False
            continue
        v = body[k]
        if isinstance(v, bool) or not isinstance(v, typ):
            errors.append(f"{k}: {type(v).__name__} {v!r}, read as {typ.__name__}")
            loaded = False
        read.append(k)
    if not depth and "ns" in body:
        read.append("ns")
    never = [k for k in body if k != "sensor_plugin" and k not in read]
    return SensorRead(loaded, read, never, errors)

