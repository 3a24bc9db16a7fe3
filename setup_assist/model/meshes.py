"""Mesh URI resolution (``package://``, ``file://``, relative) and mesh loading."""

from __future__ import annotations

import hashlib
import logging
import os
import re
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
#: Largest coordinate of a scaled collision mesh [m]: beyond it the scale is a mistake (URDF
#: units are metres) and the geometry libraries overflow.
MAX_EXTENT = 1e5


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
    special = []
    for c in cands:
        log.debug("mesh %s: trying %s", uri, c)
        if c.is_file():
            return c.resolve()
        if c.exists():
            special.append(c)
    reason = None
    if special:
        reason = f"{special[0]} exists but is not a regular file (a directory, FIFO or device)"
    if uri.startswith("package://"):
        pkg = uri[len("package://") :].lstrip("/").partition("/")[0]
        if packages.find(pkg) is None:
            reason = f"package '{pkg}' is unknown; searched {', '.join(packages.searched(pkg)) or 'no roots'}"
    raise MeshResolutionError(uri, tuple(str(c) for c in cands), path=source, line=line, element=element, reason=reason)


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
        mesh = load_mesh_file(path, scale, source=source, line=line, element=element)
        self._cache[key] = mesh
        return mesh


def load_mesh_file(
    path: Path,
    scale: tuple[float, float, float],
    *,
    source: str | None = None,
    line: int | None = None,
    element: str | None = None,
) -> MeshData | None:
    """Read the STL/DAE/OBJ file ``path`` (capped, see :mod:`setup_assist.readers`), scale it.

    Returns None for a mesh without triangles.

    Raises:
        MeshLoadError: unreadable, too large, not a mesh, NaN/inf vertices, or the scaled mesh
            reaches beyond :data:`MAX_EXTENT`.
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_capped

    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshLoadError(
            str(path), f"unsupported file type '{path.suffix}'", path=source, line=line, element=element
        )
    try:
        data = read_capped(path, what="mesh", kind="mesh")
    except SetupAssistError as e:
        raise MeshLoadError(str(path), e.message, path=source, line=line, element=element) from None
    if not data:
        raise MeshLoadError(str(path), "the file is empty", path=source, line=line, element=element)
    problem = _format_problem(suffix, data)
    if problem:
        raise MeshLoadError(str(path), problem, path=source, line=line, element=element)
    digest = hashlib.sha256(data).hexdigest()
    if suffix == ".stl":
        try:
            v, f = read_stl(data)
        except ValueError as e:
            raise MeshLoadError(str(path), str(e), path=source, line=line, element=element) from e
    else:
        v, f = _load_with_trimesh(path, data, suffix, source=source, line=line, element=element)
    if v.size == 0 or f.size == 0:
        return None
    if not np.all(np.isfinite(v)):
        raise MeshLoadError(str(path), "vertices contain NaN or inf", path=source, line=line, element=element)
    s = np.asarray(scale, dtype=np.float64)
    with np.errstate(all="ignore"):
        v = v * s
        reach = float(np.abs(v).max())
    if not np.isfinite(reach) or reach > MAX_EXTENT:
        raise MeshLoadError(
            str(path),
            f"with scale {' '.join(f'{x:g}' for x in scale)} the mesh reaches {reach:g} m from its origin, beyond "
            f"the {MAX_EXTENT:g} m limit; check the scale (URDF units are metres)",
            path=source,
            line=line,
            element=element,
        )
    if np.prod(np.sign(s)) < 0:  # a mirroring scale flips the winding: restore outward normals
        f = f[:, ::-1]
    return MeshData(vertices=frozen_array(v), faces=frozen_array(f, np.int64), path=str(path), sha256=digest)


def _load_with_trimesh(
    path: Path, data: bytes, suffix: str, *, source: str | None, line: int | None, element: str | None
) -> tuple[np.ndarray, np.ndarray]:
    import io

    import trimesh

    try:  # from the bytes already read (capped): trimesh never opens the file itself
        loaded = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh", process=True)
    except Exception as e:  # noqa: BLE001 - trimesh raises many types for corrupt files
        raise MeshLoadError(
            str(path), f"{type(e).__name__}: {e}".strip(), path=source, line=line, element=element
        ) from e
    if isinstance(loaded, list) or not hasattr(loaded, "vertices"):
        raise MeshLoadError(str(path), "not a triangle mesh", path=source, line=line, element=element)
    return np.asarray(loaded.vertices, dtype=np.float64), np.asarray(loaded.faces, dtype=np.int64)


_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])
_ASCII_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")


def read_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Read a binary or ASCII STL into merged vertices ``(n, 3) float64`` and faces ``(m, 3) int64``.

    Corners equal to 8 decimals are merged into one vertex (first occurrence kept, in order of
    appearance), as trimesh does on load; no faces are removed. Numpy only, so collision work on STL robots
    does not pay for importing trimesh.

    Raises:
        ValueError: the data is not a well-formed STL.
    """
    corners: np.ndarray
    if len(data) >= 84 and len(data) == 84 + 50 * struct.unpack_from("<I", data, 80)[0]:
        n = struct.unpack_from("<I", data, 80)[0]
        rec = np.frombuffer(data, dtype=_STL_RECORD, count=n, offset=84)
        corners = rec["v"].reshape(-1, 3).astype(np.float64)
    elif data.lstrip()[:5].lower() == b"solid":
        found = _ASCII_VERTEX.findall(data)
        if len(found) % 3:
            raise ValueError(f"ASCII STL has {len(found)} vertices, not a multiple of 3")
        try:
            corners = np.array(found, dtype=np.float64).reshape(-1, 3)
        except ValueError:
            raise ValueError("ASCII STL has a vertex that is not three numbers") from None
    else:
        raise ValueError("not an STL file")
    if len(corners) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    # merge corners equal to 8 decimals (trimesh's tol.merge = 1e-8), keeping the first one
    keys = np.round(corners * 1e8)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # vertices in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return corners[first[order]], rank[inverse.reshape(-1)].reshape(-1, 3).astype(np.int64)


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
