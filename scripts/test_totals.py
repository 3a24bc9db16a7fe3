"""Print the totals of pytest JUnit XML files as one closing line: ``total: N passed, N failed, N skipped``.

``./dev test`` runs the suite in parallel, then, when some are marked ``serial``, those in a second
pass; this adds the passes up, so the run ends with one line that counts every test. ``failed`` includes
errors (a fixture that failed). Files that do not exist (a pass that collected nothing) count 0.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def totals(paths: list[str]) -> dict[str, int]:
    """``{tests, failures, errors, skipped}`` summed over the ``<testsuite>`` elements of ``paths``."""
    out = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for p in paths:
        if not Path(p).is_file():
            continue
        root = ET.parse(p).getroot()
        suites = [root] if root.tag == "testsuite" else root.iter("testsuite")
        for s in suites:
            for k in out:
                out[k] += int(s.get(k, 0))
    return out


def main(argv: list[str]) -> int:
    t = totals(argv)
    failed = t["failures"] + t["errors"]
    passed = t["tests"] - failed - t["skipped"]
    sys.stdout.write(f"total: {passed} passed, {failed} failed, {t['skipped']} skipped\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
