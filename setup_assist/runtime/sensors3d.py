"""``sensors_3d.yaml`` and move_group's octomap parameters, read as MoveIt reads them.

``moveit_configs_utils`` loads ``config/sensors_3d.yaml`` (or a launch file's
``.sensors_3d(file_path=...)``) and passes its top-level keys to ``move_group`` as parameters.
The occupancy map monitor then reads (``occupancy_map_monitor_middleware_handle.cpp``):

- ``sensors``: a list of sensor names; for each name a mapping with ``sensor_plugin``
  (an empty plugin or one starting with ``~`` is skipped);
- ``octomap_resolution`` (default 0.1 m when absent) and ``octomap_frame`` (no default: MoveIt
  logs an error and then builds the map in the cloud's own frame);

and ``PointCloudOctomapUpdater::setParams`` requires, under the sensor's name,
``point_cloud_topic``, ``max_range``, ``padding_offset``, ``padding_scale``, ``point_subsample``,
``max_update_rate``, ``filtered_cloud_topic`` (any missing one: the updater is not loaded);
``ns`` is optional. ``octomap_resolution``/``octomap_frame`` may also be set on the
``move_group`` node in a launch file (``{"octomap_frame": "world", "octomap_resolution": 0.05}``,
as the MoveIt perception tutorial does): dict literals with these keys in ``launch/*.py`` are read
with :mod:`ast`, never run.

:func:`sensor_findings` lists what would keep a sensor from loading (``validate``);
:func:`octomap_params` gives the numbers the offline map is built with and where each came from.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.readers import read_text_capped

POINT_CLOUD_PLUGIN = "occupancy_map_monitor/PointCloudOctomapUpdater"
DEPTH_IMAGE_PLUGIN = "occupancy_map_monitor/DepthImageOctomapUpdater"

#: Parameters each updater requires (``setParams``) and their kind: ``str``, ``num`` (>= 0),
#: ``pos`` (> 0), ``int`` (>= 1).
PLUGIN_PARAMS: dict[str, dict[str, str]] = {
    POINT_CLOUD_PLUGIN: {
        "point_cloud_topic": "str",
        "max_range": "pos",
        "padding_offset": "num",
        "padding_scale": "pos",
        "point_subsample": "int",
        "max_update_rate": "num",
        "filtered_cloud_topic": "str",
    },
    DEPTH_IMAGE_PLUGIN: {
        "image_topic": "str",
        "queue_size": "int",
        "near_clipping_plane_distance": "num",
        "far_clipping_plane_distance": "pos",
        "shadow_threshold": "num",
        "padding_scale": "pos",
        "padding_offset": "num",
        "max_update_rate": "num",
        "filtered_cloud_topic": "str",
    },
}
#: The order DepthImageOctomapUpdater::setParams reads its keys in: ONE ``a && b && ...`` chain whose
#: result it ignores, so the first missing key ends the reading and every later key keeps its C++
#: default (the updater still loads). MSA's file has no skip keys: its filtered_cloud_topic is never read.
DEPTH_READ_ORDER: tuple[tuple[str, str], ...] = (
    *list(PLUGIN_PARAMS[DEPTH_IMAGE_PLUGIN].items())[:-1],
    ("skip_vertical_pixels", "int"),
    ("skip_horizontal_pixels", "int"),
    ("filtered_cloud_topic", "str"),
    ("ns", "str"),
)
#: Optional keys under a sensor (besides ``sensor_plugin``).
OPTIONAL_PARAMS = {"ns", "skip_vertical_pixels", "skip_horizontal_pixels", "ignore_nan"}

#: What the offline map uses when the package says nothing: the Setup Assistant's sensors_3d.yaml
#: values for a point cloud sensor (``max_range`` 5.0, ``point_subsample`` 1,
#: ``padding_offset`` 0.1, ``padding_scale`` 1.0) and the occupancy map monitor's resolution 0.1.
DEFAULTS = {"max_range": 5.0, "point_subsample": 1, "padding_offset": 0.1, "padding_scale": 1.0, "octomap_resolution": 0.1}


@dataclass(frozen=True)
class Finding:
    """A problem in the sensor configuration: ``code``, ``message``, ``path``, ``line``, ``severity``."""

    code: str
    message: str
    path: str | None
    line: int | None
    severity: str = "error"


@dataclass(frozen=True)
class OctomapParams:
    """The numbers an occupancy map is built with.

    Attributes:
        max_range, point_subsample, padding_offset, padding_scale: The point cloud updater's.
        resolution: ``octomap_resolution`` [m].
        frame: ``octomap_frame`` ("" = the planning frame).
        sensor: Name of the sensor the updater parameters came from ("" if none).
        sources: ``{parameter: where it came from}`` (``config/sensors_3d.yaml:7``, ``default ...``).
        locations: ``{parameter: (file, line)}`` of the parameters a package file set.
    """

    max_range: float = DEFAULTS["max_range"]
    point_subsample: int = DEFAULTS["point_subsample"]
    padding_offset: float = DEFAULTS["padding_offset"]
    padding_scale: float = DEFAULTS["padding_scale"]
    resolution: float = DEFAULTS["octomap_resolution"]
    frame: str = ""
    sensor: str = ""
    sources: dict[str, str] = field(default_factory=dict)
    locations: dict[str, tuple[str, int | None]] = field(default_factory=dict)


def sensors_path(layout) -> Path:
    """The file moveit_configs_utils loads: a launch chain's ``sensors_3d(file_path=...)`` or ``config/sensors_3d.yaml``."""
    for call in getattr(layout, "launch_calls", ()):
        rel = call.files.get("sensors_3d")
        if rel and not rel[0].startswith("package://"):
            return Path(layout.root) / rel[0]
    return Path(layout.root) / "config" / "sensors_3d.yaml"


