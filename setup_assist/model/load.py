"""Entry point of the model stage: :func:`load_robot`."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from setup_assist.errors import ModelLoadError, UsageError
from setup_assist.model.packages import PackageMap, enclosing_package_parent
from setup_assist.model.types import RobotModel
from setup_assist.model.urdf import parse_urdf_tree
from setup_assist.model.xacro_expand import expand_xacro, needs_xacro
from setup_assist.model.xmlsafe import parse_xml, read_text_file

log = logging.getLogger(__name__)


def parse_xacro_args(items: list[str] | tuple[str, ...]) -> dict[str, str]:
    """Parse ``NAME:=VALUE`` strings (as given to ``--xacro-arg``) into a dict."""
    out: dict[str, str] = {}
    for it in items:
        if ":=" not in it:
            raise UsageError(f"--xacro-arg {it!r}: expected NAME:=VALUE")
        k, _, v = it.partition(":=")
        if not k:
            raise UsageError(f"--xacro-arg {it!r}: empty NAME")
        out[k] = v
    return out


@dataclass(frozen=True)
class LoadOptions:
    """Options of :func:`load_robot`.

    Attributes:
        xacro_args: ``{name: value}`` passed to xacro.
        package_paths: ``NAME=DIR`` or search-root ``DIR`` strings (``--package-path``).
        load_meshes: Read mesh files (needed for collision work; ``False`` only resolves them).
        environ: Environment for ``ROS_PACKAGE_PATH``/``AMENT_PREFIX_PATH`` (None: ``os.environ``).
    """

    xacro_args: Mapping[str, str] = field(default_factory=dict)
    package_paths: tuple[str, ...] = ()
    load_meshes: bool = True
    environ: Mapping[str, str] | None = None


def build_package_map(path: Path, options: LoadOptions) -> PackageMap:
    """The package map for a description file: flags, env, and the file's own workspace."""
    extra = []
    parent = enclosing_package_parent(path)
    if parent is not None:
        extra.append(parent)
    return PackageMap.from_options(options.package_paths, extra_roots=extra, environ=options.environ)


def load_robot(path: str | Path, options: LoadOptions | None = None) -> RobotModel:
    """Load a URDF or xacro file into an immutable, validated :class:`RobotModel`.

    Args:
        path: A ``.urdf``, ``.xacro`` or ``.urdf.xacro`` file.
        options: Xacro arguments, package lookup, mesh loading.

    Raises:
        ModelLoadError: (or a subclass) with file, line and element for any invalid input.
    """
    options = options or LoadOptions()
    path = Path(path)
    data = read_text_file(path)
    tree = parse_xml(data, path)
    packages = build_package_map(path, options)
    display = str(path)
    opened: list[str] = [str(path)]
    if needs_xacro(path, tree) or options.xacro_args:
        log.info("expanding xacro %s", path)
        text = expand_xacro(path, options.xacro_args, packages, opened=opened)
        display = f"{path} (expanded by xacro)"
        tree = parse_xml(text.encode("utf-8"), display)
    else:
        text = data.decode("utf-8", errors="replace")
    if tree.getroot().tag != "robot":
        raise ModelLoadError(
            f"root element is <{tree.getroot().tag}>, expected <robot>: this is not a URDF", path=display, line=tree.getroot().sourceline
        )
    model = parse_urdf_tree(
        tree,
        display_path=display,
        base_dir=path.resolve().parent,
        packages=packages,
        source_path=str(path),
        urdf_xml=text,
        load_meshes=options.load_meshes,
        xacro_args=tuple(sorted(options.xacro_args.items())),
    )
    model = replace(model, source_files=tuple(dict.fromkeys(opened)))
    return replace(model, package_paths=tuple(options.package_paths)) if options.package_paths else model
