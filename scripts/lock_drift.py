"""Print the installed packages whose versions differ from a pip lock file (``./dev test --latest``).

Usage: ``python scripts/lock_drift.py requirements.txt``. Exit code 0 always: drift is
information for whoever refreshes the lock, not a failure in itself.
"""

from __future__ import annotations

import re
import sys
from importlib import metadata

_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(?:\[[^\]]*\])?==([^\s;\\]+)\s*(?:;\s*([^\\]+?))?\s*\\?$")


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def locked_versions(text: str) -> dict[str, str]:
    """``{normalised name: version}`` of the pins in ``text`` whose markers hold here."""
    try:
        from packaging.markers import Marker
    except ImportError:  # pragma: no cover - packaging ships with every pip-built venv's tools
        Marker = None  # noqa: N806
    out: dict[str, str] = {}
    for line in text.splitlines():
        m = _PIN.match(line.strip())
        if not m:
            continue
        name, version, marker = m.groups()
        if marker and Marker is not None and not Marker(marker).evaluate():
            continue
        out[_norm(name)] = version
    return out


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        sys.stderr.write(__doc__ or "")
        return 2
    with open(argv[0], encoding="utf-8") as fh:
        locked = locked_versions(fh.read())
    installed = {_norm(d.metadata["Name"]): d.version for d in metadata.distributions()}
    rows = []
    for name in sorted(set(locked) | set(installed)):
        a, b = locked.get(name), installed.get(name)
        if a != b and name not in ("pip", "setuptools", "wheel", "setup-assist"):
            rows.append(f"  {name}: {a or '(not locked)'} -> {b or '(not installed)'}")
    sys.stdout.write(("\n".join(rows) if rows else "  none: the newest allowed versions are the locked ones") + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