def _read(layout):
    from setup_assist.runtime.yamlsrc import read_yaml

    p = sensors_path(layout)
    if not p.is_file():
        return None, p
    return read_yaml(p), p


def _kind_ok(kind: str, v) -> str | None:
    """Why ``v`` is not a valid value of ``kind`` (None if it is)."""
    num = isinstance(v, (int, float)) and not isinstance(v, bool)
    if kind == "str":
        return None if isinstance(v, str) else f"must be a string, got {v!r}"
    if kind == "int":
        return None if isinstance(v, int) and not isinstance(v, bool) and v >= 1 else f"must be an integer >= 1, got {v!r}"
    if not num or v != v or v in (float("inf"), float("-inf")):
        return f"must be a finite number, got {v!r}"
    if isinstance(v, int):  # rclcpp reads a double and has no int -> double conversion
        return (f"must be a YAML float such as {v}.0, got the integer {v}: rclcpp refuses an integer where "
                "MoveIt reads a double (InvalidParameterTypeException)")
    if kind == "pos" and v <= 0:
        return f"must be > 0, got {v!r}"
    if kind == "num" and v < 0:
        return f"must be >= 0, got {v!r}"
    return None


def sensor_findings(layout) -> list[Finding]:
    """What in ``sensors_3d.yaml`` keeps MoveIt from loading a sensor (none without the file).

    Codes: ``sensors3d-schema`` (not the ``sensors: [names]`` + per-name mapping shape, e.g. the
    ROS 1 list of mappings), ``sensors3d-unknown-plugin``, ``sensors3d-missing-param``,
    ``sensors3d-invalid-param``, ``sensors3d-unknown-param`` (warning: MoveIt ignores it),
    ``sensors3d-octomap-param`` (``octomap_resolution``/``octomap_frame`` of the wrong type).
    """
    try:
        doc, p = _read(layout)
    except SetupAssistError as e:
        return [Finding("sensors3d-schema", e.message, e.path, e.line)]
    if doc is None:
        return []
    out: list[Finding] = []
    path = str(p)
    data = doc.data
    if data is None:
        return [Finding("sensors3d-schema", "the file is empty; MoveIt needs a 'sensors' list (use 'sensors: []' for none)", path, 1)]
    if not isinstance(data, dict) or "sensors" not in data:
        return [Finding("sensors3d-schema", "no top-level 'sensors' list; moveit_configs_utils raises KeyError", path, 1)]
    names = data["sensors"]
    if not isinstance(names, list):
        return [Finding("sensors3d-schema", "'sensors' must be a list of sensor names", path, doc.line("sensors"))]
    res = data.get("octomap_resolution")
    if res is not None and _kind_ok("pos", res):
        out.append(Finding("sensors3d-octomap-param", f"octomap_resolution {_kind_ok('pos', res)}", path, doc.line("octomap_resolution")))
    frame = data.get("octomap_frame")
    if frame is not None and not isinstance(frame, str):
        out.append(Finding("sensors3d-octomap-param", f"octomap_frame must be a frame name, got {frame!r}", path, doc.line("octomap_frame")))
    for i, name in enumerate(names):
        ln = doc.line("sensors", i)
        if isinstance(name, dict):
            out.append(Finding(
                "sensors3d-schema",
                "sensors entry is a mapping (the ROS 1 format); MoveIt 2 reads 'sensors' as a list of names, each "
                "with its own top-level mapping: sensors: [kinect] then kinect: {sensor_plugin: ..., ...}",
                path, ln))
            continue
        if name is None or name == "":
            continue  # moveit_configs_utils: an empty first entry means "no sensors"
        if not isinstance(name, str):
            out.append(Finding("sensors3d-schema", f"sensor name must be a string, got {name!r}", path, ln))
            continue
        body = data.get(name)
        if not isinstance(body, dict):
            out.append(Finding("sensors3d-schema", f"sensor '{name}' is listed but has no '{name}:' mapping with its parameters", path, ln))
            continue
        out += _sensor_body(doc, path, name, body)
    return out


