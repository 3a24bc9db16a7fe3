"""Mesh URI resolution (``package://``, ``file://``, relative) and mesh loading."""

from __future__ import annotations

import hashlib
import logging
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from setup_assist.errors import MeshLoadError, MeshResolutionError
from setup_assist.model.packages import PackageMap
from setup_assist.model.types import MeshData, frozen_array

log = logging.getLogger(__name__)

MESH_SUFFIXES = (".stl", ".dae", ".obj")


def mesh_candidates(uri: str, base_dir: Path, packages: PackageMap) -> list[Path]:
    """All paths ``uri`` may refer to, most likely first.

    ``package://PKG/rest`` (also the ``package:///PKG`` typo) → the package's directory; then,
    as pybullet-style URDFs use ``package://meshes/...`` for a folder next to the URDF, the path
    relative to the URDF's directory. ``file://`` → an absolute path. Anything else is relative
    to the URDF's directory (or absolute).
    """
    uri = uri.strip()
    if uri.startswith("package://"):
        rest = unquote(uri[len("package://") :]).lstrip("/")
        pkg, _, sub = rest.partition("/")
        out: list[Path] = []
        d = packages.find(pkg)
        if d is not None:
            out.append(d / sub)
        out.append(base_dir / rest)
        out.append(base_dir.parent / rest)
        return out
    if uri.startswith("file://"):
        p = unquote(uri[len("file://") :])
        return [Path(p)] if p.startswith("/") else [base_dir / p]
    p = Path(unquote(uri))
    return [p] if p.is_absolute() else [base_dir / p]


def resolve_mesh_uri(
    uri: str,
    base_dir: Path,
    packages: PackageMap,
    *,
    source: str | None = None,
    line: int | None = None,
    element: str | None = None,
) -> Path:
    """Resolve a mesh ``filename`` to an existing file or raise with every place tried."""
    cands = mesh_candidates(uri, base_dir, packages)
    for c in cands:
        log.debug("mesh %s: trying %s", uri, c)
        if c.is_file():
            return c.resolve()
    reason = None
    if uri.startswith("package://"):
        pkg = uri[len("package://") :].lstrip("/").partition("/")[0]
        if packages.find(pkg) is None:
            reason = f"package '{pkg}' is unknown; searched {', '.join(packages.searched(pkg)) or 'no roots'}"
    raise MeshResolutionError(
        uri, tuple(str(c) for c in cands), path=source, line=line, element=element, reason=reason
    )


@dataclass
class MeshLoader:
    """Loads meshes once per (file, scale) for the duration of a model load."""

    _cache: dict[tuple[str, tuple[float, float, float]], MeshData | None] = field(default_factory=dict)

    def load(
        self,
        path: Path,
        scale: tuple[float, float, float],
        *,
        source: str | None = None,
        line: int | None = None,
        element: str | None = None,
    ) -> MeshData | None:
        """Return the mesh with scale applied, or None if it holds no triangles.

        Raises:
            MeshLoadError: the file is not a readable STL/DAE/OBJ mesh.
        """
        key = (str(path), scale)
        if key in self._cache:
            return self._cache[key]
        mesh = _load_mesh_file(path, scale, source=source, line=line, element=element)
        self._cache[key] = mesh
        return mesh


def _load_mesh_file(
    path: Path,
    scale: tuple[float, float, float],
    *,
    source: str | None,
    line: int | None,
    element: str | None,
) -> MeshData | None:
    import trimesh

    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshLoadError(str(path), f"unsupported file type '{path.suffix}'", path=source, line=line, element=element)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise MeshLoadError(str(path), e.strerror or str(e), path=source, line=line, element=element) from e
    if not data:
        raise MeshLoadError(str(path), "the file is empty", path=source, line=line, element=element)
    problem = _format_problem(suffix, data)
    if problem:
        raise MeshLoadError(str(path), problem, path=source, line=line, element=element)
    digest = hashlib.sha256(data).hexdigest()
    try:
        loaded = trimesh.load(str(path), file_type=suffix[1:], force="mesh", process=True)
    except Exception as e:  # noqa: BLE001 - trimesh raises many types for corrupt files
        raise MeshLoadError(
            str(path), f"{type(e).__name__}: {e}".strip(), path=source, line=line, element=element
        ) from e
    if isinstance(loaded, list) or not hasattr(loaded, "vertices"):
        raise MeshLoadError(str(path), "not a triangle mesh", path=source, line=line, element=element)
    v = np.asarray(loaded.vertices, dtype=np.float64)
    f = np.asarray(loaded.faces, dtype=np.int64)
    if v.size == 0 or f.size == 0:
        return None
    if not np.all(np.isfinite(v)):
        raise MeshLoadError(str(path), "vertices contain NaN or inf", path=source, line=line, element=element)
    s = np.asarray(scale, dtype=np.float64)
    v = v * s
    if np.prod(np.sign(s)) < 0:  # a mirroring scale flips the winding: restore outward normals
        f = f[:, ::-1]
    return MeshData(vertices=frozen_array(v), faces=frozen_array(f, np.int64), path=str(path), sha256=digest)


def _format_problem(suffix: str, data: bytes) -> str | None:
    """A reason why ``data`` is not a file of type ``suffix``, or None if it looks right."""
    if suffix == ".stl":
        if len(data) >= 84:
            (n,) = struct.unpack_from("<I", data, 80)
            if len(data) == 84 + 50 * n:
                return None  # binary STL
        if data.lstrip()[:5].lower() == b"solid":
            return None  # ASCII STL
        return "neither a binary STL (size does not match its triangle count) nor an ASCII STL ('solid ...')"
    if suffix == ".obj":
        head = data[: 1 << 20]
        if b"\x00" in head[:4096]:
            return "binary data in an OBJ (text) file"
        if not any(ln.lstrip().startswith((b"v ", b"f ")) for ln in head.splitlines()):
            return "no 'v' or 'f' records: not a Wavefront OBJ file"
        return None
    if suffix == ".dae" and b"<COLLADA" not in data[:4096] and b"<collada" not in data[:4096].lower():
        return "no <COLLADA> root element: not a COLLADA file"
    return None


def is_probably_mesh_path(p: str) -> bool:
    """Whether ``p`` ends with a supported mesh suffix (case-insensitive)."""
    return os.path.splitext(p)[1].lower() in MESH_SUFFIXES
