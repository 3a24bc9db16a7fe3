"""Fixtures of the audit tests: planted SRDFs and independent checkers."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def audit_data() -> Path:
    """``tests/audit/data``."""
    return DATA


@pytest.fixture(scope="session")
def panda_independent(erd, erd_model):
    """An :class:`IndependentChecker` for panda (example-robot-data)."""
    from audit_independent import IndependentChecker, package_resolver

    r = erd("panda")
    m = erd_model("panda")
    return IndependentChecker(
        m.urdf_xml, package_resolver({"example-robot-data": r.share / "example-robot-data"}, r.urdf.parent)
    )


@pytest.fixture(scope="session")
def demo_independent(demo_model, demo_xacro):
    """An :class:`IndependentChecker` for the bundled demo arm."""
    from audit_independent import IndependentChecker, package_resolver

    pkg = demo_xacro.parents[1]
    return IndependentChecker(demo_model.urdf_xml, package_resolver({"demo_arm_description": pkg}, demo_xacro.parent))
