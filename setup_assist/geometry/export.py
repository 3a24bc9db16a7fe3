"""Write a decomposition to a directory (STL pieces, collision URDF, manifest) and read it back.

Layout of ``DIR`` (``setup-assist decompose ROBOT -o DIR``)::

    DIR/decomposition.json            manifest: (link, element) -> piece files + fidelity report
    DIR/<robot>_collision.urdf        the URDF with every mesh <collision> replaced by its pieces
    DIR/meshes/<link>/<mesh>_c<i>_p<k>.stl   piece k of collision element i (binary STL)

Pieces are stored in the collision element's frame with scale applied, so the collision URDF
keeps each element's ``<origin>`` and drops ``scale``. Files are written atomically, pieces
first and the manifest last: a directory with a manifest is complete.
"""

from __future__ import annotations

import copy
import logging
import os
from pathlib import Path
from urllib.parse import unquote

import numpy as np
from lxml import etree

from setup_assist.fileio import (
    clean_stale_temps,
    dumps_json,
    output_lock,
    sha256_bytes,
    sha256_file,
    write_bytes_atomic,
    write_text_atomic,
)
from setup_assist.geometry.decompose import (
    DecomposeOptions,
    DecompositionResult,
    ElementReport,
    mesh_elements,
)
from setup_assist.geometry.errors import DecompositionError
from setup_assist.geometry.hull import ConvexPiece
from setup_assist.geometry.meshops import index_triangles
from setup_assist.model.types import CollisionElement, RobotModel, frozen_array
from setup_assist.names import encoded_component, is_within, relative_path_problem
from setup_assist.signals import deferred

log = logging.getLogger(__name__)

MANIFEST = "decomposition.json"
MANIFEST_FORMAT = "setup_assist.decomposition"
MANIFEST_VERSION = 1

_MARK = "_setup_assist_piece"
_STL_DTYPE = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
_STL_HEADER = b"setup_assist convex piece".ljust(80, b" ")


def safe_name(name: str) -> str:
    """A file-system-safe version of a link, mesh or robot name (:func:`setup_assist.names.encoded_component`)."""
    return encoded_component(name)


# ---- STL -----------------------------------------------------------------------------------
def stl_bytes(piece: ConvexPiece) -> bytes:
    """Binary STL of a piece (float32 corners, normals from the float32 corners)."""
    tris = np.asarray(piece.vertices, dtype=np.float32)[piece.faces]
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]).astype(np.float64)
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    rec = np.zeros(len(tris), dtype=_STL_DTYPE)
    rec["normal"] = n.astype(np.float32)
    rec["corners"] = tris
    return _STL_HEADER + np.uint32(len(tris)).tobytes() + rec.tobytes()


def read_stl_piece(path: str | Path) -> ConvexPiece:
    """Read a binary STL written by :func:`stl_bytes` (vertices numbered by first appearance).

    Raises:
        DecompositionError: not a binary STL of the expected size.
    """
    from setup_assist.readers import read_capped

    data = read_capped(path, what="piece file", kind="mesh", error=DecompositionError)
    if len(data) < 84:
        raise DecompositionError("piece file is too short to be a binary STL", path=path)
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    if len(data) != 84 + n * _STL_DTYPE.itemsize or n == 0:
        raise DecompositionError(f"piece file is not a binary STL of {n} triangles", path=path)
    rec = np.frombuffer(data[84:], dtype=_STL_DTYPE)
    v, f = index_triangles(rec["corners"].astype(np.float64))
    if not np.all(np.isfinite(v)):
        raise DecompositionError("piece file has NaN or inf vertices", path=path)
    return ConvexPiece(frozen_array(v), frozen_array(f, np.int64))


# ---- collision URDF --------------------------------------------------------------------------
def _match_collisions(xml_cols: list, elements: tuple[CollisionElement, ...]) -> list[tuple[object, CollisionElement]]:
    """Pair ``<collision>`` XML elements with the model's (empty meshes were dropped by the model)."""
    if len(xml_cols) == len(elements):
        return list(zip(xml_cols, elements))
    by_line: dict[int | None, object] = {}
    for x in xml_cols:
        g = x.find("geometry")
        shapes = [c for c in g if isinstance(c.tag, str)] if g is not None else []
        if shapes:
            by_line[shapes[0].sourceline] = x
    out = []
    for c in elements:
        x = by_line.get(c.source.line if c.source else None)
        if x is None:
            raise DecompositionError(f"{c.label}: cannot find its <collision> element in the URDF text")
        out.append((x, c))
    return out


