"""Find the files of a MoveIt config package the way ``moveit_configs_utils`` does.

:func:`discover_package` never raises for a missing or broken file: it records what it
found, which rule picked each file, and a :class:`~setup_assist.errors.Diagnostic` for
each problem (``validate`` reports them). :func:`require_files` turns the fatal ones into a
:class:`~setup_assist.errors.ConfigPackageError` for the planner runtime.

Discovery rules (``moveit_configs_builder.py``, reference §3). Before each default: the
``--urdf``/``--srdf``/``--controllers`` override, then the ``file_path`` a
``MoveItConfigsBuilder(...)`` chain in ``launch/*.py`` passes (:mod:`.launchfiles`, read with
``ast``, never run); :attr:`PackageLayout.sources` records which decided.

* robot name: ``MoveItConfigsBuilder("<name>")`` in ``launch/*.launch.py``, else the SRDF's
  robot name, else the package name without ``_moveit_config``;
* URDF: ``config/<robot>.urdf.xacro``, else ``.setup_assistant`` ``urdf`` (``package`` +
  ``relative_path``, resolved through the package map), else ``config/<robot>.urdf``;
  a launch file's ``mappings=`` replace, else ``xacro_args`` from ``.setup_assistant`` (split on
  spaces, then ``:=``) apply;
* SRDF: ``.setup_assistant`` ``srdf.relative_path``, else ``config/<robot>.srdf``; read through
  xacro (:mod:`.srdf_source`);
* ``config/kinematics.yaml``, ``config/joint_limits.yaml``, ``config/pilz_cartesian_limits.yaml``;
* controllers: the only ``config/*_controllers.yaml``, or with several ``moveit``, then
  ``moveit2``, then ``<robot>``; otherwise MoveIt raises;
* planning pipelines: ``config/*_planning.yaml`` (``ompl_planning.yaml`` for OMPL).

The start state of joints a request does not set is in :mod:`.start_state`.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import ConfigPackageError, Diagnostic, SetupAssistError, UsageError
from setup_assist.runtime.launchfiles import BuilderCall, read_launch_dir
from setup_assist.runtime.yamlsrc import YamlDoc, read_yaml

log = logging.getLogger(__name__)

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
        urdf, srdf, controllers: Files to use instead of what discovery finds (``--urdf``,
            ``--srdf``, ``--controllers``), for packages whose files come from elsewhere.
    """

    package_paths: tuple[str, ...] = ()
    xacro_args: Mapping[str, str] = field(default_factory=dict)
    environ: Mapping[str, str] | None = None
    urdf: str | Path | None = None
    srdf: str | Path | None = None
    controllers: str | Path | None = None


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
        srdf_xacro_args: xacro mappings for the SRDF (a launch file's ``mappings=``).
        sources: ``{role: what decided the file}``, e.g. ``launch/demo.launch.py:14`` or
            ``.setup_assistant``; shown by ``validate`` next to each file.
        launch_calls: The ``MoveItConfigsBuilder`` chains read from ``launch/*.py``.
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
    srdf_xacro_args: dict[str, str] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    launch_calls: tuple[BuilderCall, ...] = ()

    def has_error(self, *codes: str) -> bool:
        """Whether an error diagnostic with one of ``codes`` (any error if none given) exists."""
        return any(d.severity == "error" and (not codes or d.code in codes) for d in self.diagnostics)


def _package_name(root: Path) -> str:
    pxml = root / "package.xml"
    if pxml.is_file():
        m = _PKG_NAME_RE.search(pxml.read_text(encoding="utf-8", errors="replace"))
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


def _robot_name(root: Path, sa_srdf: dict, package_name: str, chain: BuilderCall | None) -> tuple[str, str]:
    if chain is not None and chain.robot_name:
        return chain.robot_name, f"MoveItConfigsBuilder in {_rel(root, chain.file)}:{chain.line}"
    rel = sa_srdf.get("relative_path")
    if isinstance(rel, str) and (root / rel).is_file():
        m = re.search(r"<robot\b[^>]*\bname\s*=\s*[\"']([^\"']+)", (root / rel).read_text(encoding="utf-8", errors="replace"))
        if m:
            return m.group(1), f"robot name of {rel}"
    srdfs = sorted((root / "config").glob("*.srdf")) if (root / "config").is_dir() else []
    if len(srdfs) == 1:
        return srdfs[0].stem, f"the only SRDF, config/{srdfs[0].name}"
    name = package_name[: -len("_moveit_config")] if package_name.endswith("_moveit_config") else package_name
    return name, "package name"


def _rel(root: Path, p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(root))
    except (ValueError, OSError):
        return str(p)


def _find_package(name: str, options: PackageOptions, siblings: tuple[str, ...]) -> Path | None:
    from setup_assist.model import PackageMap

    try:
        pm = PackageMap.from_options((*siblings, *options.package_paths), environ=options.environ)
    except UsageError:
        raise
    return pm.find(name)


def _override(value: str | Path | None, flag: str) -> Path | None:
    if value is None:
        return None
    p = Path(value)
    if not p.is_file():
        raise UsageError(f"{flag} {value}: no such file")
    return p.resolve()


def _inside(root: Path, rel: str) -> Path | None:
    """``root/rel`` if it stays inside ``root`` (launch files are untrusted: no ``../`` escapes)."""
    p = (root / rel).resolve()
    try:
        p.relative_to(root)
    except ValueError:
        return None
    return p


def _pick_chains(root: Path, package_name: str, diags: list[Diagnostic]) -> list[BuilderCall]:
    """The builder chains of ``launch/*.py`` that configure this package (preferred files first)."""
    calls, bad = read_launch_dir(root)
    for f, why in bad:
        diags.append(Diagnostic("info", "launch-unreadable", f"{_rel(root, f)} was not read for MoveItConfigsBuilder calls: {why}", str(f)))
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


def _from_launch(chains: list[BuilderCall], role: str) -> tuple[BuilderCall, str, int] | None:
    for c in chains:
        if role in c.files:
            rel, line = c.files[role]
            return c, rel, line
    return None


def discover_package(pkg_dir: str | Path, options: PackageOptions | None = None) -> PackageLayout:
    """Find every file MoveIt would load from ``pkg_dir``; record problems as diagnostics.

    Precedence for each file: the ``--urdf``/``--srdf``/``--controllers`` override, then a
    ``MoveItConfigsBuilder(...)`` chain's ``file_path`` in ``launch/*.py`` (read with ``ast``,
    never run), then moveit_configs_utils' own defaults. :attr:`PackageLayout.sources` says
    which decided.

    Raises:
        ConfigPackageError: ``pkg_dir`` is not a directory.
        UsageError: a bad ``--package-path``, or an override file that does not exist.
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
    sources: dict[str, str] = {}
    over_urdf = _override(options.urdf, "--urdf")
    over_srdf = _override(options.srdf, "--srdf")
    over_ctrl = _override(options.controllers, "--controllers")

    def load(role: str, path: Path, *, required: bool, code_missing: str, why: str) -> None:
        paths[role] = path
        if not path.is_file():
            if required:
                diags.append(Diagnostic("error", code_missing, f"{_rel(root, path)} is missing: {why}", str(path)))
            return
        try:
            yaml_docs[role] = read_yaml(path)
        except SetupAssistError as e:
            diags.append(Diagnostic("error", "yaml-parse", e.message, e.path, e.line))

    sa_path = root / ".setup_assistant"
    sa: YamlDoc | None = None
    paths["setup_assistant"] = sa_path
    package_name = _package_name(root)
    chains = _pick_chains(root, package_name, diags)
    chain = chains[0] if chains else None
    if sa_path.is_file():
        try:
            sa = read_yaml(sa_path)
        except SetupAssistError as e:
            diags.append(Diagnostic("error", "yaml-parse", e.message, e.path, e.line))
    elif _from_launch(chains, "urdf") is None or _from_launch(chains, "srdf") is None:
        diags.append(
            Diagnostic(
                "warning",
                "setup-assistant-missing",
                ".setup_assistant is missing: MoveIt falls back to config/<robot>.urdf and config/<robot>.srdf "
                "(with a warning), and the Setup Assistant cannot re-open the package",
                str(sa_path),
            )
        )
    else:
        diags.append(
            Diagnostic(
                "info",
                "setup-assistant-missing",
                ".setup_assistant is missing: MoveIt reads the URDF and SRDF the launch files name, but the Setup "
                "Assistant cannot re-open the package",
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
    robot, robot_src = _robot_name(root, sa_srdf, package_name, chain)
    sources["robot_name"] = robot_src
    siblings = sibling_package_paths(root)

    def launch_path(role: str, code_missing: str) -> Path | None:
        """The file a launch chain names for ``role`` (None: not named, or missing/outside: diagnosed)."""
        hit = _from_launch(chains, role)
        if hit is None:
            return None
        c, rel, line = hit
        p = _inside(root, rel)
        if p is None:
            diags.append(
                Diagnostic("error", code_missing, f"{rel} (from {_rel(root, c.file)}) is outside the package; not read", str(c.file), line)
            )
            return None
        if not p.is_file():
            diags.append(
                Diagnostic(
                    "error",
                    code_missing,
                    f"{rel}, which {_rel(root, c.file)} passes as file_path, does not exist; MoveIt raises when it launches",
                    str(c.file),
                    line,
                )
            )
            return None
        sources[role] = f"{_rel(root, c.file)}:{line}"
        return p

    # URDF, in moveit_configs_utils' order (override > launch file_path > defaults)
    xacro_args = split_xacro_args(sa_urdf.get("xacro_args", "") or "")
    launch_maps = next((c.mappings["urdf"] for c in chains if "urdf" in c.mappings), None)
    if launch_maps is not None:  # `mappings or setup_assistant xacro_args`: given mappings replace them
        xacro_args = dict(launch_maps) if launch_maps or any(u.startswith("robot_description.mappings") for c in chains for u in c.unresolved) else xacro_args
    xacro_args.update(options.xacro_args)
    srdf_xacro_args = dict(next((c.mappings["srdf"] for c in chains if "srdf" in c.mappings), {}))
    srdf_xacro_args.update(options.xacro_args)
    urdf_path: Path | None = None
    urdf_rule = ""
    modified = cfg / f"{robot}.urdf.xacro"
    launch_urdf = None if over_urdf else launch_path("urdf", "urdf-missing")
    if over_urdf is not None:
        urdf_path, urdf_rule = over_urdf, "--urdf"
        sources["urdf"] = "--urdf"
    elif launch_urdf is not None:
        urdf_path, urdf_rule = launch_urdf, f"file_path in {sources['urdf']}"
    elif _from_launch(chains, "urdf") is not None:
        pass  # named by the launch file but missing: diagnosed
    elif modified.is_file():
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
                        "or --package-path ROOT_DIR, or set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH (or give the file with --urdf)",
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
    if urdf_path is None and _from_launch(chains, "urdf") is None and (cfg / f"{robot}.urdf").is_file():
        urdf_path, urdf_rule = cfg / f"{robot}.urdf", f"fallback config/{robot}.urdf"
    if urdf_path is None and not any(d.code in ("urdf-package-not-found", "urdf-missing") for d in diags):
        diags.append(
            Diagnostic(
                "error",
                "urdf-missing",
                f"no robot description: none of config/{robot}.urdf.xacro, the .setup_assistant urdf entry, "
                f"config/{robot}.urdf exists (MoveIt would wait for the /robot_description topic); give it with --urdf",
                str(root),
            )
        )
    if urdf_path is not None:
        sources.setdefault("urdf", urdf_rule)

    # SRDF (override > launch file_path > .setup_assistant > config/<robot>.srdf); always through xacro
    srdf_path: Path | None = None
    srdf_rule = ""
    rel = sa_srdf.get("relative_path")
    launch_srdf = None if over_srdf else launch_path("srdf", "srdf-missing")
    if over_srdf is not None:
        srdf_path, srdf_rule = over_srdf, "--srdf"
    elif launch_srdf is not None:
        srdf_path, srdf_rule = launch_srdf, f"file_path in {sources['srdf']}"
    elif _from_launch(chains, "srdf") is not None:
        pass
    elif isinstance(rel, str):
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
                f"no SRDF: .setup_assistant names none and config/{robot}.srdf does not exist; MoveIt raises (give it with --srdf)",
                str(root),
            )
        )
    paths["srdf"] = srdf_path if srdf_path else cfg / f"{robot}.srdf"
    if srdf_path is not None:
        sources.setdefault("srdf", srdf_rule)

    for role, name, code, why in (
        ("kinematics", "kinematics.yaml", "kinematics-missing", "moveit_configs_utils raises (robot_description_kinematics)"),
        ("joint_limits", "joint_limits.yaml", "joint-limits-missing", "moveit_configs_utils raises (robot_description_planning)"),
        (
            "pilz_cartesian_limits",
            "pilz_cartesian_limits.yaml",
            "pilz-limits-missing",
            "the default pipelines include Pilz, so moveit_configs_utils raises",
        ),
    ):
        lp = launch_path(role, code)
        if lp is not None:
            load(role, lp, required=True, code_missing=code, why=why)
        elif _from_launch(chains, role) is None:
            load(role, cfg / name, required=True, code_missing=code, why=why)
            sources[role] = f"default config/{name}"

    # controllers (override > launch trajectory_execution file_path > *_controllers.yaml precedence)
    cands = tuple(sorted(m.group(1) for p in (cfg.glob("*_controllers.yaml") if cfg.is_dir() else []) if (m := _CONTROLLERS_RE.match(p.name))))
    chosen = None
    launch_ctrl = None if over_ctrl else launch_path("controllers", "controllers-missing")
    if over_ctrl is not None or launch_ctrl is not None:
        cp = over_ctrl or launch_ctrl
        load("controllers", cp, required=True, code_missing="controllers-missing", why="")
        if over_ctrl is not None:
            sources["controllers"] = "--controllers"
        m = _CONTROLLERS_RE.match(cp.name)
        chosen = m.group(1) if m and cp.parent == cfg else None
        if chosen is None:
            chosen = ""  # a file outside the precedence rule
    elif _from_launch(chains, "controllers") is not None:
        pass
    elif len(cands) == 1:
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
                    + ", ".join(f"{c}_controllers.yaml" for c in cands)
                    + " (pick one with --controllers, or pass file_path to trajectory_execution in the launch file)",
                    str(cfg),
                )
            )
    if not cands and "controllers" not in paths and _from_launch(chains, "controllers") is None:
        diags.append(
            Diagnostic(
                "warning",
                "controllers-missing",
                "no config/*_controllers.yaml: MoveIt starts without controllers and cannot execute trajectories",
                str(cfg),
            )
        )
    if chosen and "controllers" not in paths:
        load("controllers", cfg / f"{chosen}_controllers.yaml", required=True, code_missing="controllers-missing", why="")
        sources["controllers"] = f"*_controllers.yaml precedence (config/{chosen}_controllers.yaml)"
    if chosen == "ros2":
        diags.append(
            Diagnostic(
                "error",
                "controllers-wrong-file",
                "MoveIt loads ros2_controllers.yaml (the ros2_control file) as its controller configuration; "
                "add config/moveit_controllers.yaml",
                str(cfg / "ros2_controllers.yaml"),
            )
        )
    if (cfg / "ros2_controllers.yaml").is_file():
        if chosen == "ros2":
            yaml_docs["ros2_controllers"] = yaml_docs.get("controllers")  # type: ignore[assignment]
            paths["ros2_controllers"] = cfg / "ros2_controllers.yaml"
        else:
            load("ros2_controllers", cfg / "ros2_controllers.yaml", required=False, code_missing="", why="")
        sources["ros2_controllers"] = "config/ros2_controllers.yaml (the ros2_control demo launch reads it)"

    pipelines = tuple(sorted(m.group(1) for p in (cfg.glob("*_planning.yaml") if cfg.is_dir() else []) if (m := _PLANNING_RE.match(p.name))))
    for pl in pipelines:
        load(f"{pl}_planning", cfg / f"{pl}_planning.yaml", required=False, code_missing="", why="")
        sources[f"{pl}_planning"] = f"config/{pl}_planning.yaml"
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
    if sa is not None:
        for keys, line in sa.duplicates:
            diags.append(
                Diagnostic(
                    "warning",
                    "yaml-duplicate-key",
                    f"key '{'.'.join(str(k) for k in keys)}' appears twice; YAML loaders silently keep the last value",
                    sa.path,
                    line,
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
        srdf_xacro_args=srdf_xacro_args,
        sources=sources,
        launch_calls=tuple(chains),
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


# The SRDF loading and the start state live in their own modules; re-exported here, where the
# rest of the package reading is (generate's regeneration calls regeneration_srdf/load_srdf).
from setup_assist.runtime.srdf_source import load_layout_srdf, load_srdf, regeneration_srdf, srdf_text  # noqa: E402
from setup_assist.runtime.start_state import InitialState, initial_state, ros2_control_initial_values  # noqa: E402

__all__ = [
    "InitialState",
    "PackageLayout",
    "PackageOptions",
    "discover_package",
    "initial_state",
    "load_layout_srdf",
    "load_srdf",
    "regeneration_srdf",
    "require_files",
    "ros2_control_initial_values",
    "sibling_package_paths",
    "split_xacro_args",
    "srdf_text",
]
