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

The start state of joints a request does not set is in :mod:`.start_state`. Callers import all
of it from :mod:`.package`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import ConfigPackageError, Diagnostic
from setup_assist.runtime import discovery as ds
from setup_assist.runtime.launchfiles import BuilderCall
from setup_assist.runtime.yamlsrc import YamlDoc

log = logging.getLogger(__name__)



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


def discover_package(pkg_dir: str | Path, options: PackageOptions | None = None) -> PackageLayout:
    """Find every file MoveIt would load from ``pkg_dir``; record problems as diagnostics.

    Precedence for each file: the ``--urdf``/``--srdf``/``--controllers`` override, then a
    ``MoveItConfigsBuilder(...)`` chain's ``file_path`` in ``launch/*.py`` (read with ``ast``,
    never run), then moveit_configs_utils' own defaults. :attr:`PackageLayout.sources` says
    which decided. The steps are in :mod:`setup_assist.runtime.discovery`.

    Raises:
        ConfigPackageError: ``pkg_dir`` is not a directory.
        UsageError: a bad ``--package-path``, or an override file that does not exist.
    """
    options = options or PackageOptions()
    root = Path(pkg_dir)
    if not root.is_dir():
        raise ConfigPackageError("not a directory; expected a MoveIt config package", path=root)
    root = root.resolve()
    package_name = ds.package_name_of(root)
    diags: list[Diagnostic] = []
    chains = ds.pick_chains(root, package_name, diags)
    scan = ds.Scan(root, options, package_name, chains, ds.sibling_package_paths(root), diags)
    ds.read_setup_assistant(scan)
    robot, robot_src = ds.robot_name(scan)
    scan.sources["robot_name"] = robot_src
    xacro_args, srdf_xacro_args = ds.xacro_mappings(scan)
    urdf_path, urdf_rule = ds.find_urdf(scan, robot)
    srdf_path, srdf_rule = ds.find_srdf(scan, robot)
    ds.load_required_yaml(scan)
    cands = ds.find_controllers(scan, robot)
    pipelines = ds.find_pipelines(scan)
    log.debug("package %s: robot %s (%s), urdf %s (%s), srdf %s", root, robot, robot_src, urdf_path, urdf_rule, srdf_path)
    return PackageLayout(
        root=root,
        package_name=package_name,
        robot_name=robot,
        robot_name_source=robot_src,
        setup_assistant=scan.sa,
        urdf_path=urdf_path,
        urdf_rule=urdf_rule,
        xacro_args=xacro_args,
        srdf_path=srdf_path,
        srdf_rule=srdf_rule,
        yaml={k: v for k, v in scan.yaml_docs.items() if v is not None},
        paths=scan.paths,
        controllers_candidates=cands,
        planning_pipelines=pipelines,
        package_paths=(*scan.siblings, *options.package_paths),
        diagnostics=tuple(scan.diags),
        srdf_xacro_args=srdf_xacro_args,
        sources=scan.sources,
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
