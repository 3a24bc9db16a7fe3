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


def _setup_assistant_srdf(pkg: Path) -> str | None:
    """``srdf.relative_path`` (or legacy ``SRDF``) from ``pkg/.setup_assistant``, if present."""
    sa = pkg / ".setup_assistant"
    if not sa.is_file():
        return None
    import yaml

    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import load_yaml, read_text_capped

    try:
        data = load_yaml(read_text_capped(sa, what=".setup_assistant", kind="yaml", errors="strict"), sa)
    except SetupAssistError as e:
        raise AuditInputError(f"cannot parse .setup_assistant: {e.message}", path=sa, line=e.line) from None
    except yaml.YAMLError as e:
        raise AuditInputError(f"cannot parse .setup_assistant: {e}", path=sa) from e
    top = data.get("moveit_setup_assistant_config") if isinstance(data, dict) else None
    if not isinstance(top, dict):
        return None
    for key in ("srdf", "SRDF"):
        sec = top.get(key)
        if isinstance(sec, dict) and isinstance(sec.get("relative_path"), str):
            return sec["relative_path"]
    return None


def find_srdf(srdf_or_package: str | Path, robot_name: str) -> Path:
    """The SRDF file named by ``srdf_or_package``.

    A file is returned as is. For a directory (a MoveIt config package) the rule of
    ``moveit_configs_utils`` applies: ``.setup_assistant`` ``srdf.relative_path``, else
    ``config/<robot_name>.srdf``.

    Raises:
        AuditInputError: nothing there, or the package names no existing SRDF.
    """
    p = Path(srdf_or_package)
    if p.is_file():
        return p
    if not p.exists():
        raise AuditInputError("no such SRDF file or config package directory", path=p)
    rel = _setup_assistant_srdf(p)
    if rel is not None:
        cand = p / rel
        if not cand.is_file():
            raise AuditInputError(
                f"the SRDF {rel} named in .setup_assistant does not exist", path=p / ".setup_assistant"
            )
        return cand
    cand = p / "config" / f"{robot_name}.srdf"
    if cand.is_file():
        log.info("no .setup_assistant srdf entry: using %s", cand)
        return cand
    raise AuditInputError(
        f"not an SRDF and not a MoveIt config package: no .setup_assistant srdf entry and no config/{robot_name}.srdf",
        path=p,
    )


def read_srdf_text(path: Path) -> str:
    """The SRDF's text (UTF-8). ``.xacro`` SRDFs are refused: expand them first.

    Raises:
        AuditInputError: unreadable, not UTF-8, or a xacro file.
    """
    if path.name.endswith(".xacro"):
        raise AuditInputError(
            "this SRDF is a xacro file: expand it first (xacro FILE > robot.srdf) and audit the result", path=path
        )
    from setup_assist.readers import read_capped

    try:
        return read_capped(path, what="SRDF", kind="xml", error=AuditInputError, named=True).decode("utf-8")
    except UnicodeDecodeError as e:
        raise AuditInputError(f"the SRDF is not UTF-8 text ({e.reason} at byte {e.start})", path=path) from e
