"""Readers of scene files: MoveIt's ``.scene`` text format and the YAML list (see
:mod:`setup_assist.runtime.scene` for both formats)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from setup_assist.errors import UsageError
from setup_assist.runtime.scene_base import KINDS, SceneObject, check_mesh, check_size, pose_matrix

# ---------------------------------------------------------------------------------------------
# .scene


class _Tokens:
    """Whitespace tokens with line numbers (the .scene reader is ``operator>>`` based)."""

    def __init__(self, text: str, path: str):
        self.path = path
        self.lines = text.splitlines()
        self.toks: list[tuple[str, int]] = []
        self.i = 0

    def fill_from(self, start_line: int) -> None:
        for ln in range(start_line, len(self.lines)):
            for t in self.lines[ln].split():
                self.toks.append((t, ln + 1))

    def next(self, what: str) -> tuple[str, int]:
        if self.i >= len(self.toks):
            last = self.toks[-1][1] if self.toks else len(self.lines)
            raise UsageError(f"unexpected end of .scene file while reading {what}", path=self.path, line=last)
        t = self.toks[self.i]
        self.i += 1
        return t

    def num(self, what: str) -> float:
        t, ln = self.next(what)
        try:
            return float(t)
        except ValueError:
            raise UsageError(f"expected a number for {what}, got {t!r}", path=self.path, line=ln) from None

    def count(self, what: str) -> int:
        t, ln = self.next(what)
        if not t.isdigit():
            raise UsageError(f"expected a count for {what}, got {t!r}", path=self.path, line=ln)
        return int(t)

    def pose(self, what: str) -> np.ndarray:
        xyz = [self.num(f"{what} position") for _ in range(3)]
        line = self.toks[self.i - 1][1]
        q = [self.num(f"{what} orientation") for _ in range(4)]
        try:
            return pose_matrix(xyz, q)
        except ValueError as e:
            if "quaternion" in str(e):
                line = self.toks[self.i - 1][1]
            raise UsageError(f"{what}: {e}", path=self.path, line=line) from None


def parse_scene_text(text: str, path: str = "<scene>") -> list[SceneObject]:
    """Parse MoveIt's ``.scene`` format (old and new variants) into scene objects.

    Raises:
        UsageError: malformed file (with the line).
    """
    lines = text.splitlines()
    if not lines:
        raise UsageError(".scene file is empty", path=path, line=1)
    # format detection as MoveIt does it: the line after the first '*' has a space in the new format
    new_format = False
    for k, ln in enumerate(lines[1:], start=1):
        if ln.startswith("*"):
            nxt = lines[k + 1].strip() if k + 1 < len(lines) else ""
            new_format = " " in nxt
            break
    tk = _Tokens(text, path)
    objects: list[SceneObject] = []
    # tokens after the name line; '*' lines carry the id as the rest of the line
    ln = 1
    while ln < len(lines):
        raw = lines[ln]
        s = raw.strip()
        if not s:
            ln += 1
            continue
        if s == ".":
            return objects
        if not s.startswith("*"):
            raise UsageError(f"expected '* object_id' or '.', got {s!r}", path=path, line=ln + 1)
        oid = s[1:].strip()
        if not oid:
            raise UsageError("object without an id", path=path, line=ln + 1)
        tk.toks, tk.i = [], 0
        tk.fill_from(ln + 1)
        obj_pose = tk.pose(f"object '{oid}' pose") if new_format else np.eye(4)
        n = tk.count(f"object '{oid}' shape count")
        for si in range(n):
            kind, kline = tk.next(f"object '{oid}' shape type")
            kind = kind.lower()
            name = oid if n == 1 else f"{oid}/{si}"
            verts = faces = None
            if kind in ("box", "sphere", "cylinder", "cone"):
                k = {"box": 3, "sphere": 1, "cylinder": 2, "cone": 2}[kind]
                size = tuple(tk.num(f"{kind} dimension") for _ in range(k))
                check_size(kind, size, f"object '{oid}'", path, kline)
                if kind == "cone":
                    kind = "cylinder"  # conservative: a cone fits inside the cylinder of its base
            elif kind == "mesh":
                nv = tk.count("mesh vertex count")
                nt = tk.count("mesh triangle count")
                verts = np.array([[tk.num("mesh vertex") for _ in range(3)] for _ in range(nv)], dtype=float).reshape(
                    -1, 3
                )
                tri = np.array([[tk.num("mesh triangle") for _ in range(3)] for _ in range(nt)], dtype=float).reshape(
                    -1, 3
                )
                if not np.all(np.isfinite(tri)) or np.any(tri != np.round(tri)):
                    raise UsageError(f"object '{oid}': mesh triangles must be vertex indices", path=path, line=kline)
                faces = np.clip(tri, -1, nv).astype(np.int64)
                check_mesh(verts, f"object '{oid}'", path, kline)
                if nt == 0 or faces.min(initial=0) < 0 or faces.max(initial=0) >= nv:
                    raise UsageError(f"object '{oid}': mesh triangles index missing vertices", path=path, line=kline)
                size = ()
            elif kind == "plane":
                raise UsageError(
                    f"object '{oid}': planes are not supported by the bundled runtime", path=path, line=kline
                )
            else:
                raise UsageError(f"object '{oid}': unknown shape type '{kind}'", path=path, line=kline)
            shape_pose = tk.pose(f"object '{oid}' shape pose")
            for _ in range(4):
                tk.num("colour")
            objects.append(SceneObject(name, kind, size, obj_pose @ shape_pose, "", verts, faces))
        if new_format:
            for _ in range(tk.count(f"object '{oid}' subframe count")):
                tk.next("subframe name")
                tk.pose("subframe pose")
        # continue after the last consumed token's line
        ln = tk.toks[tk.i - 1][1] if tk.i else ln + 1
    raise UsageError(".scene file does not end with a '.' line", path=path, line=len(lines))


# ---------------------------------------------------------------------------------------------
# YAML


def _yaml_pose(v, where: str, path: str, line: int | None = None) -> np.ndarray:
    if v is None:
        return np.eye(4)
    try:
        if isinstance(v, dict):
            return pose_matrix(v.get("position", (0, 0, 0)), v.get("orientation", (0, 0, 0, 1)))
        v = [float(x) for x in v]
        if len(v) == 3:
            return pose_matrix(v, (0, 0, 0, 1))
        if len(v) == 7:
            return pose_matrix(v[:3], v[3:])
    except (TypeError, ValueError, OverflowError) as e:
        raise UsageError(f"{where}: bad pose ({e})", path=path, line=line) from None
    raise UsageError(f"{where}: pose must be [x, y, z] or [x, y, z, qx, qy, qz, qw]", path=path, line=line)


def _yaml_scale(v, where: str, path: str, line: int | None) -> np.ndarray:
    """``scale: s`` or ``scale: [x, y, z]`` as 3 positive finite numbers."""
    try:
        vals = [float(x) for x in (v if isinstance(v, (list, tuple)) else [v])]
    except (TypeError, ValueError, OverflowError):
        raise UsageError(f"{where}: scale must be a number or [x, y, z], got {v!r}", path=path, line=line) from None
    if len(vals) == 1:
        vals *= 3
    if len(vals) != 3 or not all(np.isfinite(vals)) or any(x == 0 for x in vals):
        raise UsageError(f"{where}: scale must be 1 or 3 finite, non-zero numbers, got {v!r}", path=path, line=line)
    return np.asarray(vals, dtype=float)


def _yaml_mesh(f: Path, where: str, path: str, line: int | None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of the mesh file ``f`` (capped read; STL/DAE/OBJ)."""
    from setup_assist.errors import ModelLoadError
    from setup_assist.model.meshes import load_mesh_file

    try:
        m = load_mesh_file(f, (1.0, 1.0, 1.0), source=path, line=line, element=where)
    except ModelLoadError as e:
        raise UsageError(e.message, path=path, line=line) from None
    if m is None:
        raise UsageError(f"{where}: mesh {f} holds no triangles", path=path, line=line)
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


