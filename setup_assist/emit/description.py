"""How a config package refers to the robot description, with no machine path in it.

Three ways, chosen by :func:`urdf_reference`:

* **the enclosing package** (default when the URDF/xacro lies inside a ROS package): the package
  is referred to by the name ROS resolves it by (:meth:`PackageMap.ros_name`: an install space's
  ament index name, else its ``package.xml`` name), and the file by its path inside the package;
* **a named package** (``--description-package NAME[=DIR]``): the same, with the package given;
* **vendored** (``--vendor-description``, and the default for a file outside any package): the
  expanded URDF is copied to ``description/urdf/<robot>.urdf`` in the config package, every
  mesh it uses to ``description/meshes/...``, and the mesh URIs are rewritten to
  ``package://<config package>/description/meshes/...``.

Absolute paths never reach a generated file: the vendored URDF loses xacro's banner (which
names the input file) and any remaining absolute path of a package it came from is written as
``$(find pkg)`` (moveit_configs_utils runs every description through xacro).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path

from setup_assist.emit.descref import VENDOR_DIR, DescriptionRef, _valid_package_name, find_enclosing_package
from setup_assist.emit.inputs import UrdfRef
from setup_assist.emit.vendor import vendor_description
from setup_assist.errors import Diagnostic, UsageError
from setup_assist.model import PackageMap, RobotModel
from setup_assist.readers import read_text_lenient

log = logging.getLogger(__name__)

__all__ = ["VENDOR_DIR", "DescriptionOptions", "DescriptionRef", "find_enclosing_package", "urdf_reference"]



@dataclass(frozen=True)
class DescriptionOptions:
    """Where the package finds the robot description.

    Attributes:
        package: ``--description-package NAME``: refer to the description through this package.
        package_dir: ``--description-package NAME=DIR``: the package's directory.
        vendor: ``--vendor-description``: copy the description into the config package.
    """

    package: str | None = None
    package_dir: Path | None = None
    vendor: bool = False

    def __post_init__(self) -> None:
        if self.vendor and self.package:
            raise UsageError("--vendor-description and --description-package exclude each other: choose one")

    @classmethod
    def parse(cls, spec: str | None, *, vendor: bool = False) -> DescriptionOptions:
        """From ``NAME`` or ``NAME=DIR`` (``--description-package``) and ``--vendor-description``."""
        if not spec:
            return cls(vendor=vendor)
        name, sep, d = spec.partition("=")
        if not name or not _valid_package_name(name):
            raise UsageError(
                f"--description-package {spec!r}: '{name}' is not a ROS package name (letters, digits, '_' and '-')"
            )
        if not sep:
            return cls(package=name, vendor=vendor)
        p = Path(d).expanduser()
        if not d or not p.is_dir():
            raise UsageError(f"--description-package {spec!r}: {d} is not a directory")
        return cls(package=name, package_dir=p.resolve(), vendor=vendor)


def _check_args(model: RobotModel) -> tuple[tuple[str, str], ...]:
    args = tuple(model.xacro_args)
    for k, v in args:
        if " " in v or " " in k:
            raise UsageError(
                f"--xacro-arg {k}:={v}: values with spaces cannot be stored in .setup_assistant "
                "(MoveIt splits xacro_args on spaces)"
            )
    return args


def urdf_reference(
    model: RobotModel,
    *,
    packages: PackageMap | None = None,
    options: DescriptionOptions | None = None,
    package_name: str = "",
    package_root: Path | None = None,
) -> DescriptionRef:
    """Decide how ``.setup_assistant`` and ``config/<robot>.urdf.xacro`` refer to the description.

    Args:
        model: The robot (its ``source_path`` is the description file).
        packages: The package map the robot was loaded with (names ROS resolves).
        options: ``--description-package`` / ``--vendor-description``.
        package_name: The config package's name (vendored files are referred to through it).
        package_root: The config package's directory: a file in its installed ``config/`` or
            ``description/`` is referred to where it is (the same on every run).

    Raises:
        UsageError: ``--description-package`` names a package that does not hold the file, or
            a xacro argument cannot be recorded.
    """
    options = options or DescriptionOptions()
    packages = packages or PackageMap()
    src = Path(model.source_path).resolve()
    args = _check_args(model)
    if package_root is not None and src.is_relative_to(Path(package_root).resolve()) and not options.package:
        rel = src.relative_to(Path(package_root).resolve()).as_posix()
        if rel.split("/")[0] in ("config", VENDOR_DIR):  # installed by CMakeLists.txt
            return DescriptionRef(UrdfRef(package_name, rel, args), {}, ())
    if options.vendor:
        return vendor_description(model, package_name, packages)
    if options.package:
        return _named_package(src, args, options, packages)
    found = find_enclosing_package(src)
    if found is None:
        ref = vendor_description(model, package_name, packages)
        note = Diagnostic(
            "warning",
            "urdf-vendored",
            f"{src} is not inside a ROS package (no package.xml above it), so it was copied into the config package "
            f"({VENDOR_DIR}/, with the {len(ref.files) - 1} mesh file(s) it uses) to keep the package portable; "
            "to refer to a description package instead, put the file in one or pass --description-package NAME=DIR",
            path=str(src),
        )
        return DescriptionRef(ref.urdf, ref.files, (note, *ref.diagnostics))
    xml_name, d = found
    name = packages.ros_name(d) or xml_name
    diags: list[Diagnostic] = []
    if name != xml_name:
        diags.append(
            Diagnostic(
                "info",
                "urdf-package-name",
                f"the config refers to {d} as package '{name}', the name the ament index of its install space "
                f"registers (what ROS resolves); its package.xml calls it '{xml_name}'. Our commands accept both "
                f"with --package-path {name}={d}",
                path=str(d / "package.xml"),
            )
        )
    diags += _mesh_name_mismatch(model, packages, d, name)
    return DescriptionRef(UrdfRef(name, src.relative_to(d).as_posix(), args), {}, tuple(diags))


def _mesh_name_mismatch(model: RobotModel, packages: PackageMap, d: Path, name: str) -> list[Diagnostic]:
    """A warning when the robot's ``package://`` URIs call its own package by a name ROS does not know."""
    other = sorted(
        {
            p
            for m in model.resolved_meshes
            if m.uri.startswith("package://")
            and (p := m.uri[len("package://") :].lstrip("/").partition("/")[0]) != name
            and packages.find(p) == d
        }
    )
    if not other:
        return []
    return [
        Diagnostic(
            "warning",
            "mesh-package-name",
            f"mesh URIs call {d} 'package://{other[0]}/...', but ROS knows that package as '{name}' (its "
            f"package.xml / ament index): RViz and MoveIt will not find those meshes once the package is installed. "
            f"Use package://{name}/... in the description",
            path=str(model.source_path),
        )
    ]


