"""Find the SRDF to audit: an ``.srdf`` file, or a MoveIt config package directory."""

from __future__ import annotations

import logging
from pathlib import Path

from setup_assist.errors import SrdfError

log = logging.getLogger(__name__)


class AuditInputError(SrdfError):
    """The SRDF (or config package) to audit cannot be found or read (exit code 2).

    Exit code 2, not 1: in CI, 1 must always mean "an entry is unsafe".
    """

    exit_code = 2


def find_srdf(srdf_or_package: str | Path, robot_name: str, *, package_paths: tuple[str, ...] = ()) -> Path:
    """The SRDF file named by ``srdf_or_package``.

    A file is returned as is. For a directory (a MoveIt config package) the SRDF is found as
    MoveIt finds it (:func:`setup_assist.runtime.package.discover_package`: a launch file's
    ``robot_description_semantic(file_path=...)``, then ``.setup_assistant``
    ``srdf.relative_path``, then ``config/<robot>.srdf``), with ``config/<robot_name>.srdf``
    (the URDF's robot name) as a last resort.

    Raises:
        AuditInputError: nothing there, or the package names no existing SRDF.
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.runtime.package import PackageOptions, discover_package

    p = Path(srdf_or_package)
    if p.is_file():
        return p
    if not p.exists():
        raise AuditInputError("no such SRDF file or config package directory", path=p)
    try:
        layout = discover_package(p, PackageOptions(package_paths=package_paths))
    except SetupAssistError as e:
        raise AuditInputError(e.message, path=e.path or p, line=e.line) from e
    if layout.srdf_path is not None:
        log.info("SRDF of %s: %s (%s)", p, layout.srdf_path, layout.srdf_rule)
        return layout.srdf_path
    cand = p / "config" / f"{robot_name}.srdf"
    if cand.is_file():
        log.info("no SRDF found by MoveIt's rules: using %s", cand)
        return cand
    why = next((d for d in layout.diagnostics if d.code == "srdf-missing"), None)
    if why is not None:
        also = (
            f" (nor config/{robot_name}.srdf, after the URDF's robot name)" if robot_name != layout.robot_name else ""
        )
        raise AuditInputError(why.message + also, path=why.path, line=why.line)
    raise AuditInputError(
        f"not an SRDF and not a MoveIt config package: no .setup_assistant srdf entry and no config/{robot_name}.srdf",
        path=p,
    )


def srdf_mappings(package_dir: str | Path, *, package_paths: tuple[str, ...] = ()) -> dict[str, str]:
    """The xacro mappings a package's launch file passes to ``robot_description_semantic`` ({} if none)."""
    from setup_assist.errors import SetupAssistError
    from setup_assist.runtime.package import PackageOptions, discover_package

    p = Path(package_dir)
    if not p.is_dir():
        return {}
    try:
        return dict(discover_package(p, PackageOptions(package_paths=package_paths)).srdf_xacro_args)
    except SetupAssistError:
        return {}


def read_srdf_text(path: Path, *, package_paths: tuple[str, ...] = (), xacro_args=None) -> str:
    """The SRDF's text as MoveIt loads it (a ``.srdf.xacro`` is expanded, as moveit_configs_utils does).

    Raises:
        AuditInputError: unreadable, not UTF-8, malformed, or a xacro that does not expand.
    """
    from setup_assist.runtime.package import srdf_text

    try:
        text, expanded = srdf_text(path, xacro_args=xacro_args, package_paths=package_paths)
    except SrdfError as e:
        raise AuditInputError(e.message, path=e.path or path, line=e.line) from e
    if expanded:
        log.info("expanded the xacro SRDF %s", path)
    return text