def parse_scene_yaml(doc, path: str) -> list[SceneObject]:
    """Scene objects from a parsed YAML document (see the module docstring)."""
    data = doc.data
    if isinstance(data, dict):
        data = data.get("objects", data.get("collision_objects"))
    if not isinstance(data, list):
        raise UsageError("scene YAML must be a list of objects (or {objects: [...]})", path=path, line=1)
    out: list[SceneObject] = []
    base = Path(path).parent
    names: set[str] = set()
    for i, ent in enumerate(data):
        line = doc.line(i) if hasattr(doc, "line") else None
        if not isinstance(ent, dict):
            raise UsageError(f"scene object #{i + 1} must be a mapping", path=path, line=line)
        name = str(ent.get("name") or ent.get("id") or f"object{i + 1}")
        if name in names:
            raise UsageError(f"two scene objects are called '{name}'", path=path, line=line)
        names.add(name)
        kind = str(ent.get("type", ent.get("kind", ""))).lower()
        if kind not in KINDS:
            raise UsageError(
                f"scene object '{name}': type must be one of {', '.join(KINDS)}, got {kind!r}", path=path, line=line
            )
        pose = _yaml_pose(ent.get("pose"), f"scene object '{name}'", path, line)
        frame = str(ent.get("frame", ent.get("frame_id", "")) or "")
        verts = faces = None
        size: tuple[float, ...] = ()
        if kind == "mesh":
            mp = ent.get("mesh")
            if not isinstance(mp, str):
                raise UsageError(f"scene object '{name}': a mesh needs 'mesh: FILE'", path=path, line=line)
            f = Path(mp) if Path(mp).is_absolute() else base / mp
            where = f"scene object '{name}'"
            scale = _yaml_scale(ent.get("scale", 1.0), where, path, line)
            verts, faces = _yaml_mesh(f, where, path, line)
            with np.errstate(all="ignore"):
                verts = verts * scale
            if np.prod(np.sign(scale)) < 0:
                faces = faces[:, ::-1]
            check_mesh(verts, where, path, line)
        else:
            try:
                size = tuple(float(x) for x in (ent.get("size") or ent.get("dimensions") or ()))
            except (TypeError, ValueError, OverflowError):
                raise UsageError(
                    f"scene object '{name}': size must be a list of numbers", path=path, line=line
                ) from None
            check_size(kind, size, f"scene object '{name}'", path, line)
        attach = _yaml_attach(ent.get("attach"), f"scene object '{name}'", path, line)
        if attach is not None:
            if frame and frame != attach[0]:
                raise UsageError(
                    f"scene object '{name}': an attached object's pose is in its link's frame "
                    f"({attach[0]}); drop 'frame: {frame}'",
                    path=path,
                    line=line,
                )
            frame = attach[0]
        out.append(SceneObject(name, kind, size, pose, frame, verts, faces, attach))
    return out


