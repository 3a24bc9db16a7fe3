"""Fixtures of the emit tests: generated packages (small sample counts), a dual-arm robot."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from emit_helpers import DATA, REPO, generate


@pytest.fixture(scope="session")
def demo_pkg(tmp_path_factory, demo_model):
    """The bundled robot's package, generated once (read-only for tests: copy before editing)."""
    out = tmp_path_factory.mktemp("demo") / "demo_arm_moveit_config"
    res = generate(demo_model, out)
    return out, res


@pytest.fixture
def demo_copy(tmp_path, demo_pkg):
    """A private copy of the demo package, to edit and regenerate."""
    src, _ = demo_pkg
    dst = tmp_path / "demo_arm_moveit_config"
    shutil.copytree(src, dst)
    return dst


@pytest.fixture(scope="session")
def dual_arm_xacro(tmp_path_factory) -> Path:
    """Two demo arms with grippers on a torso, inside a ROS package ``dual_demo_description``.

    The arm macro refers to one mesh by a path relative to the URDF (``../meshes/...``), so the
    file sits in ``<pkg>/urdf/`` next to a ``meshes`` link to the demo arm's meshes.
    """
    pkg = tmp_path_factory.mktemp("ws") / "dual_demo_description"
    (pkg / "urdf").mkdir(parents=True)
    shutil.copy(DATA / "dual_demo.urdf.xacro", pkg / "urdf" / "dual_demo.urdf.xacro")
    (pkg / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="3">\n  <name>dual_demo_description</name>\n  <version>0.0.1</version>\n'
        '  <description>test robot</description>\n  <maintainer email="a@b.c">t</maintainer>\n  <license>BSD</license>\n</package>\n'
    )
    try:
        os.symlink(REPO / "robots" / "demo_arm" / "meshes", pkg / "meshes", target_is_directory=True)
    except OSError:
        shutil.copytree(REPO / "robots" / "demo_arm" / "meshes", pkg / "meshes")
    return pkg / "urdf" / "dual_demo.urdf.xacro"


@pytest.fixture(scope="session")
def dual_arm_model(dual_arm_xacro):
    """The dual-arm robot, loaded."""
    from setup_assist.model import LoadOptions, load_robot

    return load_robot(dual_arm_xacro, LoadOptions(package_paths=(str(REPO / "robots"),)))
