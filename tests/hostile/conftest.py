"""Fixtures of the hostile-input tests: generated packages of small arms."""

from __future__ import annotations

from pathlib import Path

import pytest
from hostile_helpers import chain_urdf, generate_pkg


@pytest.fixture(scope="session")
def arm_pkg(tmp_path_factory) -> Path:
    """A generated package of a 3-joint arm with ±π limits."""
    return generate_pkg(tmp_path_factory.mktemp("arm"), chain_urdf(3, 3.14))


@pytest.fixture(scope="session")
def absurd_pkg(tmp_path_factory) -> Path:
    """A generated package of a 3-joint arm with revolute limits of ±1e5 rad."""
    return generate_pkg(tmp_path_factory.mktemp("absurd"), chain_urdf(3, 1e5))
