"""The fleet manifest of ``setup-assist batch``: robots, shared defaults and the stages to run.

Example (paths are relative to the manifest's directory)::

    stages: [generate, validate, audit, report]      # default: all four, in this order
    defaults:                                         # every robot, unless it says otherwise
      package_paths: [../descriptions]
      options: {samples: 20000, seed: 0}              # + falsify, default_hide_limit, ... as generate
      validate: {dynamic: false}
      audit: {samples: 5000, budget_s: 20}
    robots:
      - name: arm_long                                # directory under OUT (default: file stem)
        path: arm/urdf/arm.urdf.xacro
        xacro_args: {arm_length: "0.6"}
        spec: arm/arm_spec.yaml
        options: {samples: 50000}

Manifests are untrusted input: every problem is reported with the manifest's path and line,
robot names must be plain directory names (they are the only thing that decides where a
robot's outputs go under OUT), and nothing outside OUT is ever written.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from setup_assist.errors import SetupAssistError

STAGES = ("generate", "validate", "audit", "report")

#: ``options`` keys (the ACM sampling and generate) and their types.
OPTION_TYPES: dict[str, tuple[type, ...]] = {
    "samples": (int,),
    "seed": (int,),
    "geometry": (str,),
    "backend": (str,),
    "min_collision_fraction": (float, int),
    "falsify": (bool,),
    "falsify_restarts": (int,),
    "default_hide_limit": (float, int),
    "ros_distro": (str,),
    "timestamp": (int,),
}
VALIDATE_TYPES: dict[str, tuple[type, ...]] = {
    "dynamic": (bool,),
    "queries": (int,),
    "time": (float, int),
    "strict": (bool,),
    "geometry": (str,),
    "seed": (int,),
}
AUDIT_TYPES: dict[str, tuple[type, ...]] = {
    "samples": (int,),
    "seed": (int,),
    "budget_s": (float, int),
    "restarts": (int,),
    "margin": (float, int),
    "check_user": (bool,),
    "geometry": (str,),
}
REPORT_TYPES: dict[str, tuple[type, ...]] = {"pictures": (bool,), "examples": (int,)}
SECTIONS = {"options": OPTION_TYPES, "validate": VALIDATE_TYPES, "audit": AUDIT_TYPES, "report": REPORT_TYPES}
ROBOT_KEYS = {"name", "path", "xacro_args", "package_paths", "spec", *SECTIONS}
DEFAULT_KEYS = {"package_paths", "xacro_args", "spec", *SECTIONS}
TOP_KEYS = {"robots", "defaults", "stages"}
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}$")


class ManifestError(SetupAssistError):
    """The batch manifest is unreadable or wrong (exit 2)."""

    exit_code = 2


@dataclass(frozen=True)
class RobotEntry:
    """One robot of the fleet, defaults applied.

    Attributes:
        name: Directory name under OUT (unique).
        path: The URDF or xacro file (absolute, resolved against the manifest).
        line: Line of the entry in the manifest.
        xacro_args: ``name -> value``.
        package_paths: ``--package-path`` values (directories resolved against the manifest).
        spec: Spec file, or None.
        options: ACM / generate options.
        validate: Options of the validate stage.
        audit: Options of the audit stage.
        report: Options of the report stage.
    """

    name: str
    path: Path
    line: int
    xacro_args: dict[str, str] = field(default_factory=dict)
    package_paths: tuple[str, ...] = ()
    spec: Path | None = None
    options: dict[str, Any] = field(default_factory=dict)
    validate: dict[str, Any] = field(default_factory=dict)
    audit: dict[str, Any] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)

    def settings(self) -> dict[str, Any]:
        """Everything but the paths, as plain data (part of the incremental fingerprint)."""
        return {
            "xacro_args": dict(sorted(self.xacro_args.items())),
            "options": dict(sorted(self.options.items())),
            "validate": dict(sorted(self.validate.items())),
            "audit": dict(sorted(self.audit.items())),
            "report": dict(sorted(self.report.items())),
        }


@dataclass(frozen=True)
class Manifest:
    """A parsed manifest: its path, the stages (pipeline order) and the robots."""

    path: Path
    stages: tuple[str, ...]
    robots: tuple[RobotEntry, ...]


class _Loader(yaml.SafeLoader):
    pass


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> dict:
    out = _LineDict()
    out.line = node.start_mark.line + 1
    for k_node, v_node in node.value:
        key = loader.construct_object(k_node, deep=True)
        if not isinstance(key, str):
            raise ManifestError(f"keys must be strings, got {key!r}", line=k_node.start_mark.line + 1)
        if key in out:
            raise ManifestError(f"duplicate key '{key}'", line=k_node.start_mark.line + 1)
        out[key] = loader.construct_object(v_node, deep=True)
        out.lines[key] = v_node.start_mark.line + 1
    return out


class _LineDict(dict):
    """A mapping that knows its line and its values' lines."""

    def __init__(self) -> None:
        super().__init__()
        self.line = 0
        self.lines: dict[str, int] = {}