def _is_relative(uri: str) -> bool:
    return "://" not in uri and not uri.startswith("/")


def collision_urdf(model: RobotModel, files: dict[tuple[str, int], list[str]], out_dir: str | Path) -> str:
    """The model's URDF with every mesh ``<collision>`` replaced by one ``<collision>`` per piece.

    Args:
        model: The robot (its ``urdf_xml`` is edited; visuals and primitives are kept).
        files: ``{(link, element index): [piece file path relative to out_dir]}``.
        out_dir: Where the URDF will be written: other relative mesh paths are re-based onto it.

    Returns:
        The URDF text.
    """
    from setup_assist.model.xmlsafe import parse_xml

    out_dir = Path(out_dir).resolve()
    base_dir = Path(model.source_path).resolve().parent
    tree = parse_xml(model.urdf_xml.encode("utf-8"), model.source_path)
    root = tree.getroot()
    resolved = {(m.link, m.uri): m.path for m in model.resolved_meshes}
    for link_el in root.findall("link"):
        name = link_el.get("name")
        if not name or not model.has_link(name):
            continue
        link = model.link(name)
        for xml_col, c in _match_collisions(link_el.findall("collision"), link.collisions):
            if c.kind != "mesh":
                continue
            parent = xml_col.getparent()  # type: ignore[attr-defined]
            pos = parent.index(xml_col)
            tail = xml_col.tail  # type: ignore[attr-defined]
            parent.remove(xml_col)
            paths = files[(name, c.index)]
            for k, rel in enumerate(paths):
                el = copy.deepcopy(xml_col)
                if el.get("name") and len(paths) > 1:
                    el.set("name", f"{el.get('name')}_{k}")
                geom = el.find("geometry")
                kids = list(geom)
                inner_tail = kids[-1].tail if kids else None
                for ch in kids:
                    geom.remove(ch)
                mesh = etree.SubElement(geom, "mesh", filename=rel)
                mesh.set(_MARK, "1")
                mesh.tail = inner_tail
                el.tail = tail
                parent.insert(pos + k, el)
    # other relative mesh paths (visuals, dropped empty meshes) must still resolve from out_dir
    for link_el in root.findall("link"):
        for m in link_el.iter("mesh"):
            uri = m.get("filename")
            if m.get(_MARK) is not None:
                del m.attrib[_MARK]
                continue
            if not uri:
                continue
            target = resolved.get((link_el.get("name"), uri))
            if _is_relative(uri):
                p = Path(target) if target else (base_dir / unquote(uri)).resolve()
                m.set("filename", os.path.relpath(p, out_dir))
            elif uri.startswith("package://") and target:
                rest = unquote(uri[len("package://") :]).lstrip("/")
                if Path(target) in ((base_dir / rest).resolve(), (base_dir.parent / rest).resolve()):
                    m.set("filename", os.path.relpath(target, out_dir))
    root.addprevious(
        etree.Comment(
            f" generated by setup-assist decompose from {_comment_safe(Path(model.source_path).name)}: every mesh collision "
            "element is replaced by its convex pieces (same origin, scale applied); visuals unchanged "
        )
    )
    return etree.tostring(tree, xml_declaration=True, encoding="utf-8").decode("utf-8") + "\n"


def _comment_safe(text: str) -> str:
    """``text`` without ``--`` (an XML comment cannot hold it: a file called ``arm--v2.urdf``)."""
    while "--" in text:
        text = text.replace("--", "- -")
    return text


# ---- directory -----------------------------------------------------------------------------
def write_decomposition(result: DecompositionResult, model: RobotModel, directory: str | Path) -> Path:
    """Write pieces, collision URDF and manifest into ``directory``; return the URDF's path.

    Piece files listed in an earlier manifest in ``directory`` that this run does not write
    are deleted when they still hold what we wrote (same SHA-256) and lie inside
    ``directory/meshes``; nothing else is. Holds :func:`~setup_assist.fileio.output_lock`.
    """
    out = Path(directory)
    with output_lock(out), deferred():  # a concurrent decompose waits; Ctrl-C waits for the manifest
        return _write_locked(result, model, out)


