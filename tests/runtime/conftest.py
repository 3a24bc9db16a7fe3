"""Fixtures of the runtime tests: a hand-made panda MoveIt package and its planning model."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from pkgtools import write_panda_package  # noqa: E402


@pytest.fixture(scope="session")
def panda_erd(erd):
    """example-robot-data's panda (paths)."""
    return erd("panda")


@pytest.fixture(scope="session")
def panda_pkg(tmp_path_factory, panda_erd) -> Path:
    """A hand-made panda MoveIt config package (do not modify: session-scoped)."""
    return write_panda_package(tmp_path_factory.mktemp("pkg"), panda_erd.srdf)


@pytest.fixture(scope="session")
def panda_pm(panda_pkg, panda_erd):
    """The panda package loaded as a planning model."""
    from setup_assist.runtime import PackageOptions, load_planning_model

    return load_planning_model(panda_pkg, PackageOptions(package_paths=panda_erd.package_paths))


@pytest.fixture(scope="session")
def panda_validity(panda_pm):
    """State validity (mesh geometry, as MoveIt) for the panda package, no world objects."""
    from setup_assist.runtime import StateValidity

    return StateValidity(panda_pm)
