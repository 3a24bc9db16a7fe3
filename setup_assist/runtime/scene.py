"""World obstacles: MoveIt's ``.scene`` text format, or a YAML list.

``.scene`` (``PlanningScene::saveGeometryToStream``/``loadGeometryFromStream``)::

    scene name
    * object id
    x y z                 # object pose (new format only; detected by a space in this line)
    qx qy qz qw
    N                     # number of shapes
    box | sphere | cylinder | cone | mesh | plane
    <dimensions>          # box: x y z; sphere: r; cylinder/cone: r l; mesh: V T, V vertex lines, T triangle lines
    x y z                 # shape pose, relative to the object pose
    qx qy qz qw
    r g b a               # colour
    K                     # number of subframes (new format only), then K × (name, pose)
    .

YAML::

    - name: table
      type: box                  # box | cylinder | sphere | mesh
      size: [1.0, 0.6, 0.02]     # box x y z; cylinder radius length; sphere radius
      pose: [0.5, 0, 0.3, 0, 0, 0, 1]   # x y z qx qy qz qw (or {position: [...], orientation: [...]})
      frame: world               # optional: the planning frame (default) or a robot link
    - name: part
      type: mesh
      mesh: meshes/part.stl      # relative to the YAML file
      scale: [0.001, 0.001, 0.001]

    - name: tool                 # attached to a robot link: moves with it (MoveIt's AttachedBody)
      type: cylinder
      size: [0.02, 0.1]
      pose: [0, 0, 0.05, 0, 0, 0, 1]   # in the link's frame
      attach: {link: panda_hand, touch_links: [panda_leftfinger, panda_rightfinger]}

A top-level mapping with an ``objects`` (or ``collision_objects``) list is accepted too.
``attach: LINK`` is short for ``attach: {link: LINK}``; without ``touch_links`` the object gets
:func:`default_touch_links`. MoveIt's ``.scene`` format has no attached objects.

:class:`PlanningScene` is what :class:`~setup_assist.runtime.validity.StateValidity` checks
against: world objects, attached objects, extra allowed pairs (and 22b's octomap).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from setup_assist.errors import PlanningError, UsageError
from setup_assist.runtime.scene_base import KINDS, MAX_EXTENT, SceneObject, object_id, pose_matrix
from setup_assist.runtime.scene_parse import parse_scene_text, parse_scene_yaml

__all__ = [
    "KINDS",
    "MAX_EXTENT",
    "AttachedObject",
    "PlanningScene",
    "SceneObject",
    "default_touch_links",
    "end_effector_of",
    "load_scene",
    "object_id",
    "parse_scene_text",
    "parse_scene_yaml",
    "pose_matrix",
    "pose_xyzq",
    "resolve_frames",
]


@dataclass(frozen=True)
class AttachedObject:
    """An object rigidly attached to a robot link (MoveIt's ``AttachedBody``).

    Attributes:
        name: Object id (as in the scene file).
        link: Robot link it moves with.
        shapes: Its shapes, each ``pose`` in ``link``'s frame (``frame == link``).
        touch_links: Links allowed to touch it; always includes ``link``.
    """

    name: str
    link: str
    shapes: tuple[SceneObject, ...]
    touch_links: tuple[str, ...]


@dataclass(frozen=True)
class PlanningScene:
    """World objects, attached objects and extra allowed collision pairs (immutable).

    Attributes:
        world: Objects fixed in the planning frame (frames resolved: ``frame == ""``).
        attached: Objects attached to robot links.
        allowed: Extra allowed pairs ``{a, b}`` (link names or object ids, ids without ``/k``):
            never checked, whether self, world or attached (MoveIt's ACM entries of a scene).
        octomap: ``setup_assist.runtime.octomap.Octomap`` or None.
    """

    world: tuple[SceneObject, ...] = ()
    attached: tuple[AttachedObject, ...] = ()
    allowed: frozenset[frozenset[str]] = frozenset()
    octomap: object | None = field(default=None, compare=False)

    @classmethod
    def of(cls, objects=(), pm=None) -> PlanningScene:
        """A scene from a list of :class:`SceneObject` (or a scene, returned as is).

        Objects with ``attach`` set become attached objects; their missing ``touch_links`` are
        :func:`default_touch_links` (``pm`` given) or just the link. With ``pm``, the links are
        checked to exist.
        """
        if isinstance(objects, PlanningScene):
            return objects
        world, groups = [], {}
        for o in objects or ():
            if o.attach is None:
                world.append(o)
                continue
            link, touch = o.attach
            key = object_id(o.name)
            if key in groups and groups[key][0] != link:
                raise PlanningError(f"object '{key}' is attached to two links: {groups[key][0]} and {link}")
            groups.setdefault(key, (link, touch, []))[2].append(replace(o, frame=link, attach=None))
        attached = []
        for key, (link, touch, shapes) in groups.items():
            if pm is not None:
                _need_link(pm, link, f"object '{key}' is attached to")
                ids = {object_id(o.name) for o in objects}
                touch = default_touch_links(pm, link) if touch is None else _touch(pm, key, link, touch, ids)
            attached.append(AttachedObject(key, link, tuple(shapes), tuple(dict.fromkeys((link, *(touch or ()))))))
        scene = cls(tuple(world), tuple(attached))
        scene._check_unique()
        return scene

    def object_ids(self) -> tuple[str, ...]:
        """Ids of the world objects (file order), then of the attached objects."""
        return tuple(dict.fromkeys([object_id(o.name) for o in self.world] + [a.name for a in self.attached]))

    def attach(self, pm, object_id_: str, link: str, q, touch_links=None) -> PlanningScene:
        """Move world object ``object_id_`` (all its shapes) onto ``link``, poses taken at ``q``.

        ``touch_links`` None: MoveIt's default when attaching through an end effector
        (:func:`default_touch_links`). ``link`` is always a touch link.

        Raises:
            PlanningError: no such world object (already attached, or unknown: lists the
                world's objects), no such link, unknown touch link.
        """
        shapes = [o for o in self.world if object_id(o.name) == object_id_]
        if not shapes:
            held = next((a for a in self.attached if a.name == object_id_), None)
            if held is not None:
                raise PlanningError(f"object '{object_id_}' is already attached to link {held.link}")
            ids = ", ".join(dict.fromkeys(object_id(o.name) for o in self.world)) or "(none)"
            raise PlanningError(f"no world object '{object_id_}' to attach; world objects: {ids}")
        _need_link(pm, link, f"cannot attach '{object_id_}' to")
        touch = (
            default_touch_links(pm, link)
            if touch_links is None
            else _touch(pm, object_id_, link, touch_links, self.object_ids())
        )
        T = _link_poses(pm, q)
        inv = np.linalg.inv(T[pm.model.link_index(link)])
        moved = tuple(replace(o, pose=inv @ _world_pose(pm, T, o), frame=link) for o in shapes)
        ab = AttachedObject(object_id_, link, moved, tuple(dict.fromkeys((link, *touch))))
        world = tuple(o for o in self.world if object_id(o.name) != object_id_)
        return replace(self, world=world, attached=(*self.attached, ab))

    def detach(self, pm, object_id_: str, q) -> PlanningScene:
        """Put attached object ``object_id_`` back into the world at its pose at ``q``.

        Raises:
            PlanningError: the object is not attached (lists the attached objects).
        """
        ab = next((a for a in self.attached if a.name == object_id_), None)
        if ab is None:
            where = " (it is a world object)" if object_id_ in self.object_ids() else ""
            ids = ", ".join(a.name for a in self.attached) or "(none)"
            raise PlanningError(f"object '{object_id_}' is not attached{where}; attached objects: {ids}")
        T = _link_poses(pm, q)[pm.model.link_index(ab.link)]
        back = tuple(replace(o, pose=T @ o.pose, frame="") for o in ab.shapes)
        return replace(self, world=(*self.world, *back), attached=tuple(a for a in self.attached if a is not ab))

    def shapes_at(self, pm, q) -> tuple[SceneObject, ...]:
        """Every shape in the planning frame at configuration ``q``: the world's, then the attached
        objects' (moved with their links; ``attach`` kept as ``(link, touch_links)``)."""
        T = _link_poses(pm, q)
        held = tuple(
            replace(o, pose=T[pm.model.link_index(a.link)] @ o.pose, frame="", attach=(a.link, a.touch_links))
            for a in self.attached
            for o in a.shapes
        )
        return (*self.world, *held)

    def allow(self, a: str, b: str) -> PlanningScene:
        """The scene with the extra allowed pair ``{a, b}`` (links or object ids)."""
        if a == b:
            raise PlanningError(f"an allowed pair needs two different names, got '{a}' twice")
        return replace(self, allowed=self.allowed | {frozenset((a, b))})

    def forbid(self, a: str, b: str) -> PlanningScene:
        """The scene without the extra allowed pair ``{a, b}`` (as MTC's ``allowCollisions(...,
        false)`` after a release); the SRDF's disabled pairs are not affected."""
        return replace(self, allowed=self.allowed - {frozenset((a, b))})

    def _check_unique(self) -> None:
        ids = [object_id(o.name) for o in self.world]
        dup = {a.name for a in self.attached} & set(ids)
        if dup or len({a.name for a in self.attached}) != len(self.attached):
            raise PlanningError(f"object id(s) both in the world and attached, or attached twice: {sorted(dup)}")


def default_touch_links(pm, link: str) -> tuple[str, ...]:
    """Touch links of an object attached to ``link``: the links of every end-effector group whose
    ``parent_link`` is ``link`` (as MoveIt's pick pipeline and the issue define it), plus ``link``;
    just ``(link,)`` when no end effector hangs on ``link`` (MoveGroupInterface::attachObject).
    ``link`` first, the others in the URDF's link order."""
    out: set[str] = set()
    for ee in getattr(pm.srdf, "end_effectors", ()):
        g = pm.groups.get(ee.group)
        if ee.parent_link == link and g is not None:
            out.update(g.links)
    out.discard(link)
    return (link, *sorted(out, key=pm.model.link_index))


def end_effector_of(pm, group: str):
    """The SRDF end effector of ``group`` (MoveIt's rule: ``parent_group == group``, else one
    without a parent group whose ``parent_link`` is in the group), else the end effector whose
    own group is ``group``; None if there is none."""
    ees = tuple(getattr(pm.srdf, "end_effectors", ()))
    g = pm.groups.get(group)
    for ok in (
        lambda e: e.parent_group == group,
        lambda e: not e.parent_group and g is not None and e.parent_link in g.links and e.group != group,
        lambda e: e.group == group,
    ):
        hit = next((e for e in ees if ok(e)), None)
        if hit is not None:
            return hit
    return None


def pose_xyzq(T) -> list[float]:
    """``[x, y, z, qx, qy, qz, qw]`` of a ``(4, 4)`` pose (``qw >= 0``), rounded to 1e-9."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    tr = np.trace(R)
    k = int(np.argmax([tr, R[0, 0], R[1, 1], R[2, 2]]))  # Shepperd: divide by the largest component
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, s / 4]
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1e-300, 1.0 + R[i, i] - R[j, j] - R[m, m]))
        q = [0.0, 0.0, 0.0, (R[m, j] - R[j, m]) / s]
        q[i], q[j], q[m] = s / 4, (R[j, i] + R[i, j]) / s, (R[m, i] + R[i, m]) / s
    q = np.asarray(q) / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return [round(float(v), 9) + 0.0 for v in (*T[:3, 3], *q)]


def _need_link(pm, link: str, what: str) -> None:
    if not pm.model.has_link(link):
        raise PlanningError(f"{what} link '{link}': no such link in robot '{pm.model.name}'; links: {', '.join(pm.model.link_names)}")


def _touch(pm, oid: str, link: str, touch, ids=()) -> tuple[str, ...]:
    """``touch`` checked: links of the robot, or ids of other objects (MoveIt lets an attached
    object list another one)."""
    if isinstance(touch, str):
        touch = (touch,)
    bad = [t for t in touch if not pm.model.has_link(t) and t not in ids]
    if bad:
        raise PlanningError(
            f"touch link(s) {', '.join(bad)} of object '{oid}' (attached to {link}) are neither links of robot "
            f"'{pm.model.name}' nor scene objects; links: {', '.join(pm.model.link_names)}"
        )
    return tuple(touch)


def _link_poses(pm, q) -> np.ndarray:
    """``(n_links, 4, 4)`` link poses at configuration ``q`` (full, ``active_joint_names`` order)."""
    return pm.kin.forward(np.atleast_2d(np.asarray(q, dtype=float)))[0]


def _world_pose(pm, T: np.ndarray, o: SceneObject) -> np.ndarray:
    """Pose of world object ``o`` in the root frame (``frame`` a link: at the poses ``T``)."""
    if o.frame and pm.model.has_link(o.frame):
        return T[pm.model.link_index(o.frame)] @ o.pose
    return np.asarray(o.pose, dtype=float)


def load_scene(path: str | Path) -> list[SceneObject]:
    """Read ``--scene FILE``: ``.scene`` text, or YAML (``.yaml``/``.yml``).

    Raises:
        UsageError: unreadable or malformed file.
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_capped
    from setup_assist.runtime.yamlsrc import parse_yaml_text

    p = Path(path)
    data = read_capped(p, what="scene file", kind="yaml", error=UsageError, named=True)
    text = data.decode("utf-8", errors="replace")
    if p.suffix.lower() in (".yaml", ".yml"):
        try:
            doc = parse_yaml_text(text, str(p))
        except SetupAssistError as e:
            raise UsageError(e.message, path=e.path, line=e.line) from e
        return parse_scene_yaml(doc, str(p))
    return parse_scene_text(text, str(p))


def resolve_frames(
    objects: list[SceneObject], model, q: np.ndarray, planning_frames: tuple[str, ...]
) -> list[SceneObject]:
    """Express every object in the root frame (``frame`` = a link: its pose at configuration ``q``).

    Attached objects (``attach`` set) stay in their link's frame.

    Raises:
        PlanningError: an object names a frame that is neither a planning frame nor a link.
    """
    out = []
    T = None
    for o in objects:
        if o.attach is not None:
            out.append(o)
            continue
        if not o.frame or o.frame in planning_frames:
            out.append(replace(o, frame=""))
            continue
        if not model.has_link(o.frame):
            raise PlanningError(
                f"scene object '{o.name}' is in frame '{o.frame}', which is neither the planning frame "
                f"({', '.join(planning_frames)}) nor a robot link"
            )
        if T is None:
            from setup_assist.model import Kinematics

            T = Kinematics.from_model(model).forward(q)
        out.append(replace(o, pose=T[model.link_index(o.frame)] @ o.pose, frame=""))
    return out
