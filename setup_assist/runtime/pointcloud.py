"""Point clouds from files: PLY and PCD, ASCII and binary, read defensively.

What a depth camera publishes as a ``sensor_msgs/PointCloud2`` is, offline, a file. The two formats
every tool writes are read here:

- **PLY** (``format ascii 1.0``, ``binary_little_endian 1.0``, ``binary_big_endian 1.0``): the
  ``x``, ``y``, ``z`` properties of the ``vertex`` element (any numeric type; other properties and
  elements are skipped). PLY has no sensor pose.
- **PCD** (PCL's ``.pcd``, ``DATA ascii`` or ``DATA binary``): the ``x``, ``y``, ``z`` fields;
  ``WIDTH``/``HEIGHT`` give an organized cloud's grid (used by ``point_subsample``, which MoveIt
  applies to rows and columns), ``VIEWPOINT tx ty tz qw qx qy qz`` the sensor's pose.
  ``DATA binary_compressed`` (LZF) is refused with a hint to convert the file.

Points are returned in the file's frame (the sensor's frame); NaN points (no return) are kept, as
MoveIt keeps them in the message and skips them when it builds the map.

Files are untrusted input: the size is capped before reading (the ``mesh`` cap of
:mod:`setup_assist.readers`), the header is bounded, the point count is capped
(:data:`MAX_POINTS`) and checked against the bytes present, and every malformed file is a
:class:`~setup_assist.errors.UsageError` naming the file and the line (ASCII) or byte offset
(binary) of the problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from setup_assist.errors import UsageError
from setup_assist.readers import read_capped
from setup_assist.runtime.scene import pose_matrix

#: Most points accepted in one cloud (a 1280x720 camera gives 0.9 M).
MAX_POINTS = 20_000_000
#: Most header lines before ``end_header`` (PLY) / ``DATA`` (PCD).
MAX_HEADER_LINES = 1000

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8",
              ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("U", 8): "u8"}  # fmt: skip


@dataclass(frozen=True)
class PointCloud:
    """A cloud read from a file.

    Attributes:
        points: ``(n, 3) float64`` in the file's (sensor's) frame [m]; NaN rows are "no return".
        width: Points per row (``n`` for an unorganized cloud).
        height: Rows (1 for an unorganized cloud).
        viewpoint: ``(4, 4)`` sensor pose from a PCD ``VIEWPOINT`` line, or None.
        path: The file.
        format: ``ply-ascii``, ``ply-binary_little_endian``, ``pcd-ascii``, ``pcd-binary``, ...
    """

    points: np.ndarray
    width: int
    height: int
    viewpoint: np.ndarray | None
    path: str
    format: str

    def subsampled(self, step: int) -> np.ndarray:
        """Points kept by MoveIt's ``point_subsample``: every ``step``-th row and column."""
        if step <= 1:
            return self.points
        grid = self.points.reshape(self.height, self.width, 3)
        return grid[::step, ::step].reshape(-1, 3)


def read_pointcloud(path: str | Path) -> PointCloud:
    """Read a ``.ply`` or ``.pcd`` file (chosen by the file's first bytes, else its suffix).

    Raises:
        UsageError: missing, too large, unknown format, or malformed (with line / byte offset).
    """
    p = Path(path)
    data = read_capped(p, what="point cloud file", kind="mesh", error=UsageError, named=True)
    head = data[:4]
    if head.startswith(b"ply"):
        return _read_ply(data, str(p))
    if p.suffix.lower() == ".pcd" or data.lstrip()[:1] == b"#" or data.lstrip()[:7] in (b"VERSION", b"FIELDS "):
        return _read_pcd(data, str(p))
    raise UsageError(
        "not a point cloud file this tool reads: expected a PLY file (starting with 'ply') or a PCD file "
        "(PCL's .pcd with VERSION/FIELDS/.../DATA header lines)",
        path=p,
    )


