"""What a description reference is, and the ROS package a file belongs to (shared by
:mod:`.description`, which decides how the package refers to the URDF, and :mod:`.vendor`,
which copies it in)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from setup_assist.emit.inputs import UrdfRef
from setup_assist.errors import Diagnostic
from setup_assist.readers import read_text_lenient

_NAME_RE = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
#: Directory of the config package that holds a vendored description.
VENDOR_DIR = "description"


@dataclass(frozen=True)
class DescriptionRef:
    """The outcome of :func:`urdf_reference`: the reference, files to add, findings."""

    urdf: UrdfRef
    files: Mapping[str, str | bytes]
    diagnostics: tuple[Diagnostic, ...] = ()

    @property
    def vendored(self) -> bool:
        """Whether the description was copied into the package."""
        return bool(self.files)


def _valid_package_name(name: str) -> bool:
    return re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", name) is not None


def find_enclosing_package(path: str | Path) -> tuple[str, Path] | None:
    """``(package.xml name, package dir)`` of the ROS package holding ``path``, or None."""
    p = Path(path).resolve()
    for d in p.parents:
        pxml = d / "package.xml"
        if pxml.is_file():
            m = _NAME_RE.search(read_text_lenient(pxml, "xml") or "")
            if m:
                return m.group(1), d
    return None
