"""ROS package lookup without ROS: ``$(find pkg)`` and ``package://pkg/...``.

Packages are found, in order, from explicit ``NAME=DIR`` entries, then from search roots
scanned for ``package.xml`` (``--package-path DIR``, ``ROS_PACKAGE_PATH``), then from
``AMENT_PREFIX_PATH`` prefixes (``<prefix>/share/<name>``).

One package, two names: ``NAME=DIR`` where ``DIR/package.xml`` declares another name makes
the directory answer to both. The pip/cmeel install of example-robot-data is the case in
point: its meshes are ``package://example-robot-data/...`` and ROS's ament index registers it
as ``example-robot-data`` (``share/example-robot-data``), while its ``package.xml`` says
``example_robot_descriptions``. :meth:`PackageMap.ros_name` says which of the names ROS
itself resolves (here the ament index one), so a generated package refers to the directory by
that one, and our commands accept either.
"""

from __future__ import annotations

import logging
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import PackageNotFoundError, UsageError

log = logging.getLogger(__name__)

_NAME_RE = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
_MAX_SCAN_DEPTH = 6
_SKIP_DIRS = {".git", "__pycache__", "node_modules", ".venv", "build", "install", "log"}


def _package_name(package_xml: Path) -> str | None:
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_text_capped

    try:
        text = read_text_capped(package_xml, what="package.xml", kind="xml")
    except SetupAssistError:
        return None
    m = _NAME_RE.search(text)
    return m.group(1) if m else None


def scan_for_packages(root: Path, max_depth: int = _MAX_SCAN_DEPTH) -> dict[str, Path]:
    """Find ``package.xml`` files under ``root`` (not below a package); map name → dir."""
    found: dict[str, Path] = {}
    root = root.resolve()
    stack = [(root, 0)]
    while stack:
        d, depth = stack.pop()
        pxml = d / "package.xml"
        if pxml.is_file():
            name = _package_name(pxml)
            if name and name not in found:
                found[name] = d
            continue  # ROS does not look for packages inside packages
        if depth >= max_depth:
            continue
        try:
            children = sorted(p for p in d.iterdir() if p.is_dir() and p.name not in _SKIP_DIRS)
        except OSError:
            continue
        stack.extend((c, depth + 1) for c in reversed(children))
    return found


