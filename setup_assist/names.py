"""Names from untrusted input (robot, group, package, link names) on their way to file names.

Every name that becomes part of a path goes through :func:`file_component` (one path
component, refused when unsafe: for files MoveIt finds by name) or :func:`encoded_component`
(encoded: for files only our manifest points to), and every relative path read from a
manifest through :func:`inside` or :func:`is_within` (resolved, and refused when it leaves its
directory). Nothing else in the project builds a path from a name.

A name is refused rather than encoded because MoveIt looks files up by the name itself
(``moveit_configs_utils`` loads ``config/<robot_name>.srdf``): an encoded file name would be a
package MoveIt cannot load.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path

from setup_assist.errors import SetupAssistError

#: Bytes of one path component on Linux/macOS file systems (NAME_MAX).
NAME_MAX = 255
#: Room kept for the ``FILE.new`` written beside an edited file (temp files shorten long names).
_DECORATION = len(".new")

_XACRO_RE = re.compile(r"\$+[{(]")
_CONTROL_RE = re.compile(r"[\x00-\x1f\x7f\x85\u2028\u2029]")


class UnsafeNameError(SetupAssistError):
    """A name cannot be used as a file name (or a manifest path leaves its directory)."""


class OutsideError(SetupAssistError):
    """A path we were about to write or delete resolves outside the directory it belongs to."""


def name_problem(name: str, *, suffix: str = "") -> str | None:
    """Why ``name`` (+ ``suffix``) cannot be one path component, or None when it can."""
    if not isinstance(name, str) or not name:
        return "it is empty"
    if name != name.strip():
        return "it has leading or trailing whitespace"
    if name in (".", ".."):
        return f"'{name}' means a directory"
    if "/" in name:
        return "it contains the path separator '/'"
    m = _CONTROL_RE.search(name)
    if m:
        return f"it contains the control character U+{ord(m.group()):04X}"
    try:
        size = len((name + suffix).encode("utf-8"))
    except UnicodeEncodeError:
        return "it is not valid Unicode (lone surrogate)"
    if size > NAME_MAX - _DECORATION:
        return f"'{name[:40]}...' is {size} bytes as a file name; the limit is {NAME_MAX - _DECORATION}"
    return None


def file_component(
    name: str,
    *,
    what: str,
    suffix: str = "",
    path: str | Path | None = None,
    line: int | None = None,
) -> str:
    """``name + suffix`` as one path component, or :class:`UnsafeNameError` naming it.

    Args:
        name: The untrusted name (robot, group, package, link).
        what: What the name is, for the message (``robot name``, ``group name``).
        suffix: What is appended to make the file name (``.srdf``).
        path, line: Where the name was read, when known.
    """
    why = name_problem(name, suffix=suffix)
    if why:
        raise UnsafeNameError(
            f"{what} {name!r} cannot be used as a file name ({why}); MoveIt finds the file by this name, "
            f"so rename it in the robot description or spec",
            path=path,
            line=line,
        )
    return name + suffix


def text_problem(name: str) -> str | None:
    """Why ``name`` cannot travel through the package's formats unchanged, or None.

    MoveIt reads the description through xacro, which writes attribute values back raw (a
    newline or tab then reads as a space) and evaluates ``${...}``/``$(...)`` in the description
    it includes, and several MoveIt parsers trim or split names, so names with control
    characters, xacro syntax or leading/trailing whitespace cannot be represented.
    """
    if not isinstance(name, str) or not name:
        return "it is empty"
    if name != name.strip():
        return "it has leading or trailing whitespace"
    m = _CONTROL_RE.search(name) or re.search("[\ud800-\udfff\ufffe\uffff]", name)
    if m:
        return f"it contains the control character U+{ord(m.group()):04X}"
    if _XACRO_RE.search(name):
        return (
            "it contains '${' or '$(', which xacro evaluates when config/<robot>.urdf.xacro includes the "
            "description, so MoveIt would see another name"
        )
    return None


def check_names(items: Iterable[tuple[str, str, str | Path | None]]) -> None:
    """Refuse the first ``(what, name, file it comes from)`` whose name cannot be written (see
    :func:`text_problem`).

    Raises:
        UnsafeNameError: naming the element (``joint 'a\\nb'``) and its file, why, and what to do.
    """
    for what, name, path in items:
        why = text_problem(name)
        if why:
            raise UnsafeNameError(
                f"{what} {name!r} cannot be written into a MoveIt package ({why}): MoveIt would read it "
                "back as a different name; rename it where it is defined",
                path=path,
            )


def encoded_component(name: str, *, max_bytes: int = 120) -> str:
    """``name`` encoded as one safe path component, for files nothing looks up by name
    (decomposition pieces): runs of characters other than ``[A-Za-z0-9_.-]`` become ``_``,
    leading/trailing dots go (never ``.``/``..``/hidden), and a long name is cut, with a hash of
    the whole name appended so that different long names stay different."""
    import hashlib

    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._") or "unnamed"
    if len(s) > max_bytes:
        digest = hashlib.sha256(str(name).encode("utf-8", "surrogateescape")).hexdigest()[:12]
        s = f"{s[: max_bytes - 13]}_{digest}"
    return s


def relative_path_problem(rel: object) -> str | None:
    """Why a manifest entry ``rel`` is not a plain relative path, or None."""
    if not isinstance(rel, str) or not rel:
        return "not a non-empty string"
    if "\x00" in rel:
        return "contains a NUL byte"
    if rel.startswith("/") or (len(rel) > 1 and rel[1] == ":"):
        return "absolute"
    parts = rel.split("/")
    if any(p in ("", ".", "..") for p in parts):
        return "contains an empty, '.' or '..' component"
    return None


def is_within(path: str | Path, root: str | Path) -> bool:
    """Whether ``path`` resolves (symlinks followed) to ``root`` or inside it."""
    r = os.path.realpath(root)
    p = os.path.realpath(path)
    return p == r or p.startswith(r.rstrip(os.sep) + os.sep)


def inside(root: str | Path, rel: str, *, what: str = "path") -> Path:
    """``root / rel`` when ``rel`` is a plain relative path that resolves inside ``root``.

    Raises:
        OutsideError: ``rel`` is absolute, has ``..``, or goes through a symlink out of ``root``.
    """
    why = relative_path_problem(rel)
    if why:
        raise OutsideError(f"{what} {rel!r} is refused: {why}", path=root)
    p = Path(root) / rel
    if not is_within(p, root):
        raise OutsideError(
            f"{what} {rel!r} resolves to {os.path.realpath(p)}, outside {os.path.realpath(root)} "
            "(a symlink inside the directory points out of it); nothing is written or deleted through it",
            path=root,
        )
    return p
