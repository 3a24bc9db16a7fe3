"""Scene primitives: :class:`SceneObject`, poses and the checks every scene reader applies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.errors import UsageError

KINDS = ("box", "cylinder", "sphere", "mesh")
#: Largest coordinate or dimension accepted in a scene [m]: beyond it the numbers are a mistake
#: (and squared distances would overflow).
MAX_EXTENT = 1e5


@dataclass(frozen=True)
class SceneObject:
    """One collision shape in the world.

    Attributes:
        name: Object id (``id`` or ``id/<k>`` for the k-th shape of a multi-shape object).
        kind: ``box`` | ``cylinder`` | ``sphere`` | ``mesh``.
        size: box ``(x, y, z)``; cylinder ``(radius, length)``; sphere ``(radius,)`` [m].
        pose: ``(4, 4)`` pose in ``frame``.
        frame: The planning frame (``""``), or a robot link the pose is relative to.
        vertices: ``(v, 3) float`` for meshes (scaled) [m].
        faces: ``(f, 3) int`` for meshes.
        attach: For an object the scene file attaches to a link: ``(link, touch_links or None)``
            (``pose`` is then in the link's frame); None for world objects.
    """

    name: str
    kind: str
    size: tuple[float, ...] = ()
    pose: np.ndarray = None  # type: ignore[assignment]
    frame: str = ""
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    attach: tuple[str, tuple[str, ...] | None] | None = None


def object_id(name: str) -> str:
    """The object id of a shape name: ``id`` for ``id/<k>`` (k-th shape of a multi-shape object)."""
    head, sep, tail = name.rpartition("/")
    return head if sep and tail.isdigit() and head else name


def pose_matrix(xyz, quat_xyzw) -> np.ndarray:
    """``(4, 4)`` from a translation and a unit quaternion ``(x, y, z, w)`` (normalised here)."""
    x, y, z, w = (float(v) for v in quat_xyzw)
    n = np.sqrt(x * x + y * y + z * z + w * w)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion {tuple(quat_xyzw)} has zero length")
    x, y, z, w = x / n, y / n, z / n, w / n
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    t = [float(v) for v in xyz]
    if len(t) != 3:
        raise ValueError(f"position {tuple(xyz)} must have 3 numbers")
    if not all(np.isfinite(t)) or max(abs(v) for v in t) > MAX_EXTENT:
        raise ValueError(f"position {tuple(t)} is not finite or beyond {MAX_EXTENT:g} m")
    T[:3, 3] = t
    return T


def check_size(kind: str, size: tuple[float, ...], where: str, path: str, line: int | None) -> None:
    need = {"box": 3, "cylinder": 2, "sphere": 1, "cone": 2}.get(kind)
    if need is not None and len(size) != need:
        raise UsageError(f"{where}: a {kind} needs {need} dimension(s), got {len(size)}", path=path, line=line)
    if any(not np.isfinite(s) or s <= 0 for s in size):
        raise UsageError(f"{where}: dimensions must be positive, got {size}", path=path, line=line)
    if any(s > MAX_EXTENT for s in size):
        raise UsageError(f"{where}: dimensions beyond {MAX_EXTENT:g} m, got {size}", path=path, line=line)


def check_mesh(verts: np.ndarray, where: str, path: str, line: int | None) -> None:
    """Refuse NaN/inf vertices and meshes beyond :data:`MAX_EXTENT` (degenerate ones are fine)."""
    if verts.size == 0:
        raise UsageError(f"{where}: the mesh has no vertices", path=path, line=line)
    if not np.all(np.isfinite(verts)):
        raise UsageError(f"{where}: mesh vertices contain NaN or inf", path=path, line=line)
    if float(np.abs(verts).max()) > MAX_EXTENT:
        raise UsageError(
            f"{where}: mesh reaches beyond {MAX_EXTENT:g} m (check the scale; units are metres)", path=path, line=line
        )