def _yaml_attach(v, where: str, path: str, line: int | None) -> tuple[str, tuple[str, ...] | None] | None:
    """``attach: LINK`` or ``attach: {link: LINK, touch_links: [...]}`` as ``(link, touch or None)``."""
    if v is None:
        return None
    if isinstance(v, str):
        v = {"link": v}
    if not isinstance(v, dict):
        raise UsageError(f"{where}: attach must be a link name or {{link: L, touch_links: [...]}}", path=path, line=line)
    unknown = sorted(set(map(str, v)) - {"link", "touch_links"})
    if unknown:
        raise UsageError(f"{where}: unknown attach key(s) {', '.join(unknown)} (link, touch_links)", path=path, line=line)
    link = v.get("link")
    if not isinstance(link, str) or not link.strip():
        raise UsageError(f"{where}: attach needs 'link: LINK' (the robot link it is attached to)", path=path, line=line)
    touch = v.get("touch_links")
    if touch is None:
        return link.strip(), None
    if isinstance(touch, str):
        touch = [touch]
    if not isinstance(touch, list) or not all(isinstance(t, str) and t.strip() for t in touch):
        raise UsageError(f"{where}: touch_links must be a list of link names", path=path, line=line)
    return link.strip(), tuple(t.strip() for t in touch)
