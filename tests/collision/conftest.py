"""Fixtures of the collision tests: tiny robots written as URDF text."""

from __future__ import annotations

import pytest


@pytest.fixture
def tiny_robot(tmp_path):
    """``tiny_robot(name, body) -> RobotModel`` from URDF ``body`` (links and joints)."""
    from setup_assist.model import load_robot

    def make(name: str, body: str):
        p = tmp_path / f"{name}.urdf"
        p.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}</robot>\n')
        return load_robot(p)

    return make