def _err(path: str, msg: str, line: int | None = None, offset: int | None = None) -> UsageError:
    if offset is not None:
        msg = f"byte offset {offset}: {msg}"
    return UsageError(msg, path=path, line=line)


def _header(data: bytes, path: str, end) -> tuple[list[tuple[int, str]], int]:
    """``([(line_no, text)], body_offset)``; ``end(text)`` is True on the last header line."""
    lines: list[tuple[int, str]] = []
    pos = 0
    for no in range(1, MAX_HEADER_LINES + 1):
        nl = data.find(b"\n", pos)
        if nl < 0:
            raise _err(path, "the header never ends (no end_header / DATA line before the end of the file)", no)
        raw = data[pos:nl]
        try:
            text = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise _err(path, "the header has non-ASCII bytes", no) from None
        lines.append((no, text))
        pos = nl + 1
        if end(text):
            return lines, pos
    raise _err(path, f"the header is longer than {MAX_HEADER_LINES} lines", MAX_HEADER_LINES)


def _count(path: str, no: int, text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise _err(path, f"expected a point count, got {text!r}", no) from None
    if n < 0:
        raise _err(path, f"negative point count {n}", no)
    if n > MAX_POINTS:
        raise _err(path, f"{n} points is more than the {MAX_POINTS} accepted; subsample the cloud first", no)
    return n


# ---------------------------------------------------------------------------------------------- PLY
def _read_ply(data: bytes, path: str) -> PointCloud:
    lines, body = _header(data, path, lambda t: t == "end_header")
    fmt = None
    elements: list[list] = []  # [name, count, [(prop, dtype | ("list", count_dtype, item_dtype))], line]
    for no, text in lines[1:]:
        parts = text.split()
        if not parts or parts[0] in ("comment", "obj_info", "end_header"):
            continue
        key = parts[0]
        if key == "format":
            if len(parts) != 3 or parts[1] not in ("ascii", "binary_little_endian", "binary_big_endian") or parts[2] != "1.0":
                raise _err(path, f"unknown PLY format line {text!r} (ascii, binary_little_endian, binary_big_endian)", no)
            fmt = parts[1]
        elif key == "element":
            if len(parts) != 3:
                raise _err(path, f"malformed element line {text!r} (element NAME COUNT)", no)
            elements.append([parts[1], _count(path, no, parts[2]), [], no])
        elif key == "property":
            if not elements:
                raise _err(path, "a property before any element", no)
            if len(parts) == 5 and parts[1] == "list":
                if parts[2] not in _PLY_TYPES or parts[3] not in _PLY_TYPES:
                    raise _err(path, f"unknown PLY type in {text!r}", no)
                elements[-1][2].append((parts[4], ("list", _PLY_TYPES[parts[2]], _PLY_TYPES[parts[3]])))
            elif len(parts) == 3 and parts[1] in _PLY_TYPES:
                elements[-1][2].append((parts[2], _PLY_TYPES[parts[1]]))
            else:
                raise _err(path, f"malformed property line {text!r}", no)
        else:
            raise _err(path, f"unknown PLY header keyword {key!r}", no)
    if fmt is None:
        raise _err(path, "the PLY header has no 'format' line", 2)
    vi = next((i for i, e in enumerate(elements) if e[0] == "vertex"), None)
    if vi is None:
        raise _err(path, "the PLY file has no 'vertex' element", lines[-1][0])
    name, n, props, eline = elements[vi]
    names = [pn for pn, _ in props]
    for axis in "xyz":
        if axis not in names:
            raise _err(path, f"the vertex element has no '{axis}' property", eline)
    if any(isinstance(t, tuple) for _, t in props):
        raise _err(path, "the vertex element has a list property; only scalar vertex properties are read", eline)
    if fmt == "ascii":
        pts = _ply_ascii(data, body, path, elements, vi, len(lines) + 1)
    else:
        pts = _ply_binary(data, body, path, elements, vi, "<" if fmt == "binary_little_endian" else ">")
    return PointCloud(pts, len(pts), 1, None, path, f"ply-{fmt}")


def _ply_ascii(data: bytes, body: int, path: str, elements, vi: int, first_line: int) -> np.ndarray:
    text_lines = data[body:].split(b"\n")
    skip = sum(e[1] for e in elements[:vi])
    _, n, props, _ = elements[vi]
    rows = text_lines[skip : skip + n]
    if len(rows) < n or (n and not rows[-1].strip()):
        got = len([r for r in rows if r.strip()])
        raise _err(path, f"the vertex element declares {n} vertices, the file has {got}", first_line + skip + got)
    order = [next(k for k, (pn, _) in enumerate(props) if pn == a) for a in "xyz"]
    return _ascii_table(rows, len(props), order, path, first_line + skip)


def _ply_binary(data: bytes, body: int, path: str, elements, vi: int, endian: str) -> np.ndarray:
    off = body
    for name, n, props, line in elements[:vi]:
        if any(isinstance(t, tuple) for _, t in props):
            raise _err(path, f"element '{name}' (before 'vertex') has a list property; cannot skip it in a binary file", line)
        off += n * sum(np.dtype(t).itemsize for _, t in props)
    _, n, props, _ = elements[vi]
    dt = np.dtype([(pn, endian + t) for pn, t in props])
    arr = _records(data, dt, n, off, path, "vertices")
    return np.stack([arr[a].astype(np.float64) for a in "xyz"], axis=1)


def _records(data: bytes, dt: np.dtype, n: int, off: int, path: str, what: str) -> np.ndarray:
    """``n`` binary records of ``dt`` at byte ``off`` of ``data``; a clear error when the file ends first."""
    need = n * dt.itemsize
    if off + need > len(data):
        have = max(0, (len(data) - off) // dt.itemsize)
        raise _err(path, f"truncated: {n} {what} of {dt.itemsize} bytes need {need} bytes here, the file has "
                   f"{len(data) - off} ({have} whole {what})", offset=off)
    return np.frombuffer(data, dtype=dt, count=n, offset=off)


def _ascii_table(rows: list[bytes], ncols: int, order: list[int], path: str, first_line: int) -> np.ndarray:
    """``rows`` of ``ncols`` numbers each → the ``order`` columns as ``(n, 3) float64``."""
    flat = b" ".join(rows).split()
    if len(flat) == len(rows) * ncols:
        try:
            table = np.array(flat, dtype=np.float64).reshape(len(rows), ncols)
            return np.ascontiguousarray(table[:, order])
        except ValueError:
            pass
    for k, r in enumerate(rows):  # the error path: find the first bad line
        toks = r.split()
        if len(toks) != ncols:
            raise _err(path, f"expected {ncols} values on this line, got {len(toks)}", first_line + k)
        for t in toks:
            try:
                float(t)
            except ValueError:
                raise _err(path, f"not a number: {t.decode('ascii', 'replace')!r}", first_line + k) from None
    raise _err(path, "malformed point data", first_line)  # pragma: no cover - one of the above fires


# ---------------------------------------------------------------------------------------------- PCD
def _read_pcd(data: bytes, path: str) -> PointCloud:
    lines, body = _header(data, path, lambda t: t.startswith("DATA"))
    h: dict[str, tuple[int, list[str]]] = {}
    for no, text in lines:
        if not text or text.startswith("#"):
            continue
        key, *vals = text.split()
        if key not in ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"):
            raise _err(path, f"unknown PCD header keyword {key!r}", no)
        h[key] = (no, vals)
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "DATA"):
        if key not in h:
            raise _err(path, f"the PCD header has no {key} line", lines[-1][0])
    fno, fields = h["FIELDS"]
    nf = len(fields)
    sizes, types = h["SIZE"][1], h["TYPE"][1]
    counts = h.get("COUNT", (fno, ["1"] * nf))[1]
    for key, vals in (("SIZE", sizes), ("TYPE", types), ("COUNT", counts)):
        if len(vals) != nf:
            raise _err(path, f"{key} has {len(vals)} entries for {nf} FIELDS", h.get(key, (fno,))[0])
    for axis in "xyz":
        if axis not in fields:
            raise _err(path, f"FIELDS has no '{axis}'", fno)
    try:
        sizes_i, counts_i = [int(s) for s in sizes], [int(c) for c in counts]
    except ValueError:
        raise _err(path, "SIZE and COUNT must be integers", h["SIZE"][0]) from None
    dts = []
    for f, s, t, c in zip(fields, sizes_i, types, counts_i):
        dt = _PCD_TYPES.get((t, s))
        if dt is None or c < 1 or c > 1 << 16:
            raise _err(path, f"field '{f}': unsupported TYPE {t} / SIZE {s} / COUNT {c}", h["TYPE"][0])
        dts.append((f, dt, c))
    wno, wv = h["WIDTH"]
    width = _count(path, wno, wv[0] if len(wv) == 1 else " ".join(wv))
    hno, hv = h.get("HEIGHT", (wno, ["1"]))
    height = _count(path, hno, hv[0] if len(hv) == 1 else " ".join(hv))
    n = width * height
    if n > MAX_POINTS:
        raise _err(path, f"WIDTH x HEIGHT = {n} points is more than the {MAX_POINTS} accepted", hno)
    if "POINTS" in h:
        pno, pv = h["POINTS"]
        np_ = _count(path, pno, pv[0] if len(pv) == 1 else " ".join(pv))
        if np_ != n:
            raise _err(path, f"POINTS {np_} does not match WIDTH x HEIGHT = {n}", pno)
    viewpoint = None
    if "VIEWPOINT" in h:
        vno, vv = h["VIEWPOINT"]
        try:
            tx, ty, tz, qw, qx, qy, qz = (float(v) for v in vv)
        except ValueError:
            raise _err(path, "VIEWPOINT needs 7 numbers: tx ty tz qw qx qy qz", vno) from None
        try:
            viewpoint = pose_matrix((tx, ty, tz), (qx, qy, qz, qw))
        except ValueError as e:
            raise _err(path, f"VIEWPOINT: {e}", vno) from None
    dno, dv = h["DATA"]
    kind = dv[0] if dv else ""
    if kind == "binary_compressed":
        raise _err(path, "DATA binary_compressed (LZF) is not read; convert the file with PCL's "
                   "`pcl_convert_pcd_ascii_binary IN OUT 1` (binary) or 0 (ascii)", dno)
    if kind == "ascii":
        ncols = sum(c for _, _, c in dts)
        starts = np.cumsum([0] + [c for _, _, c in dts])[:-1]
        order = [int(starts[fields.index(a)]) for a in "xyz"]
        rows = [r for r in data[body:].split(b"\n") if r.strip()]
        if len(rows) < n:
            raise _err(path, f"the header declares {n} points, the file has {len(rows)} data lines",
                       dno + len(rows) + 1)
        pts = _ascii_table(rows[:n], ncols, order, path, dno + 1)
    elif kind == "binary":
        dt = np.dtype([(f, "<" + t, (c,)) if c > 1 else (f, "<" + t) for f, t, c in dts])
        arr = _records(data, dt, n, body, path, "points")
        pts = np.stack([np.asarray(arr[a], dtype=np.float64).reshape(n, -1)[:, 0] for a in "xyz"], axis=1)
    else:
        raise _err(path, f"unknown DATA {kind!r} (ascii, binary)", dno)
    return PointCloud(pts, width, height, viewpoint, path, f"pcd-{kind}")


__all__ = ["MAX_POINTS", "PointCloud", "read_pointcloud"]
