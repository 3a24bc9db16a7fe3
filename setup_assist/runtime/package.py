"""Find the files of a MoveIt config package the way ``moveit_configs_utils`` does.

:func:`discover_package` never raises for a missing or broken file: it records what it
found, which rule picked each file, and a :class:`~setup_assist.errors.Diagnostic` for
each problem (``validate`` reports them). :func:`require_files` turns the fatal ones into a
:class:`~setup_assist.errors.ConfigPackageError` for the planner runtime.

Discovery rules (``moveit_configs_builder.py``, reference §3):

* robot name: ``MoveItConfigsBuilder("<name>")`` in ``launch/*.launch.py``, else the SRDF's
  robot name, else the package name without ``_moveit_config``;
* URDF: ``config/<robot>.urdf.xacro``, else ``.setup_assistant`` ``urdf`` (``package`` +
  ``relative_path``, resolved through the package map), else ``config/<robot>.urdf``;
  ``xacro_args`` from ``.setup_assistant`` (split on spaces, then ``:=``) always apply;
* SRDF: ``.setup_assistant`` ``srdf.relative_path``, else ``config/<robot>.srdf``;
* ``config/kinematics.yaml``, ``config/joint_limits.yaml``, ``config/pilz_cartesian_limits.yaml``;
* controllers: the only ``config/*_controllers.yaml``, or with several ``moveit``, then
  ``moveit2``, then ``<robot>``; otherwise MoveIt raises;
* planning pipelines: ``config/*_planning.yaml`` (``ompl_planning.yaml`` for OMPL).
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import ConfigPackageError, Diagnostic, SetupAssistError, UsageError
from setup_assist.readers import read_text_lenient
from setup_assist.runtime.yamlsrc import YamlDoc, read_yaml

log = logging.getLogger(__name__)

_BUILDER_RE = re.compile(r"MoveItConfigsBuilder\(\s*(?:robot_name\s*=\s*)?[\"']([^\"']+)[\"']")
_PKG_NAME_RE = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
_CONTROLLERS_RE = re.compile(r"^(.*)_controllers\.yaml$")
_PLANNING_RE = re.compile(r"^(.*)_planning\.yaml$")


@dataclass(frozen=True)
class PackageOptions:
    """How to find what a package refers to outside itself.

    Attributes:
        package_paths: ``NAME=DIR`` or search-root ``DIR`` strings (``--package-path``).
        xacro_args: Extra/overriding xacro arguments (``--xacro-arg``), applied over the
            ``.setup_assistant`` ones.
        environ: Environment for ``ROS_PACKAGE_PATH``/``AMENT_PREFIX_PATH`` (None: ``os.environ``).
    """

    package_paths: tuple[str, ...] = ()
    xacro_args: Mapping[str, str] = field(default_factory=dict)
    environ: Mapping[str, str] | None = None


@dataclass(frozen=True)
class PackageLayout:
    """What discovery found in a config package.

    Attributes:
        root: The package directory.
        package_name: ``<name>`` of ``package.xml`` (the directory name without one).
        robot_name: Name MoveIt would be launched with; ``robot_name_source`` says from where.
        setup_assistant: Parsed ``.setup_assistant`` (None if absent or unparsable).
        urdf_path: The URDF/xacro MoveIt would load; ``urdf_rule`` names the rule that chose it.
        xacro_args: ``.setup_assistant`` xacro args merged with the options' ones.
        srdf_path: The SRDF MoveIt would load.
        yaml: ``{role: YamlDoc}`` for every file that parsed: ``kinematics``,
            ``joint_limits``, ``pilz_cartesian_limits``, ``controllers`` (the chosen
            ``*_controllers.yaml``), ``ros2_controllers``, ``ompl_planning``, ...
        paths: ``{role: Path}`` of those files (also of those that failed to parse).
        controllers_candidates: Every ``config/*_controllers.yaml`` name prefix found.
        planning_pipelines: Every ``config/*_planning.yaml`` name prefix found.
        diagnostics: Problems found while discovering (missing/unparsable files, ...).
    """

    root: Path
    package_name: str
    robot_name: str
    robot_name_source: str
    setup_assistant: YamlDoc | None
    urdf_path: Path | None
    urdf_rule: str
    xacro_args: dict[str, str]
    srdf_path: Path | None
    srdf_rule: str
    yaml: dict[str, YamlDoc]
    paths: dict[str, Path]
    controllers_candidates: tuple[str, ...]
    planning_pipelines: tuple[str, ...]
    package_paths: tuple[str, ...]
    diagnostics: tuple[Diagnostic, ...] = ()

    def has_error(self, *codes: str) -> bool:
        """Whether an error diagnostic with one of ``codes`` (any error if none given) exists."""
        return any(d.severity == "error" and (not codes or d.code in codes) for d in self.diagnostics)


def _package_name(root: Path) -> str:
    pxml = root / "package.xml"
    if pxml.is_file():
        m = _PKG_NAME_RE.search(read_text_lenient(pxml, "xml") or "")
        if m:
            return m.group(1)
    return root.name


def _sa_section(sa: YamlDoc | None, name: str) -> tuple[dict, tuple]:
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
            out.append(f"{_package_name(d)}={d}")
    if (root / "package.xml").is_file() and not any(x.endswith(f"={root}") for x in out):
        out.append(f"{_package_name(root)}={root}")
    return tuple(out)


def _robot_name(root: Path, sa_srdf: dict, package_name: str) -> tuple[str, str]:
    launch = root / "launch"
    if launch.is_dir():
        for f in sorted(launch.glob("*.launch.py")):
            m = _BUILDER_RE.search(read_text_lenient(f) or "")
            if m:
                return m.group(1), f"MoveItConfigsBuilder in {f.relative_to(root)}"
    rel = sa_srdf.get("relative_path")
    if isinstance(rel, str) and (root / rel).is_file():
        m = re.search(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']+)", read_text_lenient(root / rel, "xml") or "")
        if m:
            return m.group(1), f"robot name of {rel}"
    srdfs = sorted((root / "config").glob("*.srdf")) if (root / "config").is_dir() else []
    if len(srdfs) == 1:
        return srdfs[0].stem, f"the only SRDF, config/{srdfs[0].name}"
    name = package_name[: -len("_moveit_config")] if package_name.endswith("_moveit_config") else package_name
    return name, "package name"


def _find_package(name: str, options: PackageOptions, siblings: tuple[str, ...]) -> Path | None:
    from setup_assist.model import PackageMap

    try:
        pm = PackageMap.from_options((*siblings, *options.package_paths), environ=options.environ)
    except UsageError:
        raise
    return pm.find(name)


def discover_package(pkg_dir: str | Path, options: PackageOptions | None = None) -> PackageLayout:
    """Find every file MoveIt would load from ``pkg_dir``; record problems as diagnostics.

    Raises:
        ConfigPackageError: ``pkg_dir`` is not a directory.
        UsageError: a bad ``--package-path``.
    """
    options = options or PackageOptions()
    root = Path(pkg_dir)
    if not root.is_dir():
        raise ConfigPackageError("not a directory; expected a MoveIt config package", path=root)
    root = root.resolve()
    cfg = root / "config"
    diags: list[Diagnostic] = []
    yaml_docs: dict[str, YamlDoc] = {}
    paths: dict[str, Path] = {}

    def load(role: str, path: Path, *, required: bool, code_missing: str, why: str) -> None:
        paths[role] = path
        if not path.is_file():
            if required:
                diags.append(Diagnostic("error", code_missing, f"{path.relative_to(root)} is missing: {why}", str(path)))
            return
        try:
            yaml_docs[role] = read_yaml(path)
        except SetupAssistError as e:
            diags.append(Diagnostic("error", "yaml-parse", e.message, e.path, e.line))

    sa_path = root / ".setup_assistant"
    sa: YamlDoc | None = None
    paths["setup_assistant"] = sa_path
    if sa_path.is_file():
        try:
            sa = read_yaml(sa_path)
        except SetupAssistError as e:
            diags.append(Diagnostic("error", "yaml-parse", e.message, e.path, e.line))
    else:
        diags.append(
            Diagnostic(
                "warning",
                "setup-assistant-missing",
                ".setup_assistant is missing: MoveIt falls back to config/<robot>.urdf and config/<robot>.srdf "
                "(with a warning), and the Setup Assistant cannot re-open the package",
                str(sa_path),
            )
        )
    if sa is not None and not isinstance((sa.data or {}).get("moveit_setup_assistant_config") if isinstance(sa.data, dict) else None, dict):
        diags.append(
            Diagnostic(
                "error",
                "setup-assistant-schema",
                ".setup_assistant must hold a 'moveit_setup_assistant_config' mapping (with urdf and srdf entries)",
                str(sa_path),
                1,
            )
        )
    sa_urdf, urdf_keys = _sa_section(sa, "urdf")
    sa_srdf, srdf_keys = _sa_section(sa, "srdf")
    package_name = _package_name(root)
    robot, robot_src = _robot_name(root, sa_srdf, package_name)
    siblings = sibling_package_paths(root)

    # URDF, in moveit_configs_utils' order
    xacro_args = split_xacro_args(sa_urdf.get("xacro_args", "") or "")
    xacro_args.update(options.xacro_args)
    urdf_path: Path | None = None
    urdf_rule = ""
    modified = cfg / f"{robot}.urdf.xacro"
    if modified.is_file():
        urdf_path, urdf_rule = modified, f"config/{robot}.urdf.xacro"
    elif sa_urdf:
        pkg, rel = sa_urdf.get("package"), sa_urdf.get("relative_path")
        line = sa.line(*urdf_keys) if sa else None
        if not isinstance(pkg, str) or not isinstance(rel, str):
            diags.append(
                Diagnostic(
                    "error", "setup-assistant-schema", ".setup_assistant urdf needs string keys 'package' and 'relative_path'", str(sa_path), line
                )
            )
        else:
            d = _find_package(pkg, options, siblings)
            if d is None:
                diags.append(
                    Diagnostic(
                        "error",
                        "urdf-package-not-found",
                        f"the URDF's package '{pkg}' (from .setup_assistant) is not found; pass --package-path {pkg}=DIR "
                        "or --package-path ROOT_DIR, or set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH",
                        str(sa_path),
                        sa.line(*urdf_keys, "package") if sa else None,
                    )
                )
            elif not (d / rel).is_file():
                diags.append(
                    Diagnostic(
                        "error",
                        "urdf-missing",
                        f"the URDF {pkg}/{rel} (from .setup_assistant) does not exist in {d}",
                        str(sa_path),
                        sa.line(*urdf_keys, "relative_path") if sa else None,
                    )
                )
            else:
                urdf_path, urdf_rule = d / rel, f".setup_assistant urdf ({pkg}/{rel})"
    if urdf_path is None and (cfg / f"{robot}.urdf").is_file():
        urdf_path, urdf_rule = cfg / f"{robot}.urdf", f"fallback config/{robot}.urdf"
    if urdf_path is None and not any(d.code in ("urdf-package-not-found", "urdf-missing") for d in diags):
        diags.append(
            Diagnostic(
                "error",
                "urdf-missing",
                f"no robot description: none of config/{robot}.urdf.xacro, the .setup_assistant urdf entry, "
                f"config/{robot}.urdf exists (MoveIt would wait for the /robot_description topic)",
                str(root),
            )
        )

    # SRDF
    srdf_path: Path | None = None
    srdf_rule = ""
    rel = sa_srdf.get("relative_path")
    if isinstance(rel, str):
        if (root / rel).is_file():
            srdf_path, srdf_rule = root / rel, f".setup_assistant srdf ({rel})"
        else:
            diags.append(
                Diagnostic(
                    "error",
                    "srdf-missing",
                    f"the SRDF {rel} named in .setup_assistant does not exist; MoveIt raises",
                    str(sa_path),
                    sa.line(*srdf_keys, "relative_path") if sa else None,
                )
            )
    elif (cfg / f"{robot}.srdf").is_file():
        srdf_path, srdf_rule = cfg / f"{robot}.srdf", f"fallback config/{robot}.srdf"
    else:
        diags.append(
            Diagnostic(
                "error",
                "srdf-missing",
                f"no SRDF: .setup_assistant names none and config/{robot}.srdf does not exist; MoveIt raises",
                str(root),
            )
        )
    paths["srdf"] = srdf_path if srdf_path else cfg / f"{robot}.srdf"

    load("kinematics", cfg / "kinematics.yaml", required=True, code_missing="kinematics-missing",
         why="moveit_configs_utils raises (robot_description_kinematics)")
    load("joint_limits", cfg / "joint_limits.yaml", required=True, code_missing="joint-limits-missing",
         why="moveit_configs_utils raises (robot_description_planning)")
    load("pilz_cartesian_limits", cfg / "pilz_cartesian_limits.yaml", required=True, code_missing="pilz-limits-missing",
         why="the default pipelines include Pilz, so moveit_configs_utils raises")

    # controllers (*_controllers.yaml precedence)
    cands = tuple(sorted(m.group(1) for p in (cfg.glob("*_controllers.yaml") if cfg.is_dir() else []) if (m := _CONTROLLERS_RE.match(p.name))))
    chosen = None
    if len(cands) == 1:
        chosen = cands[0]
    elif cands:
        for name in ("moveit", "moveit2", robot):
            if name in cands:
                chosen = name
                break
        else:
            diags.append(
                Diagnostic(
                    "error",
                    "controllers-ambiguous",
                    "several *_controllers.yaml and none is moveit_, moveit2_ or "
                    f"{robot}_controllers.yaml; moveit_configs_utils raises RuntimeError. Found: "
                    + ", ".join(f"{c}_controllers.yaml" for c in cands),
                    str(cfg),
                )
            )
    if not cands:
        diags.append(
            Diagnostic(
                "warning",
                "controllers-missing",
                "no config/*_controllers.yaml: MoveIt starts without controllers and cannot execute trajectories",
                str(cfg),
            )
        )
    if chosen is not None:
        load("controllers", cfg / f"{chosen}_controllers.yaml", required=True, code_missing="controllers-missing", why="")
        if chosen == "ros2":
            diags.append(
                Diagnostic(
                    "error",
                    "controllers-wrong-file",
                    "the only *_controllers.yaml is ros2_controllers.yaml, so MoveIt loads the ros2_control file as its "
                    "controller configuration; add config/moveit_controllers.yaml",
                    str(cfg / "ros2_controllers.yaml"),
                )
            )
    if (cfg / "ros2_controllers.yaml").is_file():
        if chosen == "ros2":
            yaml_docs["ros2_controllers"] = yaml_docs.get("controllers")  # type: ignore[assignment]
            paths["ros2_controllers"] = cfg / "ros2_controllers.yaml"
        else:
            load("ros2_controllers", cfg / "ros2_controllers.yaml", required=False, code_missing="", why="")

    pipelines = tuple(sorted(m.group(1) for p in (cfg.glob("*_planning.yaml") if cfg.is_dir() else []) if (m := _PLANNING_RE.match(p.name))))
    for pl in pipelines:
        load(f"{pl}_planning", cfg / f"{pl}_planning.yaml", required=False, code_missing="", why="")
    if "ompl" not in pipelines:
        diags.append(
            Diagnostic(
                "warning",
                "ompl-planning-missing",
                "config/ompl_planning.yaml is missing: moveit_configs_utils uses its defaults (every group plans with "
                "RRTConnect; no group default_planner_config, no projection evaluator)",
                str(cfg / "ompl_planning.yaml"),
            )
        )
    log.debug("package %s: robot %s (%s), urdf %s (%s), srdf %s", root, robot, robot_src, urdf_path, urdf_rule, srdf_path)
    return PackageLayout(
        root=root,
        package_name=package_name,
        robot_name=robot,
        robot_name_source=robot_src,
        setup_assistant=sa,
        urdf_path=urdf_path,
        urdf_rule=urdf_rule,
        xacro_args=xacro_args,
        srdf_path=srdf_path,
        srdf_rule=srdf_rule,
        yaml={k: v for k, v in yaml_docs.items() if v is not None},
        paths=paths,
        controllers_candidates=cands,
        planning_pipelines=pipelines,
        package_paths=(*siblings, *options.package_paths),
        diagnostics=tuple(diags),
    )


#: Files without which the planner runtime cannot work.
_FATAL_FOR_RUNTIME = ("urdf-missing", "urdf-package-not-found", "srdf-missing", "setup-assistant-schema")


def require_files(layout: PackageLayout, *, roles: tuple[str, ...] = ("kinematics", "joint_limits")) -> None:
    """Raise :class:`ConfigPackageError` for the first fatal discovery problem.

    Args:
        layout: From :func:`discover_package`.
        roles: YAML files that must be present and parse.
    """
    for d in layout.diagnostics:
        if d.severity == "error" and (d.code in _FATAL_FOR_RUNTIME or d.code == "yaml-parse" and _role_of(layout, d.path) in roles):
            raise ConfigPackageError(d.message, path=d.path, line=d.line)
    for r in roles:
        if r not in layout.yaml:
            p = layout.paths.get(r)
            raise ConfigPackageError(f"{r}.yaml is missing; MoveIt cannot load this package without it", path=p)


def _role_of(layout: PackageLayout, path: str | None) -> str | None:
    for role, p in layout.paths.items():
        if path is not None and str(p) == str(path):
            return role
    return None
