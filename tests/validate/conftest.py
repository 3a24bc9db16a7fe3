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
