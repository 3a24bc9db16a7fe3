"""The steps of :func:`setup_assist.runtime.package.discover_package`, one per file role.

A :class:`Scan` carries what every step reads and writes (the package root, the launch chains,
the diagnostics, the YAML documents, the paths and what decided each). Each ``find_*`` step
applies moveit_configs_utils' order for its file, after the command-line override and a launch
file's ``file_path``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from setup_assist.errors import Diagnostic, SetupAssistError, UsageError
from setup_assist.readers import read_text_lenient
from setup_assist.runtime.launchfiles import PACKAGE_PREFIX, BuilderCall, read_launch_dir
from setup_assist.runtime.yamlsrc import YamlDoc, read_yaml

_PKG_NAME_RE = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
CONTROLLERS_RE = re.compile(r"^(.*)_controllers\.yaml$")
PLANNING_RE = re.compile(r"^(.*)_planning\.yaml$")


# ---------------------------------------------------------------------------------------------
# small helpers


def package_name_of(root: Path) -> str:
    """``<name>`` of ``root/package.xml`` (the directory name without one)."""
    pxml = root / "package.xml"
    if pxml.is_file():
        m = _PKG_NAME_RE.search(read_text_lenient(pxml, "xml") or "")
        if m:
            return m.group(1)
    return root.name


def sa_section(sa: YamlDoc | None, name: str) -> tuple[dict, tuple]:
    """The ``urdf``/``srdf`` section of ``.setup_assistant`` (either case) and its key path."""
    if sa is None or not isinstance(sa.data, dict):
        return {}, ()
    top = sa.data.get("moveit_setup_assistant_config")
    if not isinstance(top, dict):
        return {}, ()
    for key in (name, name.upper()):
        sec = top.get(key)
        if isinstance(sec, dict):
            return sec, ("moveit_setup_assistant_config", key)
    return {}, ()


def split_xacro_args(text: str) -> dict[str, str]:
    """``"a:=1 b:=2"`` → ``{"a": "1", "b": "2"}`` (moveit_configs_utils' rule; bad items skipped)."""
    out: dict[str, str] = {}
    for item in str(text).split():
        if ":=" in item:
            k, _, v = item.partition(":=")
            if k:
                out[k] = v
    return out


def sibling_package_paths(root: Path) -> tuple[str, ...]:
    """``NAME=DIR`` for the package itself and every sibling directory holding a package.xml."""
    out = []
    parent = root.parent
    try:
        children = sorted(p for p in parent.iterdir() if p.is_dir())
    except OSError:
        children = []
    for d in children:
        if (d / "package.xml").is_file():
            out.append(f"{package_name_of(d)}={d}")
    if (root / "package.xml").is_file() and not any(x.endswith(f"={root}") for x in out):
        out.append(f"{package_name_of(root)}={root}")
    return tuple(out)


def rel(root: Path, p: Path) -> str:
    """``p`` relative to ``root`` for messages (``p`` itself when outside)."""
    try:
        return str(Path(p).resolve().relative_to(root))
    except (ValueError, OSError):
        return str(p)


def override(value: str | Path | None, flag: str) -> Path | None:
    """The resolved file of a ``--urdf``/``--srdf``/``--controllers`` override (UsageError if missing)."""
    if value is None:
        return None
    p = Path(value)
    if not p.is_file():
        raise UsageError(f"{flag} {value}: no such file")
    return p.resolve()


def inside(root: Path, relpath: str) -> Path | None:
    """``root/relpath`` if it stays inside ``root`` (launch files are untrusted: no ``../`` escapes)."""
    p = (root / relpath).resolve()
    try:
        p.relative_to(root)
    except ValueError:
        return None
    return p


def pick_chains(root: Path, package_name: str, diags: list[Diagnostic]) -> list[BuilderCall]:
    """The builder chains of ``launch/*.py`` that configure this package (preferred files first)."""
    calls, bad = read_launch_dir(root)
    for f, why in bad:
        diags.append(Diagnostic("info", "launch-unreadable", f"{rel(root, f)} was not read for MoveItConfigsBuilder calls: {why}", str(f)))
    mine = []
    for c in calls:
        pkg = c.effective_package
        if pkg is not None and pkg != package_name and c.package_name is not None:
            diags.append(
                Diagnostic(
                    "info",
                    "launch-other-package",
                    f"MoveItConfigsBuilder(package_name='{pkg}') configures another package; its paths are not used for this one",
                    str(c.file),
                    c.line,
                )
            )
            continue
        mine.append(c)
        for u in c.unresolved:
            diags.append(
                Diagnostic(
                    "info",
                    "launch-unresolved",
                    f"{u} is not a literal (known only when the launch runs); read as if absent "
                    "(a xacro mapping falls back to its xacro:arg default)",
                    str(c.file),
                    c.line,
                )
            )
    return mine


# ---------------------------------------------------------------------------------------------
# the scan


@dataclass
class Scan:
    """State shared by the discovery steps of one package."""

    root: Path
    options: Any  # PackageOptions
    package_name: str
    chains: list[BuilderCall]
    siblings: tuple[str, ...]
    diags: list[Diagnostic] = field(default_factory=list)
    yaml_docs: dict[str, YamlDoc] = field(default_factory=dict)
    paths: dict[str, Path] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    sa: YamlDoc | None = None

    @property
    def cfg(self) -> Path:
        return self.root / "config"

    @property
    def sa_path(self) -> Path:
        return self.root / ".setup_assistant"

    def add(self, severity: str, code: str, message: str, path=None, line: int | None = None) -> None:
        self.diags.append(Diagnostic(severity, code, message, str(path) if path is not None else None, line))

    def load(self, role: str, path: Path, *, required: bool, code_missing: str = "", why: str = "") -> None:
        """Read the YAML file of ``role`` (a missing required one, or a parse error, is diagnosed)."""
        self.paths[role] = path
        if not path.is_file():
            if required:
                self.add("error", code_missing, f"{rel(self.root, path)} is missing: {why}", path)
            return
        try:
            self.yaml_docs[role] = read_yaml(path)
        except SetupAssistError as e:
            self.add("error", "yaml-parse", e.message, e.path, e.line)

    def named_by_launch(self, role: str) -> tuple[BuilderCall, str, int] | None:
        """``(chain, file_path, line)`` of the first chain that passes a file for ``role``."""
        for c in self.chains:
            if role in c.files:
                relpath, line = c.files[role]
                return c, relpath, line
        return None

    def launch_path(self, role: str, code_missing: str) -> Path | None:
        """The file a launch chain names for ``role`` (None: not named, or missing/outside: diagnosed)."""
        hit = self.named_by_launch(role)
        if hit is None:
            return None
        c, relpath, line = hit
        if relpath.startswith(PACKAGE_PREFIX):  # get_package_share_directory("pkg") + ...
            name, _, sub = relpath[len(PACKAGE_PREFIX) :].partition("/")
            base = self.root if name == self.package_name else _find_package(name, self)
            base = base.resolve() if base is not None else None
            if base is None:
                self.add(
                    "error",
                    "urdf-package-not-found" if role == "urdf" else code_missing,
                    f"package '{name}' (get_package_share_directory in {rel(self.root, c.file)}) is not found; "
                    f"pass --package-path {name}=DIR or --package-path ROOT_DIR",
                    c.file,
                    line,
                )
                return None
            p = inside(base, sub) if sub else None
            relpath = f"{name}/{sub}"
        else:
            p = inside(self.root, relpath)
        if p is None:
            self.add("error", code_missing, f"{relpath} (from {rel(self.root, c.file)}) is outside the package; not read", c.file, line)
            return None
        if not p.is_file():
            self.add(
                "error",
                code_missing,
                f"{relpath}, which {rel(self.root, c.file)} passes as file_path, does not exist; MoveIt raises when it launches",
                c.file,
                line,
            )
            return None
        self.sources[role] = f"{rel(self.root, c.file)}:{line}"
        return p


# ---------------------------------------------------------------------------------------------
# the steps


def read_setup_assistant(scan: Scan) -> None:
    """Parse ``.setup_assistant`` into ``scan.sa``; its absence and bad schema are diagnosed."""
    scan.paths["setup_assistant"] = scan.sa_path
    if scan.sa_path.is_file():
        try:
            scan.sa = read_yaml(scan.sa_path)
        except SetupAssistError as e:
            scan.add("error", "yaml-parse", e.message, e.path, e.line)
    elif scan.named_by_launch("urdf") is None or scan.named_by_launch("srdf") is None:
        scan.add(
            "warning",
            "setup-assistant-missing",
            ".setup_assistant is missing: MoveIt falls back to config/<robot>.urdf and config/<robot>.srdf "
            "(with a warning), and the Setup Assistant cannot re-open the package",
            scan.sa_path,
        )
    else:
        scan.add(
            "info",
            "setup-assistant-missing",
            ".setup_assistant is missing: MoveIt reads the URDF and SRDF the launch files name, but the Setup "
            "Assistant cannot re-open the package",
            scan.sa_path,
        )
    sa = scan.sa
    if sa is not None and not isinstance((sa.data or {}).get("moveit_setup_assistant_config") if isinstance(sa.data, dict) else None, dict):
        scan.add(
            "error",
            "setup-assistant-schema",
            ".setup_assistant must hold a 'moveit_setup_assistant_config' mapping (with urdf and srdf entries)",
            scan.sa_path,
            1,
        )
    if sa is not None:
        for keys, line in sa.duplicates:
            scan.add(
                "warning",
                "yaml-duplicate-key",
                f"key '{'.'.join(str(k) for k in keys)}' appears twice; YAML loaders silently keep the last value",
                sa.path,
                line,
            )


def robot_name(scan: Scan) -> tuple[str, str]:
    """The robot name MoveIt is launched with, and where it came from."""
    root = scan.root
    chain = scan.chains[0] if scan.chains else None
    if chain is not None and chain.robot_name:
        return chain.robot_name, f"MoveItConfigsBuilder in {rel(root, chain.file)}:{chain.line}"
    sa_srdf, _ = sa_section(scan.sa, "srdf")
    r = sa_srdf.get("relative_path")
    if isinstance(r, str) and (root / r).is_file():
        m = re.search(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']+)", read_text_lenient(root / r, "xml") or "")
        if m:
            return m.group(1), f"robot name of {r}"
    srdfs = sorted(scan.cfg.glob("*.srdf")) if scan.cfg.is_dir() else []
    if len(srdfs) == 1:
        return srdfs[0].stem, f"the only SRDF, config/{srdfs[0].name}"
    name = scan.package_name
    return (name[: -len("_moveit_config")] if name.endswith("_moveit_config") else name), "package name"


def _find_package(name: str, scan: Scan) -> Path | None:
    from setup_assist.model import PackageMap

    pm = PackageMap.from_options((*scan.siblings, *scan.options.package_paths), environ=scan.options.environ)
    return pm.find(name)


def xacro_mappings(scan: Scan) -> tuple[dict[str, str], dict[str, str]]:
    """xacro mappings of the URDF and of the SRDF.

    A launch file's ``robot_description(mappings=...)`` replaces the ``.setup_assistant``
    ``xacro_args`` (``mappings or xacro_args``); ``--xacro-arg`` goes on top of both.
    """
    sa_urdf, _ = sa_section(scan.sa, "urdf")
    urdf_args = split_xacro_args(sa_urdf.get("xacro_args", "") or "")
    launch_maps = next((c.mappings["urdf"] for c in scan.chains if "urdf" in c.mappings), None)
    given = any(u.startswith("robot_description.mappings") for c in scan.chains for u in c.unresolved)
    if launch_maps is not None and (launch_maps or given):
        urdf_args = dict(launch_maps)
    urdf_args.update(scan.options.xacro_args)
    srdf_args = dict(next((c.mappings["srdf"] for c in scan.chains if "srdf" in c.mappings), {}))
    srdf_args.update(scan.options.xacro_args)
    return urdf_args, srdf_args


def find_urdf(scan: Scan, robot: str) -> tuple[Path | None, str]:
    """The URDF: ``--urdf``, a launch ``file_path``, ``config/<robot>.urdf.xacro``, ``.setup_assistant``, ``config/<robot>.urdf``."""
    over = override(scan.options.urdf, "--urdf")
    if over is not None:
        scan.sources["urdf"] = "--urdf"
        return over, "--urdf"
    lp = scan.launch_path("urdf", "urdf-missing")
    if lp is not None:
        return lp, f"file_path in {scan.sources['urdf']}"
    if scan.named_by_launch("urdf") is not None:
        return None, ""  # named by the launch file but missing: diagnosed
    path, rule = None, ""
    modified = scan.cfg / f"{robot}.urdf.xacro"
    sa, sa_urdf, keys = scan.sa, *sa_section(scan.sa, "urdf")
    if modified.is_file():
        path, rule = modified, f"config/{robot}.urdf.xacro"
    elif sa_urdf:
        pkg, relpath = sa_urdf.get("package"), sa_urdf.get("relative_path")
        if not isinstance(pkg, str) or not isinstance(relpath, str):
            scan.add("error", "setup-assistant-schema", ".setup_assistant urdf needs string keys 'package' and 'relative_path'", scan.sa_path, sa.line(*keys) if sa else None)
        else:
            d = _find_package(pkg, scan)
            if d is None:
                scan.add(
                    "error",
                    "urdf-package-not-found",
                    f"the URDF's package '{pkg}' (from .setup_assistant) is not found; pass --package-path {pkg}=DIR "
                    "or --package-path ROOT_DIR, or set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH (or give the file with --urdf)",
                    scan.sa_path,
                    sa.line(*keys, "package") if sa else None,
                )
            elif not (d / relpath).is_file():
                scan.add(
                    "error",
                    "urdf-missing",
                    f"the URDF {pkg}/{relpath} (from .setup_assistant) does not exist in {d}",
                    scan.sa_path,
                    sa.line(*keys, "relative_path") if sa else None,
                )
            else:
                path, rule = d / relpath, f".setup_assistant urdf ({pkg}/{relpath})"
    if path is None and (scan.cfg / f"{robot}.urdf").is_file():
        path, rule = scan.cfg / f"{robot}.urdf", f"fallback config/{robot}.urdf"
    if path is None and not any(d.code in ("urdf-package-not-found", "urdf-missing") for d in scan.diags):
        scan.add(
            "error",
            "urdf-missing",
            f"no robot description: none of config/{robot}.urdf.xacro, the .setup_assistant urdf entry, "
            f"config/{robot}.urdf exists (MoveIt would wait for the /robot_description topic); give it with --urdf",
            scan.root,
        )
    if path is not None:
        scan.sources.setdefault("urdf", rule)
    return path, rule


def find_srdf(scan: Scan, robot: str) -> tuple[Path | None, str]:
    """The SRDF: ``--srdf``, a launch ``file_path``, ``.setup_assistant`` ``srdf``, ``config/<robot>.srdf``."""
    path, rule = None, ""
    over = override(scan.options.srdf, "--srdf")
    sa, sa_srdf, keys = scan.sa, *sa_section(scan.sa, "srdf")
    relpath = sa_srdf.get("relative_path")
    if over is not None:
        path, rule = over, "--srdf"
    elif (lp := scan.launch_path("srdf", "srdf-missing")) is not None:
        path, rule = lp, f"file_path in {scan.sources['srdf']}"
    elif scan.named_by_launch("srdf") is not None:
        pass  # named by the launch file but missing: diagnosed
    elif isinstance(relpath, str):
        if (scan.root / relpath).is_file():
            path, rule = scan.root / relpath, f".setup_assistant srdf ({relpath})"
        else:
            scan.add(
                "error",
                "srdf-missing",
                f"the SRDF {relpath} named in .setup_assistant does not exist; MoveIt raises",
                scan.sa_path,
                sa.line(*keys, "relative_path") if sa else None,
            )
    elif (scan.cfg / f"{robot}.srdf").is_file():
        path, rule = scan.cfg / f"{robot}.srdf", f"fallback config/{robot}.srdf"
    else:
        scan.add(
            "error",
            "srdf-missing",
            f"no SRDF: .setup_assistant names none and config/{robot}.srdf does not exist; MoveIt raises (give it with --srdf)",
            scan.root,
        )
    scan.paths["srdf"] = path if path else scan.cfg / f"{robot}.srdf"
    if path is not None:
        scan.sources.setdefault("srdf", rule)
    return path, rule


_REQUIRED_YAML = (
    ("kinematics", "kinematics.yaml", "kinematics-missing", "moveit_configs_utils raises (robot_description_kinematics)"),
    ("joint_limits", "joint_limits.yaml", "joint-limits-missing", "moveit_configs_utils raises (robot_description_planning)"),
    ("pilz_cartesian_limits", "pilz_cartesian_limits.yaml", "pilz-limits-missing", "the default pipelines include Pilz, so moveit_configs_utils raises"),
)


def load_required_yaml(scan: Scan) -> None:
    """kinematics, joint limits, Pilz limits: a launch ``file_path``, else ``config/<name>.yaml``."""
    for role, name, code, why in _REQUIRED_YAML:
        lp = scan.launch_path(role, code)
        if lp is not None:
            scan.load(role, lp, required=True, code_missing=code, why=why)
        elif scan.named_by_launch(role) is None:
            scan.load(role, scan.cfg / name, required=True, code_missing=code, why=why)
            scan.sources[role] = f"default config/{name}"


def find_controllers(scan: Scan, robot: str) -> tuple[str, ...]:
    """MoveIt's controllers file (``--controllers``, ``trajectory_execution(file_path=...)``, precedence); the ``*_controllers.yaml`` prefixes."""
    cfg = scan.cfg
    cands = tuple(sorted(m.group(1) for p in (cfg.glob("*_controllers.yaml") if cfg.is_dir() else []) if (m := CONTROLLERS_RE.match(p.name))))
    chosen = None
    over = override(scan.options.controllers, "--controllers")
    given = over or scan.launch_path("controllers", "controllers-missing")
    if given is not None:
        scan.load("controllers", given, required=True, code_missing="controllers-missing")
        if over is not None:
            scan.sources["controllers"] = "--controllers"
        m = CONTROLLERS_RE.match(given.name)
        chosen = m.group(1) if m and given.parent == cfg else ""  # "": a file outside the precedence rule
    elif scan.named_by_launch("controllers") is not None:
        pass  # named by the launch file but missing: diagnosed
    elif len(cands) == 1:
        chosen = cands[0]
    elif cands:
        chosen = next((n for n in ("moveit", "moveit2", robot) if n in cands), None)
        if chosen is None:
            scan.add(
                "error",
                "controllers-ambiguous",
                "several *_controllers.yaml and none is moveit_, moveit2_ or "
                f"{robot}_controllers.yaml; moveit_configs_utils raises RuntimeError. Found: "
                + ", ".join(f"{c}_controllers.yaml" for c in cands)
                + " (pick one with --controllers, or pass file_path to trajectory_execution in the launch file)",
                cfg,
            )
    if not cands and "controllers" not in scan.paths and scan.named_by_launch("controllers") is None:
        scan.add(
            "warning",
            "controllers-missing",
            "no config/*_controllers.yaml: MoveIt starts without controllers and cannot execute trajectories",
            cfg,
        )
    if chosen and "controllers" not in scan.paths:
        scan.load("controllers", cfg / f"{chosen}_controllers.yaml", required=True, code_missing="controllers-missing")
        scan.sources["controllers"] = f"*_controllers.yaml precedence (config/{chosen}_controllers.yaml)"
    if chosen == "ros2":
        scan.add(
            "error",
            "controllers-wrong-file",
            "MoveIt loads ros2_controllers.yaml (the ros2_control file) as its controller configuration; "
            "add config/moveit_controllers.yaml",
            cfg / "ros2_controllers.yaml",
        )
    if (cfg / "ros2_controllers.yaml").is_file():
        if chosen == "ros2":
            scan.yaml_docs["ros2_controllers"] = scan.yaml_docs.get("controllers")  # type: ignore[assignment]
            scan.paths["ros2_controllers"] = cfg / "ros2_controllers.yaml"
        else:
            scan.load("ros2_controllers", cfg / "ros2_controllers.yaml", required=False)
        scan.sources["ros2_controllers"] = "config/ros2_controllers.yaml (the ros2_control demo launch reads it)"
    return cands


def find_pipelines(scan: Scan) -> tuple[str, ...]:
    """Every ``config/<pipeline>_planning.yaml``; a missing OMPL one is diagnosed."""
    cfg = scan.cfg
    pipelines = tuple(sorted(m.group(1) for p in (cfg.glob("*_planning.yaml") if cfg.is_dir() else []) if (m := PLANNING_RE.match(p.name))))
    for pl in pipelines:
        scan.load(f"{pl}_planning", cfg / f"{pl}_planning.yaml", required=False)
        scan.sources[f"{pl}_planning"] = f"config/{pl}_planning.yaml"
    if "ompl" not in pipelines:
        scan.add(
            "warning",
            "ompl-planning-missing",
            "config/ompl_planning.yaml is missing: moveit_configs_utils uses its defaults (every group plans with "
            "RRTConnect; no group default_planner_config, no projection evaluator)",
            cfg / "ompl_planning.yaml",
        )
    return pipelines


__all__ = [
    "Scan",
    "find_controllers",
    "find_pipelines",
    "find_srdf",
    "find_urdf",
    "load_required_yaml",
    "package_name_of",
    "pick_chains",
    "read_setup_assistant",
    "robot_name",
    "sibling_package_paths",
    "split_xacro_args",
    "xacro_mappings",
]
