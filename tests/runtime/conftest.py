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


@pytest.fixture(scope="session")
def demo_pkg(tmp_path_factory) -> Path:
    """The bundled demo arm's generated package, beside a copy of its description package."""
    import shutil

    from setup_assist.cli import main

    repo = Path(__file__).resolve().parents[2]
    src = tmp_path_factory.mktemp("demo") / "src"
    desc = src / "demo_arm"
    shutil.copytree(repo / "robots" / "demo_arm", desc, ignore=shutil.ignore_patterns("__pycache__"))
    out = src / "demo_arm_moveit_config"
    assert main(["generate", str(desc / "urdf" / "demo_arm.urdf.xacro"), "-o", str(out), "--samples", "5000", "--jobs", "1", "-q"]) == 0
    return out
