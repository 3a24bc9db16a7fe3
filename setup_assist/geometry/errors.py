"""Errors of the geometry stage."""

from __future__ import annotations

from setup_assist.errors import SetupAssistError


class DecompositionError(SetupAssistError):
    """A mesh cannot be decomposed or a decomposition directory cannot be used.

    Attributes:
        element: Label of the collision element concerned (e.g. ``link3[0]:mesh``), if any.
    """

    def __init__(self, message: str, *, path=None, line=None, element: str | None = None):
        self.element = element
        super().__init__(message, path=path, line=line)
