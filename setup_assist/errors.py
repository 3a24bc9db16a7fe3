"""Exception hierarchy and diagnostics shared by every stage.

Fatal problems raise a subclass of :class:`SetupAssistError`; each keeps the inputs that
caused it as attributes and renders as ``path:line: message`` so that editors and CI can
jump to the spot. Lint-level findings are collected as :class:`Diagnostic` on results.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

Severity = Literal["error", "warning", "info"]


def format_location(path: str | Path | None, line: int | None = None) -> str:
    """Return ``path:line`` (or ``path``, or an empty string) for messages."""
    if path is None:
        return ""
    return f"{path}:{line}" if line else str(path)


class SetupAssistError(Exception):
    """Root of every error the library raises on purpose.

    Attributes:
        message: What is wrong and what to do about it.
        path: File the problem is in, when known.
        line: 1-based line in that file, when the parser knows it.
    """

    exit_code = 1

    def __init__(self, message: str, *, path: str | Path | None = None, line: int | None = None):
        self.message = message
        self.path = str(path) if path is not None else None
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        loc = format_location(self.path, self.line)
        return f"{loc}: {self.message}" if loc else self.message


class UsageError(SetupAssistError):
    """A command-line usage problem (bad flag value, missing file argument)."""

    exit_code = 2


class ModelLoadError(SetupAssistError):
    """The robot description cannot be read or is not a valid URDF.

    Attributes:
        element: XML tag (and name, when it has one) the problem is in, e.g. ``joint 'j1'``.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        element: str | None = None,
    ):
        self.element = element
        super().__init__(message, path=path, line=line)

    def __str__(self) -> str:
        base = super().__str__()
        if self.element and self.element not in self.message:
            loc = format_location(self.path, self.line)
            body = f"in {self.element}: {self.message}"
            return f"{loc}: {body}" if loc else body
        return base


class InputNotFoundError(ModelLoadError):
    """An input file does not exist, is a directory or cannot be read (a usage problem: exit 2)."""

    exit_code = 2


class XacroError(ModelLoadError):
    """xacro failed to expand the description (undefined property, missing arg, ...)."""


class PackageNotFoundError(ModelLoadError):
    """A ``$(find pkg)`` or ``package://pkg`` names a package no search root holds.

    Attributes:
        package: The package name looked up.
        searched: Every directory that was searched.
    """

    def __init__(
        self,
        package: str,
        searched: tuple[str, ...],
        *,
        path: str | Path | None = None,
        line: int | None = None,
    ):
        self.package = package
        self.searched = searched
        where = ", ".join(searched) if searched else "(no search roots configured)"
        super().__init__(
            f"package '{package}' not found; searched: {where}. "
            f"Pass --package-path {package}=DIR or --package-path ROOT_DIR, "
            "or set ROS_PACKAGE_PATH / AMENT_PREFIX_PATH",
            path=path,
            line=line,
        )


class MeshResolutionError(ModelLoadError):
    """A mesh URI could not be resolved to an existing file.

    Attributes:
        uri: The ``filename`` attribute as written in the URDF.
        candidates: Every path that was tried, in order.
    """

    def __init__(
        self,
        uri: str,
        candidates: tuple[str, ...],
        *,
        path: str | Path | None = None,
        line: int | None = None,
        element: str | None = None,
        reason: str | None = None,
    ):
        self.uri = uri
        self.candidates = candidates
        tried = "; ".join(candidates) if candidates else "nothing (no candidate location)"
        why = f" ({reason})" if reason else ""
        super().__init__(
            f"mesh '{uri}' not found{why}; tried: {tried}. "
            "Fix the filename or pass --package-path NAME=DIR for its package",
            path=path,
            line=line,
            element=element,
        )


class MeshLoadError(ModelLoadError):
    """A mesh file exists but cannot be read as a triangle mesh.

    Attributes:
        mesh_path: The file that failed to load.
    """

    def __init__(
        self,
        mesh_path: str,
        reason: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        element: str | None = None,
    ):
        self.mesh_path = mesh_path
        super().__init__(
            f"cannot read mesh '{mesh_path}': {reason}. Supported: STL, DAE (COLLADA), OBJ",
            path=path,
            line=line,
            element=element,
        )


class SrdfError(SetupAssistError):
    """An SRDF cannot be read or does not fit the robot."""


class SpecError(SetupAssistError):
    """A spec file (``--spec``) is invalid: unknown key, unknown name, bad value."""


class ConfigPackageError(SetupAssistError):
    """A MoveIt config package cannot be read (missing or unparsable required file)."""

    exit_code = 2


class PlanningError(SetupAssistError):
    """A planning request failed or was refused (invalid start/goal, unknown planner)."""


class OutputError(SetupAssistError):
    """An output cannot be written (disk full: exit 1; a bad or unwritable path: exit 2), or
    writing it is refused (outside the output, not a regular file: exit 1)."""

    def __init__(self, message: str, *, path: str | Path | None = None, exit_code: int = 1):
        self.exit_code = exit_code
        super().__init__(message, path=path)


class OverwriteRefusedError(SetupAssistError):
    """Writing would overwrite a file the user edited; pass ``--force`` to allow it."""


@dataclass(frozen=True, slots=True)
class Diagnostic:
    """A non-fatal finding recorded on a result.

    Attributes:
        severity: ``error``, ``warning`` or ``info``.
        code: Stable identifier (e.g. ``link-no-collision``), for filtering and CI.
        message: Human-readable explanation with what to do.
        path: File the finding refers to, when known.
        line: 1-based line in that file, when known.
    """

    severity: Severity
    code: str
    message: str
    path: str | None = None
    line: int | None = None

    def __str__(self) -> str:
        loc = format_location(self.path, self.line)
        prefix = f"{loc}: " if loc else ""
        return f"{prefix}{self.severity}: [{self.code}] {self.message}"

    def to_dict(self) -> dict[str, object]:
        """Return a JSON-serialisable dict."""
        return {
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "path": self.path,
            "line": self.line,
        }