class _LineList(list):
    def __init__(self, items, lines: list[int], line: int) -> None:
        super().__init__(items)
        self.lines = lines
        self.line = line


def _construct_sequence(loader: _Loader, node: yaml.SequenceNode) -> list:
    items = [loader.construct_object(n, deep=True) for n in node.value]
    return _LineList(items, [n.start_mark.line + 1 for n in node.value], node.start_mark.line + 1)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def load_manifest(path: str | Path) -> Manifest:
    """Read and check a manifest.

    Raises:
        ManifestError: unreadable file, bad YAML, unknown key, wrong type, missing robot file,
            unsafe or duplicate robot name (with path and line).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise ManifestError(f"cannot read the manifest: {e.strerror or e}", path=p) from e
    except UnicodeDecodeError as e:
        raise ManifestError(f"the manifest is not UTF-8 text: {e}", path=p) from e
    try:
        doc = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except ManifestError as e:
        raise ManifestError(e.message, path=p, line=e.line) from e
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        raise ManifestError(f"not valid YAML: {getattr(e, 'problem', None) or e}", path=p, line=line) from e
    return _parse(p, doc)


def _err(p: Path, line: int | None, msg: str) -> ManifestError:
    return ManifestError(msg, path=p, line=line)


def _parse(p: Path, doc: Any) -> Manifest:
    if not isinstance(doc, dict):
        raise _err(p, 1, "the manifest must be a mapping with a 'robots' list (see docs/scale.md)")
    _unknown(p, doc, TOP_KEYS, "top-level")
    base = p.resolve().parent
    stages = doc.get("stages", list(STAGES))
    sline = doc.lines.get("stages", doc.line)
    if not isinstance(stages, list) or not stages or not all(isinstance(s, str) for s in stages):
        raise _err(p, sline, f"'stages' must be a non-empty list of: {', '.join(STAGES)}")
    bad = [s for s in stages if s not in STAGES]
    if bad:
        raise _err(p, sline, f"unknown stage(s) {', '.join(map(repr, bad))}; choose from {', '.join(STAGES)}")
    if len(set(stages)) != len(stages):
        raise _err(p, sline, "a stage is listed twice in 'stages'")
    stages_t = tuple(s for s in STAGES if s in stages)  # always pipeline order
    defaults = doc.get("defaults", None)
    if defaults is None:
        defaults = _LineDict()
    if not isinstance(defaults, dict):
        raise _err(p, doc.lines.get("defaults"), "'defaults' must be a mapping")
    _unknown(p, defaults, DEFAULT_KEYS, "defaults")
    robots = doc.get("robots")
    if not isinstance(robots, list) or not robots:
        raise _err(p, doc.lines.get("robots", doc.line), "'robots' must be a non-empty list of robot entries")
    out, names = [], {}
    for i, r in enumerate(robots):
        line = robots.lines[i]
        if isinstance(r, str):  # shorthand: just the path
            d = _LineDict()
            d["path"] = r
            d.line = line
            d.lines["path"] = line
            r = d
        if not isinstance(r, dict):
            raise _err(p, line, "a robot entry must be a mapping with at least 'path' (or just the path)")
        _unknown(p, r, ROBOT_KEYS, "robot entry")
        entry = _robot(p, base, r, defaults)
        if entry.name in names:
            raise _err(
                p, entry.line, f"robot name '{entry.name}' is used twice (also line {names[entry.name]}); give 'name:'"
            )
        names[entry.name] = entry.line
        out.append(entry)
    return Manifest(p, stages_t, tuple(out))


def _unknown(p: Path, d: dict, allowed: set[str], what: str) -> None:
    for k in d:
        if k not in allowed:
            raise _err(p, d.lines.get(k, d.line), f"unknown {what} key '{k}'; known keys: {', '.join(sorted(allowed))}")


def _robot(p: Path, base: Path, r: dict, defaults: dict) -> RobotEntry:
    line = r.line
    path = r.get("path")
    if not isinstance(path, str) or not path:
        raise _err(p, r.lines.get("path", line), "a robot entry needs 'path': the URDF or xacro file")
    rpath = (base / path).resolve()
    if not rpath.is_file():
        raise _err(p, r.lines.get("path", line), f"robot file not found: {path} (resolved to {rpath})")
    name = r.get("name", rpath.name.split(".")[0])
    if not isinstance(name, str) or not _NAME.match(name) or name in (".", ".."):
        raise _err(
            p,
            r.lines.get("name", line),
            f"robot name {name!r} must be a plain directory name (letters, digits, '_', '-', '.'; no '/', "
            "not starting with '.'): it names the robot's directory under OUT",
        )
    xargs = dict(_str_map(p, defaults, "xacro_args"))
    xargs.update(_str_map(p, r, "xacro_args"))
    pkgs = _paths(p, base, r, "package_paths") if "package_paths" in r else _paths(p, base, defaults, "package_paths")
    spec_v, spec_src = (r, r) if "spec" in r else (defaults, defaults)
    spec = spec_v.get("spec")
    spec_path = None
    if spec is not None:
        if not isinstance(spec, str):
            raise _err(p, spec_src.lines.get("spec"), "'spec' must be a file path")
        spec_path = (base / spec).resolve()
        if not spec_path.is_file():
            raise _err(p, spec_src.lines.get("spec"), f"spec file not found: {spec} (resolved to {spec_path})")
    sections = {}
    for sec, types in SECTIONS.items():
        merged = dict(_section(p, defaults, sec, types))
        merged.update(_section(p, r, sec, types))
        sections[sec] = merged
    return RobotEntry(name, rpath, line, xargs, pkgs, spec_path, **sections)


def _str_map(p: Path, d: dict, key: str) -> dict[str, str]:
    v = d.get(key)
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise _err(p, d.lines.get(key), f"'{key}' must be a mapping of name: value")
    out = {}
    for k, x in v.items():
        if isinstance(x, (dict, list)) or x is None:
            raise _err(p, v.lines.get(k), f"{key}.{k} must be a plain value (string or number)")
        out[str(k)] = str(x).lower() if isinstance(x, bool) else str(x)
    return out


def _paths(p: Path, base: Path, d: dict, key: str) -> tuple[str, ...]:
    v = d.get(key)
    if v is None:
        return ()
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise _err(p, d.lines.get(key), f"'{key}' must be a list of directories (or NAME=DIR)")
    out = []
    for x in v:
        if "=" in x:  # NAME=DIR
            n, _, dd = x.partition("=")
            out.append(f"{n}={(base / dd).resolve()}")
        else:
            out.append(str((base / x).resolve()))
    return tuple(out)


def _section(p: Path, d: dict, sec: str, types: dict[str, tuple[type, ...]]) -> dict[str, Any]:
    v = d.get(sec)
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise _err(p, d.lines.get(sec), f"'{sec}' must be a mapping")
    for k, x in v.items():
        if k not in types:
            raise _err(p, v.lines.get(k), f"unknown {sec} option '{k}'; known: {', '.join(sorted(types))}")
        want = types[k]
        ok = isinstance(x, want) and not (isinstance(x, bool) and bool not in want)
        if not ok:
            names = " or ".join(t.__name__ for t in want)
            raise _err(p, v.lines.get(k), f"{sec}.{k} must be {names}, got {x!r}")
        if isinstance(x, (int, float)) and not isinstance(x, bool) and x < 0:
            raise _err(p, v.lines.get(k), f"{sec}.{k} must be >= 0, got {x!r}")
    return dict(v)
