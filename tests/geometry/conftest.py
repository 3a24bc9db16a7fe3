"""Fixtures of the geometry tests."""

from __future__ import annotations

import pytest
from geom_helpers import make_robot


@pytest.fixture
def load_tiny(tmp_path):
    """``load_tiny(meshes) -> RobotModel`` for :func:`make_robot`."""
    from setup_assist.model import load_robot

    def get(meshes, name="tiny"):
        return load_robot(make_robot(tmp_path, meshes, name))

    return get
