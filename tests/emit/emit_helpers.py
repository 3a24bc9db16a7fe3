"""Helpers of the emit tests (imported by name: ``conftest`` is ambiguous across test directories)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"
#: Sample count for generated packages in tests (fast; the ACM itself is tested in tests/collision).
SAMPLES = 2000
TIMESTAMP = 1_700_000_000


def generate(model, out: Path, **kw):
    """Generate ``model``'s package into ``out`` with test defaults (2000 samples, seed 0, fixed timestamp)."""
    from setup_assist.emit import GenerateOptions, generate_package

    kw.setdefault("samples", SAMPLES)
    kw.setdefault("timestamp", TIMESTAMP)
    kw.setdefault("jobs", 1)
    return generate_package(model, GenerateOptions(output_dir=Path(out), **kw))


def read_tree(root: Path) -> dict[str, bytes]:
    """``{relative path: bytes}`` of every file under ``root``."""
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}
