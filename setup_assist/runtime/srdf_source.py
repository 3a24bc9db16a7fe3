"""The SRDF as MoveIt gets it: through xacro (``load_xacro``), read as leniently as srdfdom.

:func:`load_srdf` is what ``validate``, ``plan``, ``audit``, ``report`` and ``generate``'s
regeneration use; :func:`regeneration_srdf` picks the old SRDF ``generate`` merges.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from setup_assist.errors import ConfigPackageError, SetupAssistError
from setup_assist.runtime.layout import PackageLayout, discover_package


def srdf_text(
    path: str | Path,
    *,
    xacro_args: Mapping[str, str] | None = None,
    package_paths: tuple[str, ...] = (),
    environ: Mapping[str, str] | None = None,
) -> tuple[str, bool]:
    """The SRDF text MoveIt loads from ``path``, and whether xacro expanded it.

    moveit_configs_utils loads every SRDF with ``load_xacro(path, mappings)``; a file without
    xacro content comes out unchanged, so it is read as it is (its line numbers stay right).
    ``.srdf.xacro`` files (and files using the xacro namespace or ``$(...)``/``${...}``) are
    expanded with ``$(find pkg)`` resolved through the package map (the file's own workspace,
    ``package_paths`` and the environment).

    Raises:
        SrdfError: unreadable, not UTF-8, malformed XML, or a xacro error (with the file).
    """
    from setup_assist.errors import ModelLoadError, SrdfError
    from setup_assist.model.load import LoadOptions, build_package_map
    from setup_assist.model.xacro_expand import expand_xacro, needs_xacro
    from setup_assist.model.xmlsafe import parse_xml
    from setup_assist.readers import read_capped

    p = Path(path)
    data = read_capped(p, what="SRDF", kind="xml", error=SrdfError)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SrdfError(f"the SRDF is not UTF-8 text ({e.reason} at byte {e.start})", path=p) from e
    try:
        tree = parse_xml(data, str(p), what="SRDF")
    except ModelLoadError as e:
        raise SrdfError(e.message, path=e.path, line=e.line) from e
    if not needs_xacro(p, tree) and not xacro_args:
        return text, False
    opts = LoadOptions(xacro_args=dict(xacro_args or {}), package_paths=package_paths, environ=environ)
    try:
        return expand_xacro(p, opts.xacro_args, build_package_map(p, opts)), True
    except ModelLoadError as e:  # XacroError, PackageNotFoundError
        raise SrdfError(f"the SRDF's xacro does not expand: {e.message}", path=e.path or p, line=e.line) from e


def load_srdf(
    path: str | Path,
    *,
    xacro_args: Mapping[str, str] | None = None,
    package_paths: tuple[str, ...] = (),
    environ: Mapping[str, str] | None = None,
    lenient: bool = True,
):
    """Parse the SRDF at ``path`` as MoveIt loads it: xacro-expanded, and lenient as srdfdom.

    Elements srdfdom skips are in ``Srdf.skipped``; expanded text has no line numbers (its lines
    are not the file's). ``lenient=False`` raises on them instead (``generate`` merging an old
    SRDF must not drop what the user wrote).

    Raises:
        SrdfError: what srdfdom refuses too (see :func:`srdf_text`, :func:`setup_assist.srdf.parse_srdf`).
    """
    from setup_assist.srdf import parse_srdf

    text, expanded = srdf_text(path, xacro_args=xacro_args, package_paths=package_paths, environ=environ)
    return parse_srdf(path, text=text, lenient=lenient, keep_lines=not expanded)


def regeneration_srdf(root: str | Path, default_rel: str) -> Path:
    """The old SRDF ``generate`` merges when it regenerates over an existing package.

    ``root/default_rel`` (the file generate writes) when it exists; otherwise the SRDF MoveIt
    loads from the package (a launch file's, or ``.setup_assistant``'s, e.g. a ``.srdf.xacro``),
    so its groups, poses and User entries are kept; otherwise ``root/default_rel``.
    """
    root = Path(root)
    first = root / default_rel
    if first.is_file() or not root.is_dir():
        return first
    try:
        layout = discover_package(root)
    except SetupAssistError:
        return first
    return layout.srdf_path if layout.srdf_path is not None and layout.srdf_path.is_file() else first


def load_layout_srdf(layout: PackageLayout):
    """:func:`load_srdf` for the SRDF discovery found (with its launch mappings and package paths).

    Raises:
        ConfigPackageError: the package has no SRDF.
        SrdfError: it cannot be read as srdfdom would.
    """
    if layout.srdf_path is None:
        raise ConfigPackageError("the package has no SRDF", path=layout.root)
    return load_srdf(layout.srdf_path, xacro_args=layout.srdf_xacro_args, package_paths=layout.package_paths)
