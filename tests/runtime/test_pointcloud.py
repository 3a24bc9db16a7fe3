"""PLY and PCD readers: ASCII and binary, organized clouds, viewpoints, and malformed files."""

from __future__ import annotations

import numpy as np
import pytest

from setup_assist.errors import UsageError
from setup_assist.runtime.pointcloud import read_pointcloud

PTS = np.array([[0.1, 0.2, 0.3], [1.5, -2.25, 0.125], [np.nan, np.nan, np.nan], [-0.5, 0.0, 3.0]])


def _ply_ascii(pts, extra_first=False) -> str:
    head = ["ply", "format ascii 1.0", "comment made by a test"]
    body = []
    if extra_first:
        head += ["element camera 1", "property float fx"]
        body.append("525.0")
    head += [f"element vertex {len(pts)}", "property float x", "property float y", "property float z",
             "property uchar red", "element face 0", "property list uchar int vertex_indices", "end_header"]
    body += [f"{x} {y} {z} 255" for x, y, z in pts]
    return "\n".join(head + body) + "\n"


def _ply_binary(pts, endian="<") -> bytes:
    name = "binary_little_endian" if endian == "<" else "binary_big_endian"
    head = (f"ply\nformat {name} 1.0\nelement vertex {len(pts)}\nproperty double x\nproperty float y\n"
            "property uchar flag\nproperty float z\nend_header\n").encode()
    dt = np.dtype([("x", endian + "f8"), ("y", endian + "f4"), ("flag", "u1"), ("z", endian + "f4")])
    arr = np.zeros(len(pts), dtype=dt)
    arr["x"], arr["y"], arr["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
    return head + arr.tobytes()


def _pcd_header(n, kind, width=None, height=1, viewpoint="0 0 0 1 0 0 0", fields="x y z rgb", sizes="4 4 4 4",
                types="F F F F", counts="1 1 1 1") -> str:
    width = n if width is None else width
    return (f"# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {sizes}\nTYPE {types}\n"
            f"COUNT {counts}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT {viewpoint}\nPOINTS {n}\nDATA {kind}\n")


def _same(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-7, equal_nan=True)


@pytest.mark.parametrize("extra_first", [False, True])
def test_ply_ascii(tmp_path, extra_first):
    p = tmp_path / "c.ply"
    p.write_text(_ply_ascii(PTS, extra_first))
    c = read_pointcloud(p)
    _same(c.points, PTS)
    assert (c.width, c.height, c.viewpoint, c.format) == (4, 1, None, "ply-ascii")


@pytest.mark.parametrize("endian", ["<", ">"])
def test_ply_binary(tmp_path, endian):
    p = tmp_path / "c.ply"
    p.write_bytes(_ply_binary(PTS, endian))
    c = read_pointcloud(p)
    _same(c.points, PTS.astype(np.float32))
    assert c.format.startswith("ply-binary")


def test_pcd_ascii_and_viewpoint(tmp_path):
    p = tmp_path / "c.pcd"
    rows = "\n".join(f"{x} {y} {z} 4.2108e+06" for x, y, z in PTS)
    p.write_text(_pcd_header(4, "ascii", viewpoint="1 2 3 0.7071068 0 0 0.7071068") + rows + "\n")
    c = read_pointcloud(p)
    _same(c.points, PTS)
    np.testing.assert_allclose(c.viewpoint[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(c.viewpoint[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-6)  # 90 deg about z


def test_pcd_binary_organized_and_subsample(tmp_path):
    grid = np.arange(4 * 6 * 3, dtype=np.float32).reshape(24, 3)
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("normal", "<f4", (3,))])
    arr = np.zeros(24, dtype=dt)
    arr["x"], arr["y"], arr["z"] = grid.T
    p = tmp_path / "c.pcd"
    p.write_bytes(_pcd_header(24, "binary", width=6, height=4, fields="x y z normal", sizes="4 4 4 4",
                              types="F F F F", counts="1 1 1 3").encode() + arr.tobytes())
    c = read_pointcloud(p)
    assert (c.width, c.height) == (6, 4)
    _same(c.points, grid)
    sub = c.subsampled(2)  # rows 0, 2 and columns 0, 2, 4: as MoveIt's point_subsample
    _same(sub, grid.reshape(4, 6, 3)[::2, ::2].reshape(-1, 3))
    assert len(sub) == 6


@pytest.mark.parametrize(
    "name, data, match, line",
    [
        ("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n",
         "declares 3 vertices, the file has 2", 10),
        ("b.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 one 1\n",
         "not a number: 'one'", 9),
        ("c.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
         "no 'z' property", 3),
        ("d.ply", "ply\nformat ascii 2.0\nend_header\n", "unknown PLY format", 2),
        ("e.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nend_header\n", "more than the", 3),
        ("f.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "header never ends", 5),
        ("g.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n", "POINTS 3 does not match", 7),
        ("h.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n0 0 0\n", "SIZE has 2 entries", 3),
        ("i.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n0 0 0\n1 1\n", "expected 3 values", 8),
        ("j.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compressed\n", "binary_compressed", 6),
        ("k.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nVIEWPOINT 0 0 0 0 0 0 0\nDATA ascii\n0 0 0\n", "zero length", 6),
        ("l.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nFOO 1\nDATA ascii\n", "unknown PCD header keyword 'FOO'", 6),
    ],
)
def test_malformed_text_files(tmp_path, name, data, match, line):
    p = tmp_path / name
    p.write_text(data)
    with pytest.raises(UsageError, match=match) as ei:
        read_pointcloud(p)
    assert ei.value.line == line and ei.value.path == str(p)
    assert f"{p}:{line}:" in str(ei.value)


def test_truncated_binary_files_name_the_byte_offset(tmp_path):
    full = _ply_binary(PTS)
    p = tmp_path / "t.ply"
    p.write_bytes(full[:-5])
    body = full.index(b"end_header\n") + len("end_header\n")
    with pytest.raises(UsageError, match=rf"byte offset {body}: truncated: 4 vertices .* \(3 whole vertices\)"):
        read_pointcloud(p)
    q = tmp_path / "t.pcd"
    head = _pcd_header(3, "binary").encode()
    q.write_bytes(head + b"\0" * 20)
    with pytest.raises(UsageError, match=rf"byte offset {len(head)}: truncated: 3 points of 16 bytes"):
        read_pointcloud(q)


def test_not_a_cloud_and_missing(tmp_path):
    p = tmp_path / "x.xyz"
    p.write_bytes(b"\x00\x01binary junk")
    with pytest.raises(UsageError, match="not a point cloud file"):
        read_pointcloud(p)
    with pytest.raises(UsageError, match="does not exist"):
        read_pointcloud(tmp_path / "nope.ply")
    h = tmp_path / "h.ply"
    h.write_bytes(b"ply\nformat ascii 1.0\ncomment \xff\xfe\nend_header\n")
    with pytest.raises(UsageError, match="non-ASCII") as ei:
        read_pointcloud(h)
    assert ei.value.line == 3
