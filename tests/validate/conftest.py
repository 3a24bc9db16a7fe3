"""Fixtures of the validate tests: generated and hand-made MoveIt packages."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "runtime"))

from pkgtools import generate, write_panda_package  # noqa: E402


@pytest.fixture(scope="session")
def gen_panda(tmp_path_factory, erd):
    """``(package dir, package paths)`` of the package generated for example-robot-data's panda."""
    r = erd("panda")
    out = generate(r.urdf, tmp_path_factory.mktemp("gen") / "panda_moveit_config", "--package-path", str(r.share))
    return out, r.package_paths


@pytest.fixture(scope="session")
def handmade_panda(tmp_path_factory, erd):
    """``(package dir, package paths)`` of the hand-made panda package (poses for every group)."""
    r = erd("panda")
    return write_panda_package(tmp_path_factory.mktemp("hand"), r.srdf), r.package_paths


@pytest.fixture()
def copy_pkg(tmp_path):
    """``copy_pkg(src) -> Path``: a private copy of a package to mutate."""

    def _copy(src: Path) -> Path:
        dst = tmp_path / src.name
        shutil.copytree(src, dst)
        return dst

    return _copy


def _realpkgs_dir() -> Path | None:
    """``../shared/realpkgs`` beside the repository (the main clone's, for a git worktree)."""
    repo = Path(__file__).resolve().parents[2]
    roots = [repo.parent]
    git = repo / ".git"
    if git.is_file():  # a worktree: .git holds "gitdir: <main>/.git/worktrees/<name>"
        text = git.read_text(encoding="utf-8", errors="replace").strip()
        if text.startswith("gitdir:"):
            gitdir = Path(text.split(":", 1)[1].strip())
            if gitdir.parent.name == "worktrees":
                roots.append(gitdir.parent.parent.parent.parent)
    for r in roots:
        d = r / "shared" / "realpkgs" / "moveit_resources"
        if d.is_dir():
            return d
    return None


@pytest.fixture(scope="session")
def realpkgs() -> Path:
    """``shared/realpkgs/moveit_resources`` (real MoveIt packages), or skip with a message."""
    d = _realpkgs_dir()
    if d is None:
        pytest.skip("../shared/realpkgs/moveit_resources is absent (CI lays shared/ beside the clone); real-package tests skipped")
    return d