def _sensor_body(doc, path: str, name: str, body: dict) -> list[Finding]:
    out = []
    plugin = body.get("sensor_plugin")
    pl = doc.line(name, "sensor_plugin") or doc.line(name)
    if not isinstance(plugin, str):
        return [Finding("sensors3d-missing-param", f"sensor '{name}' has no sensor_plugin; MoveIt ignores it", path, pl)]
    if plugin == "" or plugin.startswith("~"):
        return []  # skipped on purpose, as MoveIt does
    spec = PLUGIN_PARAMS.get(plugin)
    if spec is None:
        return [Finding(
            "sensors3d-unknown-plugin",
            f"sensor '{name}': unknown sensor_plugin '{plugin}'; MoveIt's updaters are {', '.join(PLUGIN_PARAMS)}",
            path, pl)]
    if plugin == DEPTH_IMAGE_PLUGIN:
        out += _depth_chain(doc, path, name, body)
    for key, kind in () if plugin == DEPTH_IMAGE_PLUGIN else spec.items():
        if key not in body:
            out.append(Finding(
                "sensors3d-missing-param",
                f"sensor '{name}' ({plugin.split('/')[-1]}) needs '{key}'; without it the updater is not loaded",
                path, doc.line(name)))
            continue
        why = _kind_ok(kind, body[key])
        if why:
            out.append(Finding("sensors3d-invalid-param", f"{name}.{key} {why}", path, doc.line(name, key)))
    for key in body:
        if key != "sensor_plugin" and key not in spec and key not in OPTIONAL_PARAMS:
            out.append(Finding(
                "sensors3d-unknown-param",
                f"{name}.{key} is not a parameter of {plugin.split('/')[-1]}; MoveIt ignores it",
                path, doc.line(name, key), "warning"))
    return out


def _depth_chain(doc, path: str, name: str, body: dict) -> list[Finding]:
    """The depth updater's reading (:data:`DEPTH_READ_ORDER`): types of the keys it reads, and a
    warning when a missing key leaves required or later keys unread."""
    out = []
    for i, (key, kind) in enumerate(DEPTH_READ_ORDER):
        if key not in body:
            later = [k for k, _ in DEPTH_READ_ORDER[i + 1:] if k in body]
            if later or key in PLUGIN_PARAMS[DEPTH_IMAGE_PLUGIN]:
                unread = f"; {', '.join(later)} {'is' if len(later) == 1 else 'are'} never read" if later else ""
                out.append(Finding(
                    "sensors3d-missing-param",
                    f"sensor '{name}' (DepthImageOctomapUpdater) has no '{key}': the updater reads its parameters in one "
                    f"chain that stops at the first missing one, so '{key}' and every parameter after it keep MoveIt's "
                    f"defaults{unread}. Add '{key}'",
                    path, doc.line(name), "warning"))
            break
        why = _kind_ok(kind, body[key])
        if why:
            out.append(Finding("sensors3d-invalid-param", f"{name}.{key} {why}", path, doc.line(name, key)))
            break  # the updater catches the exception: not loaded
    return out