@dataclass(frozen=True)
class PackageMap:
    """Resolves ROS package names to directories.

    Attributes:
        explicit: ``{name: dir}`` given with ``--package-path NAME=DIR``; always wins.
        roots: Directories scanned (recursively) for ``package.xml``.
        ament_prefixes: Install prefixes; a package ``p`` is ``<prefix>/share/p``.
        aliases: ``{package.xml name: dir}`` of explicit dirs whose ``package.xml`` declares a
            name other than the one given (a name given explicitly wins over an alias).
    """

    explicit: Mapping[str, Path] = field(default_factory=dict)
    roots: tuple[Path, ...] = ()
    ament_prefixes: tuple[Path, ...] = ()
    aliases: Mapping[str, Path] = field(default_factory=dict)
    _scanned: dict[str, Path] = field(default_factory=dict, repr=False, compare=False)
    _scanned_roots: set = field(default_factory=set, repr=False, compare=False)

    @classmethod
    def from_options(
        cls,
        package_paths: Iterable[str] = (),
        *,
        extra_roots: Iterable[Path] = (),
        environ: Mapping[str, str] | None = None,
    ) -> PackageMap:
        """Build a map from CLI-style ``NAME=DIR`` / ``DIR`` strings and the environment.

        Args:
            package_paths: Each either ``NAME=DIR`` or a search root ``DIR``.
            extra_roots: More search roots (e.g. the description file's own package parent).
            environ: Environment to read ``ROS_PACKAGE_PATH``/``AMENT_PREFIX_PATH`` from.
        """
        env = os.environ if environ is None else environ
        explicit: dict[str, Path] = {}
        roots: list[Path] = []
        for spec in package_paths:
            if "=" in spec:
                name, _, d = spec.partition("=")
                p = Path(d).expanduser()
                if not name or not p.is_dir():
                    raise UsageError(f"--package-path {spec!r}: expected NAME=DIR with an existing DIR")
                explicit[name] = p.resolve()
            else:
                p = Path(spec).expanduser()
                if not p.is_dir():
                    raise UsageError(f"--package-path {spec!r}: not a directory")
                roots.append(p.resolve())
        roots.extend(Path(r).resolve() for r in extra_roots if Path(r).is_dir())
        for r in env.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if r and Path(r).is_dir():
                roots.append(Path(r).resolve())
        prefixes = tuple(
            Path(r).resolve() for r in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if r and Path(r).is_dir()
        )
        aliases: dict[str, Path] = {}
        for d in explicit.values():
            declared = _package_name(d / "package.xml")
            if declared and declared not in explicit:
                aliases.setdefault(declared, d)
        return cls(explicit=explicit, roots=tuple(dict.fromkeys(roots)), ament_prefixes=prefixes, aliases=aliases)

    def searched(self, name: str) -> tuple[str, ...]:
        """Every location consulted for ``name``, for error messages."""
        out = [f"{name}={p}" for n, p in self.explicit.items() if n == name]
        out += [f"{name}={p} (its package.xml name)" for n, p in self.aliases.items() if n == name]
        out += [str(r) for r in self.roots]
        out += [str(p / "share" / name) for p in self.ament_prefixes]
        return tuple(out)

    def _scan_roots(self) -> None:
        for r in self.roots:
            if r in self._scanned_roots:
                continue
            self._scanned_roots.add(r)
            for n, d in scan_for_packages(r).items():
                self._scanned.setdefault(n, d)
                log.debug("package %s -> %s (scanned under %s)", n, d, r)

    def find(self, name: str) -> Path | None:
        """Return the directory of package ``name``, or None."""
        if name in self.explicit:
            return self.explicit[name]
        if name in self.aliases:
            return self.aliases[name]
        for r in self.roots:  # install-space layout: share/<name>/package.xml (name may differ inside)
            d = r / name
            if (d / "package.xml").is_file():
                return d
            if r.name == name and (r / "package.xml").is_file():  # the root is that package's share dir
                return r
        self._scan_roots()
        if name in self._scanned:
            return self._scanned[name]
        for prefix in self.ament_prefixes:
            d = prefix / "share" / name
            if d.is_dir():
                return d
        return None

    def require(self, name: str, *, path: str | None = None, line: int | None = None) -> Path:
        """Like :meth:`find`, but raise :class:`PackageNotFoundError` listing what was searched."""
        d = self.find(name)
        if d is None:
            raise PackageNotFoundError(name, self.searched(name), path=path, line=line)
        return d

    def known(self) -> dict[str, Path]:
        """All packages this map can see (explicit and scanned)."""
        self._scan_roots()
        out = dict(self._scanned)
        out.update(self.aliases)
        out.update(self.explicit)
        return out

    def ros_name(self, package_dir: Path) -> str | None:
        """The name ROS resolves ``package_dir`` by (``$(find NAME)``, ``package://NAME``), or None.

        In order: an install space's ament index name (``<prefix>/share/NAME`` registered in
        ``share/ament_index/resource_index/packages/NAME``: what ``ros2 pkg prefix`` answers);
        else its ``package.xml`` name (a source package, which colcon installs under that name);
        else the name a ``NAME=DIR`` flag gives it.
        """
        d = Path(package_dir).resolve()
        share = d.parent
        if share.name == "share" and (share / "ament_index" / "resource_index" / "packages" / d.name).is_file():
            return d.name
        declared = _package_name(d / "package.xml")
        if declared:
            return declared
        for n, p in self.explicit.items():
            if p == d:
                return n
        return None


def enclosing_package_parent(path: Path) -> Path | None:
    """If ``path`` is inside a ROS package, return the directory holding that package.

    A description file under ``ws/src/my_description/urdf/robot.urdf`` makes ``ws/src``
    a search root, so ``package://my_description`` resolves with no flags.
    """
    for d in path.resolve().parents:
        if (d / "package.xml").is_file():
            return d.parent
    return None