def _write_locked(result: DecompositionResult, model: RobotModel, out: Path) -> Path:
    old = _old_piece_files(out)
    files: dict[tuple[str, int], list[str]] = {}
    entries = []
    used_dirs: dict[str, str] = {}
    for c in mesh_elements(model):
        pieces = result.pieces[(c.link, c.index)]
        d = safe_name(c.link)
        while used_dirs.setdefault(d, c.link) != c.link:  # two links with the same safe name
            d += "_"
        stem = safe_name(Path(c.mesh_path or "mesh").stem)
        rels, recs = [], []
        for k, p in enumerate(pieces):
            rel = f"meshes/{d}/{stem}_c{c.index}_p{k}.stl"
            data = stl_bytes(p)
            clean_stale_temps((out / rel).parent, [Path(rel).name])
            write_bytes_atomic(out / rel, data, within=out)
            rels.append(rel)
            recs.append({"file": rel, "sha256": sha256_bytes(data), "vertices": len(p.vertices)})
        files[(c.link, c.index)] = rels
        r = result.report(c.link, c.index)
        entries.append(
            {
                "link": c.link,
                "index": c.index,
                "mesh_uri": c.mesh_uri,
                "mesh_sha256": c.mesh.sha256 if c.mesh else None,
                "scale": [float(s) for s in c.scale],
                "key": r.key,
                "pieces": recs,
                "report": r.to_dict(timing=False),
            }
        )
    urdf_name = f"{safe_name(model.name)}_collision.urdf"
    clean_stale_temps(out, [urdf_name, MANIFEST])
    write_text_atomic(out / urdf_name, collision_urdf(model, files, out), within=out)
    written = {rel for rels in files.values() for rel in rels}
    for rel in sorted(set(old) - written):
        f = out / rel
        # only a piece we wrote: a regular file inside DIR/meshes with the hash the manifest recorded
        if f.is_file() and not f.is_symlink() and sha256_file(f) == old[rel]:
            try:
                f.unlink()
            except FileNotFoundError:
                pass
    manifest = {
        "format": MANIFEST_FORMAT,
        "version": MANIFEST_VERSION,
        "robot": model.name,
        "source": str(model.source_path),
        "xacro_args": [list(a) for a in model.xacro_args],
        "urdf": urdf_name,
        "coacd_version": result.coacd_version,
        "options": {**result.options.result_fields(), "time_budget_s": result.options.time_budget_s},
        "elements": entries,
    }
    write_text_atomic(out / MANIFEST, dumps_json(manifest), within=out)
    return out / urdf_name


