"""Fleet manifests over example-robot-data and the bundled demo arm."""

from __future__ import annotations

from pathlib import Path

import pytest
from batch_helpers import FLEET  # noqa: F401 - re-exported for the tests

HEADER = """\
stages: [{stages}]
defaults:
  package_paths: [{share}]
  options: {{samples: {samples}, seed: 1, timestamp: 0}}
  validate: {{dynamic: false}}
  audit: {{samples: 500, budget_s: 1, restarts: 1}}
  report: {{pictures: false}}
robots:
"""


@pytest.fixture
def write_manifest(tmp_path, erd_share):
    """``write_manifest(entries, stages=..., samples=...) -> Path``: a manifest in tmp_path."""

    def write(entries: list[str], *, stages: str = "generate, validate, audit, report", samples: int = 1000) -> Path:
        p = tmp_path / "fleet.yaml"
        text = HEADER.format(stages=stages, share=erd_share, samples=samples)
        p.write_text(text + "".join(f"  - {e}\n" for e in entries), encoding="utf-8")
        return p

    return write


@pytest.fixture
def erd_robot_path(erd_share):
    """``erd_robot_path('ur_description/urdf/ur5_robot.urdf') -> str`` (skips when absent)."""

    def get(rel: str) -> str:
        p = erd_share / "example-robot-data" / "robots" / rel
        if not p.is_file():
            pytest.skip(f"example-robot-data has no {rel}")
        return str(p)

    return get
