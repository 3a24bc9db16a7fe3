"""Vendoring: the expanded URDF and every mesh it uses, copied into the config package.

The copy is ``description/urdf/<robot>.urdf``; meshes go to ``description/meshes/<pkg>/<path in
pkg>`` (``<dir>/<file>`` for a mesh in no package), with an OBJ's ``mtllib`` and a DAE's images
beside them, and every mesh URI becomes ``package://<config package>/description/meshes/...``.
xacro's banner (which names the input file) is dropped, and any absolute path of a known package
is written as ``$(find pkg)`` (moveit_configs_utils runs every description through xacro); any
other machine path is refused.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path, PurePosixPath

from setup_assist.emit.descref import VENDOR_DIR, DescriptionRef, find_enclosing_package
from setup_assist.emit.inputs import UrdfRef
from setup_assist.errors import Diagnostic, UsageError
from setup_assist.model import PackageMap, RobotModel
from setup_assist.names import encoded_component
from setup_assist.readers import read_capped, read_text_lenient


def _mesh_dest(uri: str, path: Path, used: dict[str, Path], packages: PackageMap) -> str:
    """``description/meshes/<pkg>/<path in pkg>`` for a mesh inside a package, else ``.../<dir>/<file>``."""
    found = find_enclosing_package(path)
    if found is not None:
        rel = f"{packages.ros_name(found[1]) or found[0]}/{path.relative_to(found[1]).as_posix()}"
    elif uri.startswith("package://"):
        rel = uri[len("package://") :].lstrip("/")
    else:
        rel = f"{path.parent.name or 'mesh'}/{path.name}"
    parts = [p for p in PurePosixPath(rel).parts if p not in ("", ".", "..")]
    dest = f"{VENDOR_DIR}/meshes/" + "/".join(parts or [path.name])
    if dest in used and used[dest] != path:
        h = hashlib.sha256(str(path).encode()).hexdigest()[:8]
        dest = f"{VENDOR_DIR}/meshes/{h}/{path.name}"
    used[dest] = path
    return dest


def _companions(path: Path) -> list[Path]:
    """Files a mesh file refers to by relative path: an OBJ's ``mtllib``, a DAE's images."""
    text = (read_text_lenient(path, "mesh") or "") if path.suffix.lower() in (".obj", ".dae") else ""
    if path.suffix.lower() == ".obj":
        names = re.findall(r"^\s*mtllib\s+(\S+)", text, re.M)
    else:
        names = re.findall(r"<init_from>\s*([^<\s]+)\s*</init_from>", text)
    out = []
    for n in names:
        if "://" in n or n.startswith("/"):
            continue
        c = (path.parent / n).resolve()
        if c.is_file() and c.is_relative_to(path.parent.resolve()):
            out.append(c)
    return out


def vendor_description(model: RobotModel, package_name: str, packages: PackageMap) -> DescriptionRef:
    """Copy the expanded URDF and every mesh it uses into the package (see the module docstring)."""
    from lxml import etree

    if not package_name:
        raise UsageError("vendoring the description needs the config package's name")
    resolved = {m.uri: Path(m.path) for m in model.resolved_meshes}
    from setup_assist.model.xmlsafe import parse_xml

    root = parse_xml(model.urdf_xml.encode("utf-8"), model.source_path).getroot()  # no entities, no network
    diags: list[Diagnostic] = []
    files: dict[str, str | bytes] = {}
    used: dict[str, Path] = {}
    dest_of: dict[Path, str] = {}
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename")
        if not uri:
            continue
        path = resolved.get(uri)
        if path is None:  # an unresolved visual mesh (a warning at load): MoveIt would not find it either
            vis = mesh.getparent().getparent() if mesh.getparent() is not None else None
            if vis is not None and vis.tag == "visual" and vis.getparent() is not None:
                vis.getparent().remove(vis)
                diags.append(
                    Diagnostic("warning", "vendor-visual-dropped", f"visual mesh {uri} not found: left out of the copy")
                )
            continue
        if path not in dest_of:
            dest_of[path] = _mesh_dest(uri, path, used, packages)
            for comp in _companions(path):
                cd = str(PurePosixPath(dest_of[path]).parent / comp.relative_to(path.parent.resolve()).as_posix())
                if cd not in files:
                    files[cd] = read_capped(comp, what="mesh companion file", kind="mesh")
        mesh.set("filename", f"package://{package_name}/{dest_of[path]}")
    for path, dest in dest_of.items():
        files[dest] = read_capped(path, what="mesh", kind="mesh")
    text = etree.tostring(root, encoding="unicode")
    text = _unabsolute(text, packages, Path(model.source_path).resolve())
    stem = encoded_component(model.name)  # a file name, whatever the robot is called
    rel = f"{VENDOR_DIR}/urdf/{stem}.urdf"
    out = {rel: '<?xml version="1.0" encoding="utf-8"?>\n' + text + ("" if text.endswith("\n") else "\n")}
    out.update(sorted(files.items()))
    deps = tuple(sorted(set(re.findall(r"\$\(find ([^)\s]+)\)", text)) - {package_name}))
    return DescriptionRef(UrdfRef(package_name, rel, (), depends=deps), out, tuple(diags))


_ABS_PATH_RE = re.compile(r"(?<![\w:/.$-])/(?:[\w.+-]+/)*[\w.+-]+")


def _unabsolute(text: str, packages: PackageMap, src: Path) -> str:
    """Write known packages' absolute directories as ``$(find pkg)``; drop comments naming the source.

    Raises:
        UsageError: an absolute path of this machine is left that no known package holds.
    """
    text = re.sub(r"<!--((?!-->).)*?autogenerated by xacro from((?!-->).)*-->\n?", "", text, flags=re.S)
    dirs: dict[str, str] = {}
    for d in sorted({*packages.known().values()}, key=str):
        name = packages.ros_name(d)
        if name:
            dirs.setdefault(str(d), name)
    found = find_enclosing_package(src)
    if found:
        dirs.setdefault(str(found[1]), packages.ros_name(found[1]) or found[0])
    for d in sorted(dirs, key=len, reverse=True):
        text = text.replace(d + "/", f"$(find {dirs[d]})/")
    left = sorted({m for m in _ABS_PATH_RE.findall(text) if len(m) > 1 and Path(m).exists()})
    if left:
        raise UsageError(
            f"{src}: the description holds absolute path(s) of this machine that no known ROS package holds "
            f"({', '.join(left[:3])}{' ...' if len(left) > 3 else ''}), so it cannot be copied into the package "
            "without them; pass --package-path NAME=DIR for the package they are in, or refer to the description "
            "where it is with --description-package NAME=DIR"
        )
    return text


def own_description_files(
    model: RobotModel, root: Path, urdf: UrdfRef, package_name: str, files: dict
) -> dict[str, bytes]:
    """Regenerating from a file inside the package (its own ``description/`` copy): that file and
    the meshes it uses there stay ours, as they are on disk, so they are never removed as
    "no longer generated"."""
    if urdf.package != package_name or Path(urdf.relative_path).is_absolute():
        return {}
    src = root / urdf.relative_path
    out: dict[str, bytes] = {urdf.relative_path: read_capped(src, what="URDF", kind="xml")} if src.is_file() else {}
    base = (root / "description").resolve()
    for m in model.resolved_meshes:
        p = Path(m.path).resolve()
        if p.is_relative_to(base) and p.is_file():
            rel = p.relative_to(root.resolve()).as_posix()
            if rel not in files:
                out[rel] = read_capped(p, what="mesh", kind="mesh")
    return out
