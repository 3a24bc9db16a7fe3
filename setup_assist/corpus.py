"""Locate robots of the PyPI package ``example-robot-data`` (tests, benchmarks, docs).

Its files live under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots/``; mesh
URIs ``package://example-robot-data/...`` resolve against ``cmeel.prefix/share``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

#: name → (package dir, URDF path, SRDF path or None), relative to ``robots/``.
ROBOTS: dict[str, tuple[str, str, str | None]] = {
    "a1": ("a1_description", "urdf/a1.urdf", "srdf/a1.srdf"),
    "anymal": ("anymal_b_simple_description", "robots/anymal.urdf", "srdf/anymal.srdf"),
    "anymal_c": ("anymal_c_simple_description", "urdf/anymal.urdf", "srdf/anymal.srdf"),
    "baxter": ("baxter_description", "urdf/baxter.urdf", "srdf/baxter_manipulation.srdf"),
    "kinova": ("kinova_description", "robots/kinova.urdf", "srdf/kinova.srdf"),
    "panda": ("panda_description", "urdf/panda.urdf", "srdf/panda.srdf"),
    "panda_collision": ("panda_description", "urdf/panda_collision.urdf", None),
    "pr2": ("pr2_description", "urdf/pr2.urdf", "srdf/pr2.srdf"),
    "solo12": ("solo_description", "robots/solo12.urdf", "srdf/solo.srdf"),
    "talos": ("talos_data", "robots/talos_reduced.urdf", "srdf/talos.srdf"),
    "tiago": ("tiago_description", "robots/tiago.urdf", None),
    "ur5": ("ur_description", "urdf/ur5_robot.urdf", "srdf/ur5.srdf"),
    "ur3": ("ur_description", "urdf/ur3_robot.urdf", None),
    "xarm7": ("xarm_description", "urdf/xarm7.urdf", "srdf/xarm7.srdf"),
    "z1": ("z1_description", "urdf/z1.urdf", "srdf/z1.srdf"),
}


@dataclass(frozen=True)
class CorpusRobot:
    """Paths of one example-robot-data robot."""

    name: str
    urdf: Path
    srdf: Path | None
    share: Path

    @property
    def package_paths(self) -> tuple[str, ...]:
        """``--package-path`` values that resolve its meshes."""
        return (str(self.share),)


def find_share() -> Path | None:
    """The ``share`` directory holding ``example-robot-data/robots``, or None if not installed."""
    cands: list[Path] = []
    env = os.environ.get("EXAMPLE_ROBOT_DATA_SHARE")
    if env:
        cands.append(Path(env))
    try:
        from importlib import metadata

        cands.append(Path(str(metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))))
    except Exception:  # noqa: BLE001 - not installed
        pass
    for c in cands:
        if (c / "example-robot-data" / "robots").is_dir():
            return c.resolve()
    return None


def robots_dir() -> Path | None:
    """``.../share/example-robot-data/robots`` or None."""
    s = find_share()
    return s / "example-robot-data" / "robots" if s else None


def locate(name: str) -> CorpusRobot:
    """Paths of robot ``name`` (KeyError if unknown, FileNotFoundError if not installed)."""
    share = find_share()
    if share is None:
        raise FileNotFoundError("example-robot-data is not installed: pip install example-robot-data")
    pkg, urdf, srdf = ROBOTS[name]
    base = share / "example-robot-data" / "robots" / pkg
    return CorpusRobot(name, base / urdf, (base / srdf) if srdf else None, share)


def all_urdfs() -> list[Path]:
    """Every ``*.urdf`` shipped by example-robot-data, sorted."""
    d = robots_dir()
    return sorted(d.glob("*/*/*.urdf")) if d else []
