"""``setup-assist batch``: generate, validate, audit and report a whole fleet of robots.

* :func:`load_manifest` → :class:`Manifest` (robots, defaults, stages; errors with file:line).
* :func:`run_batch` → one :class:`RobotResult` per robot; writes ``OUT/summary.json``,
  ``OUT/junit.xml``, ``OUT/index.html`` and each robot's outputs under ``OUT/<name>/``.
"""

from setup_assist.batch.manifest import STAGES, Manifest, ManifestError, RobotEntry, load_manifest
from setup_assist.batch.run import BatchOptions, RobotResult, StageResult, fingerprint, run_batch

__all__ = [
    "STAGES",
    "BatchOptions",
    "Manifest",
    "ManifestError",
    "RobotEntry",
    "RobotResult",
    "StageResult",
    "fingerprint",
    "load_manifest",
    "run_batch",
]