def _named_package(
    src: Path, args: tuple[tuple[str, str], ...], options: DescriptionOptions, packages: PackageMap
) -> DescriptionRef:
    name = options.package or ""
    d = options.package_dir
    if d is None:
        found = find_enclosing_package(src)
        d = found[1] if found else packages.find(name)
    if d is None:
        raise UsageError(
            f"--description-package {name}: package '{name}' is not found and {src} is not inside a ROS package; "
            f"give its directory: --description-package {name}=DIR"
        )
    d = d.resolve()
    if not src.is_relative_to(d):
        raise UsageError(
            f"--description-package {name}: the robot file {src} is not inside the package directory {d}; "
            "move the file into the package, or use --vendor-description to copy it into the config package"
        )
    return DescriptionRef(UrdfRef(name, src.relative_to(d).as_posix(), args), {}, ())


# ---------------------------------------------------------------------------------------------
# the robot's own xacro arguments


def declared_xacro_args(model: RobotModel, packages: PackageMap) -> frozenset[str]:
    """Names of every ``<xacro:arg>`` the robot's xacro files declare (empty for a plain URDF).

    The config's ``<robot>.urdf.xacro`` must not declare one of them itself: xacro keeps the first
    declaration's default, so the wrapper's would shadow the robot's.
    """
    src = Path(model.source_path)
    raw = read_text_lenient(src, "xml")
    if raw is None:
        return frozenset()
    if "xacro" not in raw and "$(" not in raw:
        return frozenset()
    import contextlib
    import io

    import xacro

    from setup_assist.model.xacro_expand import _find_hook

    mappings = _Recorder(model.xacro_args)
    try:
        with (
            _find_hook(packages, src),
            contextlib.redirect_stderr(io.StringIO()),
            contextlib.redirect_stdout(io.StringIO()),
        ):
            xacro.process_file(str(src), mappings=mappings)  # each <xacro:arg> asks ``name in mappings``
    except Exception as e:  # noqa: BLE001 - it expanded once already; the self-check reports real failures
        log.debug("re-expanding %s for its xacro args failed: %s", src, e)
    finally:
        xacro.filestack = []
        xacro.macrostack = []
    return frozenset(mappings.asked)


class _Recorder(dict):
    """A mappings dict that records the names xacro checks (one per ``<xacro:arg>`` declaration)."""

    def __init__(self, items) -> None:
        super().__init__(items)
        self.asked: set[str] = set()

    def __contains__(self, key: object) -> bool:
        if isinstance(key, str):
            self.asked.add(key)
        return super().__contains__(key)


# ---------------------------------------------------------------------------------------------
# the whole decision, for generate


def resolve_description(
    model: RobotModel,
    *,
    package_paths: tuple[str, ...] | None,
    options: DescriptionOptions,
    package_name: str,
    output_dir: Path,
) -> tuple[DescriptionRef, tuple[str, ...]]:
    """The description reference, and the ``--package-path`` values that load the package.

    Args:
        package_paths: The flags (None: those ``model`` was loaded with).

    Those are the user's flags plus, for a description package, ``NAME=DIR`` (ROS finds it
    installed; we find it where the robot came from) and the workspace holding it when the
    robot uses packages the flags alone do not find.
    """
    from setup_assist.model.load import LoadOptions, build_package_map
    from setup_assist.model.packages import enclosing_package_parent

    flags = tuple(model.package_paths if package_paths is None else package_paths)
    src = Path(model.source_path).resolve()
    pm = build_package_map(src, LoadOptions(package_paths=flags))
    ref = urdf_reference(model, packages=pm, options=options, package_name=package_name, package_root=output_dir)
    paths = list(flags)
    if ref.vendored:  # an expanded copy: no xacro args of its own
        return ref, tuple(paths)
    ref = DescriptionRef(replace(ref.urdf, robot_args=declared_xacro_args(model, pm)), ref.files, ref.diagnostics)
    if ref.urdf.package == package_name:  # a file inside the package itself
        return ref, tuple(paths)
    d = options.package_dir
    if d is None:
        found = find_enclosing_package(src)
        d = found[1] if found else pm.find(ref.urdf.package)
    if d is not None and PackageMap.from_options(paths).find(ref.urdf.package) != d.resolve():
        paths.append(f"{ref.urdf.package}={d}")
    ws = enclosing_package_parent(src)
    flagged = PackageMap.from_options(paths)
    used = {
        m.uri[len("package://") :].lstrip("/").partition("/")[0]
        for m in model.resolved_meshes
        if m.uri.startswith("package://")
    }
    if ws is not None and any(p and flagged.find(p) is None for p in sorted(used)):
        paths.append(str(ws))
    return ref, tuple(dict.fromkeys(paths))
