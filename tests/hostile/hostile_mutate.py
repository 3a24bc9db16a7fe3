"""Seeded mutations of URDF and SRDF documents, for the fuzz test.

Each operator takes the parsed document (lxml), a ``numpy`` generator and the case directory
(some operators plant files there: flat or degenerate meshes, a FIFO) and changes the document
in place, or returns raw bytes for the byte-level operators. :func:`mutate` applies one to three
of them. Everything depends only on the seed, so a failing case can be replayed by its number.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np
from lxml import etree

#: Values that have broken readers before: extremes, non-numbers, huge integers, wrong counts.
NASTY_NUMBERS = (
    "0", "-0", "1e308", "-1e308", "1e154", "1e200", "1e-320", "1e-9", "nan", "inf", "-inf", "abc", "",
    "1" * 500, "-" + "9" * 400, "0x10", "1,5", "1e5", "-1e5", "1e7", "3 4", "1 2 3 4 5",
)  # fmt: skip
NASTY_NAMES = (
    "", " ", "a\nb", "../../escape", "/abs/x", "x/y", "é☃", "q\"uote", "a'b", "{brace}", "${x}", "$(find x)",
    "a" * 1100, "\t", "<", "&amp;",
)  # fmt: skip
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar", "bogus", "")


def _stl(tris: np.ndarray) -> bytes:
    tris = np.asarray(tris, dtype="<f4").reshape(-1, 3, 3)
    out = bytearray(b"\0" * 80 + struct.pack("<I", len(tris)))
    for t in tris:
        out += b"\0" * 12 + t.tobytes() + b"\0\0"
    return bytes(out)


def cube_stl(size: float = 1.0) -> bytes:
    """A closed cube of side ``size`` (12 triangles) as binary STL."""
    c = np.array([[x, y, z] for x in (0, size) for y in (0, size) for z in (0, size)], dtype=float)
    f = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
         [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]  # fmt: skip
    return _stl(c[np.array(f)])


#: Degenerate collision meshes planted next to the document.
DEGENERATE_MESHES = {
    "quad.stl": _stl([[[0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 0, 0], [1, 1, 0], [0, 1, 0]]]),
    "tri.stl": _stl([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]]),
    "colinear.stl": _stl([[[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 0], [3, 0, 0], [1, 0, 0]]]),
    "point.stl": _stl([[[1, 1, 1], [1, 1, 1], [1, 1, 1]]] * 2),
    "nan.stl": _stl([[[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], [[0, 0, 1], [1, 0, 0], [0, 1, 0]]]),
    "empty.stl": b"",
    "garbage.stl": bytes(range(256)) * 3,
}


def _elements(root: etree._Element) -> list[etree._Element]:
    return [e for e in root.iter() if isinstance(e.tag, str) and e is not root]


def _pick(rng: np.random.Generator, seq):
    return seq[int(rng.integers(len(seq)))] if len(seq) else None


def op_number(root, rng, case_dir):
    """Replace one numeric-looking attribute with a nasty value."""
    cands = [
        (e, k)
        for e in _elements(root)
        for k, v in e.attrib.items()
        if k in ("xyz", "rpy", "lower", "upper", "velocity", "effort", "size", "radius", "length", "scale",
                 "value", "multiplier", "offset", "soft_lower_limit", "soft_upper_limit")
        or (v[:1].isdigit() or v[:1] == "-")
    ]  # fmt: skip
    e_k = _pick(rng, cands)
    if e_k is not None:
        e, k = e_k
        e.set(k, _pick(rng, NASTY_NUMBERS))


def op_name(root, rng, case_dir):
    """Rename an element (and sometimes the robot) to a nasty name."""
    cands = [e for e in [root, *_elements(root)] if "name" in e.attrib or "link" in e.attrib]
    e = _pick(rng, cands)
    if e is not None:
        key = "name" if "name" in e.attrib else "link"
        e.set(key, _pick(rng, NASTY_NAMES))


def op_delete_attr(root, rng, case_dir):
    cands = [(e, k) for e in _elements(root) for k in e.attrib]
    e_k = _pick(rng, cands)
    if e_k is not None:
        del e_k[0].attrib[e_k[1]]


def op_delete_element(root, rng, case_dir):
    e = _pick(rng, _elements(root))
    if e is not None and e.getparent() is not None:
        e.getparent().remove(e)


def op_duplicate_element(root, rng, case_dir):
    from copy import deepcopy

    e = _pick(rng, _elements(root))
    if e is not None and e.getparent() is not None:
        e.getparent().append(deepcopy(e))


def op_joint_type(root, rng, case_dir):
    j = _pick(rng, root.findall(".//joint[@type]"))
    if j is not None:
        j.set("type", _pick(rng, JOINT_TYPES))


def op_reference(root, rng, case_dir):
    """Point a parent/child/link1/link2 reference at a link that does not exist (or itself)."""
    cands = [(e, k) for e in _elements(root) for k in ("link", "link1", "link2", "parent_link") if k in e.attrib]
    e_k = _pick(rng, cands)
    if e_k is not None:
        e, k = e_k
        e.set(k, "no_such_link" if rng.random() < 0.5 else (root.findtext(".//link") or e.get(k)))


def op_mesh(root, rng, case_dir):
    """Point a mesh at a degenerate mesh, a special file, a directory or nowhere; or scale it absurdly."""
    meshes = root.findall(".//collision//mesh") or root.findall(".//mesh")
    m = _pick(rng, meshes)
    if m is None:
        return
    r = rng.random()
    if r < 0.5:
        name = _pick(rng, sorted(DEGENERATE_MESHES))
        (case_dir / name).write_bytes(DEGENERATE_MESHES[name])
        m.set("filename", name)
    elif r < 0.7:
        fifo, zero = case_dir / "pipe.stl", case_dir / "zero.stl"
        if not fifo.exists() and hasattr(os, "mkfifo"):
            os.mkfifo(fifo)
        if not zero.is_symlink():
            zero.symlink_to("/dev/zero")
        choices = ["pipe.stl", "zero.stl", "/dev/zero", str(case_dir), "missing.stl", "file:///etc/passwd"]
        m.set("filename", _pick(rng, choices))
    else:
        m.set(
            "scale",
            _pick(rng, ["1e-9 1 1", "1e154 1e154 1e154", "1e-320 1 1", "1e200 1e200 1e200", "0 1 1", "-1 1 1", "1 1"]),
        )


def op_deep_nesting(root, rng, case_dir):
    """Nest an unknown element a few thousand levels deep (parsers must not recurse on it)."""
    e = _pick(rng, [root, *_elements(root)])
    cur = e
    for _ in range(int(rng.integers(20, 400))):  # lxml refuses beyond 256 levels
        cur = etree.SubElement(cur, "x")


TREE_OPS: tuple[Callable, ...] = (
    op_number, op_number, op_number, op_name, op_delete_attr, op_delete_element, op_duplicate_element,
    op_joint_type, op_reference, op_mesh, op_mesh, op_deep_nesting,
)  # fmt: skip


def byte_mutation(data: bytes, rng: np.random.Generator) -> bytes:
    """Truncate, flip bytes, insert invalid UTF-8 or NUL, or append junk."""
    r = rng.random()
    n = len(data)
    if r < 0.3:
        return data[: int(rng.integers(0, max(1, n)))]
    if r < 0.6:
        b = bytearray(data)
        for _ in range(int(rng.integers(1, 8))):
            b[int(rng.integers(n))] = int(rng.integers(256))
        return bytes(b)
    if r < 0.8:
        k = int(rng.integers(n))
        return (
            data[:k]
            + _pick(rng, [b"\xff\xfe", b"\x00", b"\xc3(", b"]]>", b"<!DOCTYPE r [<!ENTITY a 'x'>]>"])
            + data[k:]
        )
    return data + b"<junk/>" * int(rng.integers(1, 4))


def mutate(data: bytes, rng: np.random.Generator, case_dir: Path) -> bytes:
    """One to three mutations of the XML document ``data`` (tree-level, or bytes 1 time in 5)."""
    if rng.random() < 0.2:
        return byte_mutation(data, rng)
    root = etree.fromstring(data)
    for _ in range(int(rng.integers(1, 4))):
        _pick(rng, TREE_OPS)(root, rng, case_dir)
    return etree.tostring(root, xml_declaration=True, encoding="utf-8")
