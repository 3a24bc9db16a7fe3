"""Where bundled data lives: ``templates/`` (inside the wheel, or at the repo top level)."""

from __future__ import annotations

from pathlib import Path


def templates_dir() -> Path:
    """Directory of the jinja2 templates.

    In a wheel they are installed as ``setup_assist/templates``; in a source checkout
    (editable install) they are the repository's top-level ``templates/``.
    """
    here = Path(__file__).resolve().parent
    for cand in (here / "templates", here.parent / "templates"):
        if cand.is_dir():
            return cand
    raise FileNotFoundError("setup_assist templates not found (broken installation?)")
