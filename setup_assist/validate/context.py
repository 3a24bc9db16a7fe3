"""The state shared by the checks of one validation run (:class:`Context`)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import Diagnostic
from setup_assist.runtime.package import PackageLayout
from setup_assist.validate.checks import (
    CHECKS,
)

log = logging.getLogger(__name__)


@dataclass
class Context:
    """State shared by the checks of one validation run."""

    layout: PackageLayout
    findings: list[Diagnostic] = field(default_factory=list)
    stages: set[str] = field(default_factory=lambda: {"files"})
    model: object = None
    srdf: object = None
    pm: object = None
    validity: object = None
    moveit_controllers: dict = field(default_factory=dict)

    def add(
        self,
        code: str,
        message: str,
        path: str | Path | None = None,
        line: int | None = None,
        severity: str | None = None,
    ) -> None:
        """Record a finding with check id ``code`` (its registered severity unless given)."""
        info = CHECKS[code]
        self.findings.append(
            Diagnostic(severity or info.severity, code, message, str(path) if path is not None else None, line)
        )

    def extend(self, diags) -> None:
        """Record findings made by the runtime's readers (ids are shared with the registry)."""
        for d in diags:
            if d.code not in CHECKS:
                raise KeyError(f"finding with unregistered check id {d.code!r}: {d}")
            self.findings.append(d)