def launch_octomap_params(layout) -> dict[str, tuple[object, str]]:
    """``{"octomap_frame"|"octomap_resolution": (value, "launch/x.launch.py:12")}`` from dict literals in launch files."""
    out: dict[str, tuple[object, str]] = {}
    ldir = Path(layout.root) / "launch"
    for f in sorted(ldir.glob("*.py")) if ldir.is_dir() else []:
        try:
            tree = ast.parse(read_text_capped(f, what="launch file", kind="text"))
        except (SetupAssistError, SyntaxError, ValueError, RecursionError, MemoryError):
            continue
        for node in ast.walk(tree):
            if not isinstance(node, ast.Dict):
                continue
            for k, v in zip(node.keys, node.values):
                if isinstance(k, ast.Constant) and k.value in ("octomap_frame", "octomap_resolution") and k.value not in out:
                    try:
                        val = ast.literal_eval(v)
                    except (ValueError, TypeError, SyntaxError, RecursionError):
                        continue
                    out[k.value] = (val, f"{f.relative_to(layout.root)}:{k.lineno}")
    return out


def octomap_params(layout) -> OctomapParams:
    """The updater and map parameters of the package's first point cloud sensor, with their sources.

    Precedence for ``octomap_resolution``/``octomap_frame``: ``sensors_3d.yaml``'s top level, then
    a launch file's ``move_group`` parameters, then the defaults (0.1 m; the planning frame).
    The updater parameters: the first sensor whose plugin is the point cloud updater; a
    parameter it lacks or has an invalid value for (a finding of ``validate``) falls back to
    :data:`DEFAULTS`.
    """
    try:
        doc, p = _read(layout)
    except SetupAssistError:
        doc, p = None, sensors_path(layout)
    rel = p.relative_to(layout.root) if doc is not None and Path(p).is_relative_to(layout.root) else p
    data = doc.data if doc is not None and isinstance(doc.data, dict) else {}
    vals: dict[str, object] = {}
    src: dict[str, str] = {}
    loc: dict[str, tuple[str, int | None]] = {}
    sensor = ""
    names = data.get("sensors") if isinstance(data.get("sensors"), list) else []
    for name in names:
        body = data.get(name) if isinstance(name, str) else None
        if isinstance(body, dict) and body.get("sensor_plugin") == POINT_CLOUD_PLUGIN:
            sensor = name
            spec = PLUGIN_PARAMS[POINT_CLOUD_PLUGIN]
            for key in ("max_range", "point_subsample", "padding_offset", "padding_scale"):
                if key in body and _kind_ok(spec[key], body[key]) is None:
                    vals[key] = body[key]
                    src[key] = f"{rel}:{doc.line(name, key)} ({name})"
                    loc[key] = (str(p), doc.line(name, key))
            break
    launch = launch_octomap_params(layout)
    for key, kind in (("octomap_resolution", "pos"), ("octomap_frame", "str")):
        v = data.get(key)
        if v is not None and _kind_ok(kind, v) is None:
            vals[key] = v
            src[key] = f"{rel}:{doc.line(key)}"
            loc[key] = (str(p), doc.line(key))
        elif key in launch and _kind_ok(kind, launch[key][0]) is None:
            vals[key], src[key] = launch[key][0], f"{launch[key][1]} (move_group parameter)"
    for key in ("max_range", "point_subsample", "padding_offset", "padding_scale"):
        src.setdefault(key, "default (the Setup Assistant's sensors_3d.yaml value)")
    src.setdefault("octomap_resolution", "default (MoveIt's occupancy map monitor: 0.1)")
    src.setdefault("octomap_frame", "default (the planning frame; MoveIt would use the cloud's frame)")
    return OctomapParams(
        max_range=float(vals.get("max_range", DEFAULTS["max_range"])),
        point_subsample=int(vals.get("point_subsample", DEFAULTS["point_subsample"])),
        padding_offset=float(vals.get("padding_offset", DEFAULTS["padding_offset"])),
        padding_scale=float(vals.get("padding_scale", DEFAULTS["padding_scale"])),
        resolution=float(vals.get("octomap_resolution", DEFAULTS["octomap_resolution"])),
        frame=str(vals.get("octomap_frame", "")),
        sensor=sensor,
        sources=src,
        locations=loc,
    )


__all__ = ["DEFAULTS", "Finding", "OctomapParams", "PLUGIN_PARAMS", "octomap_params", "sensor_findings", "sensors_path"]