def _old_piece_files(out: Path) -> dict[str, str]:
    """``{piece file: sha256}`` the old manifest lists, for files inside ``out/meshes`` only.

    The manifest is untrusted: entries that are not plain relative paths under ``meshes/``
    resolving inside ``out`` (``meshes/../../x``, absolute paths, symlinks out) are ignored.
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_json_file

    try:
        m = read_json_file(out / MANIFEST, what="decomposition manifest")
    except SetupAssistError:
        return {}
    found: dict[str, str] = {}
    elements = m.get("elements") if isinstance(m, dict) else None
    for e in elements if isinstance(elements, list) else []:
        pieces = e.get("pieces") if isinstance(e, dict) else None
        for p in pieces if isinstance(pieces, list) else []:
            rel = p.get("file") if isinstance(p, dict) else None
            sha = p.get("sha256") if isinstance(p, dict) else None
            if (
                isinstance(sha, str)
                and relative_path_problem(rel) is None
                and str(rel).startswith("meshes/")
                and is_within(out / str(rel), out / "meshes")
            ):
                found[str(rel)] = sha
            else:
                log.warning("%s: ignoring piece entry %r (not a file inside meshes/)", out / MANIFEST, rel)
    return found


def read_manifest(directory: str | Path) -> dict:
    """The manifest of a decomposition directory.

    Raises:
        DecompositionError: missing, unreadable or of another format.
    """
    p = Path(directory) / MANIFEST
    if not p.is_file():
        raise DecompositionError(
            f"no {MANIFEST} in {directory}; create it with 'setup-assist decompose ROBOT -o {directory}'", path=p
        )
    from setup_assist.readers import read_json_file

    m = read_json_file(p, what="decomposition manifest", error=DecompositionError)
    if not isinstance(m, dict):
        raise DecompositionError("the decomposition manifest is not a JSON object", path=p)
    if m.get("format") != MANIFEST_FORMAT:
        raise DecompositionError(f"not a setup_assist decomposition manifest (format {m.get('format')!r})", path=p)
    if m.get("version") != MANIFEST_VERSION:
        raise DecompositionError(
            f"unsupported manifest version {m.get('version')}; re-run setup-assist decompose", path=p
        )
    return m


def load_decomposition(directory: str | Path, model: RobotModel) -> DecompositionResult:
    """Read back what :func:`write_decomposition` (``setup-assist decompose -o DIR``) wrote.

    Every mesh collision element of ``model`` must be in the manifest with the same mesh file
    content and scale; the piece files must be the ones the manifest lists (same SHA-256).

    Raises:
        DecompositionError: missing manifest or piece, another robot, a stale entry (the mesh
            or its scale changed since), or a modified piece file.
    """
    d = Path(directory)
    m = read_manifest(d)
    mpath = d / MANIFEST
    if m.get("robot") != model.name:
        raise DecompositionError(f"the decomposition is of robot '{m.get('robot')}', not '{model.name}'", path=mpath)
    try:
        return _load(d, m, mpath, model)
    except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as e:
        raise DecompositionError(
            f"malformed decomposition manifest ({type(e).__name__}: {e}); re-run 'setup-assist decompose'", path=mpath
        ) from None


def _load(d: Path, m: dict, mpath: Path, model: RobotModel) -> DecompositionResult:
    entries = {(e["link"], int(e["index"])): e for e in m["elements"]}
    fields = DecomposeOptions().result_fields()
    opts = DecomposeOptions(
        **{k: m["options"][k] for k in fields if k in m["options"]},
        time_budget_s=m["options"].get("time_budget_s"),
    )
    pieces: dict[tuple[str, int], tuple[ConvexPiece, ...]] = {}
    reports: list[ElementReport] = []
    for c in mesh_elements(model):
        e = entries.get((c.link, c.index))
        if e is None:
            raise DecompositionError(
                f"{c.label} is not in the decomposition (made for another version of the robot?); "
                f"re-run 'setup-assist decompose' for this model",
                path=mpath,
                element=c.label,
            )
        sha = c.mesh.sha256 if c.mesh else None
        if (sha is not None and e["mesh_sha256"] != sha) or [float(s) for s in e["scale"]] != [
            float(s) for s in c.scale
        ]:
            raise DecompositionError(
                f"{c.label}: the decomposition is stale (mesh '{c.mesh_uri}' or its scale changed since it was made); "
                "re-run 'setup-assist decompose'",
                path=mpath,
                element=c.label,
            )
        got = []
        for rec in e["pieces"]:
            rel = rec["file"]
            if relative_path_problem(rel) is not None or not is_within(d / rel, d):
                raise DecompositionError(
                    f"{c.label}: piece file {rel!r} is not a path inside the decomposition directory",
                    path=mpath,
                    element=c.label,
                )
            f = d / rel
            if not f.is_file():
                raise DecompositionError(f"{c.label}: piece file {rec['file']} is missing", path=mpath, element=c.label)
            if sha256_file(f) != rec["sha256"]:
                raise DecompositionError(
                    f"{c.label}: piece file {rec['file']} was modified after decomposition; re-run 'setup-assist decompose'",
                    path=f,
                    element=c.label,
                )
            got.append(read_stl_piece(f))
        pieces[(c.link, c.index)] = tuple(got)
        reports.append(ElementReport.from_dict(e["report"], cache_hit=True))
    return DecompositionResult(
        robot=model.name,
        pieces=pieces,
        reports=tuple(reports),
        diagnostics=tuple(x for r in reports for x in r.diagnostics),
        options=opts,
        coacd_version=str(m.get("coacd_version", "unknown")),
        elapsed_s=0.0,
        source=str(d),
    )
