"""Immutable data types of the robot model.

Every pose is a homogeneous transform, ``(4, 4) float`` in metres. Arrays on these frozen
dataclasses are made read-only so a model can be shared between stages without copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

JointType = Literal["revolute", "continuous", "prismatic", "fixed", "floating", "planar"]
GeometryKind = Literal["box", "cylinder", "sphere", "capsule", "mesh"]

#: Joint types that move one variable.
SINGLE_DOF_TYPES = frozenset({"revolute", "continuous", "prismatic"})


def frozen_array(a: np.ndarray | list | tuple, dtype: type = np.float64) -> np.ndarray:
    """Return a read-only copy of ``a`` as a numpy array of ``dtype``."""
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class SourceLocation:
    """Where an element came from: the file and 1-based line (of the expanded XML for xacro)."""

    path: str
    line: int | None = None

    def __str__(self) -> str:
        return f"{self.path}:{self.line}" if self.line else self.path


@dataclass(frozen=True, slots=True)
class MeshData:
    """A triangle mesh with scale applied (and winding fixed for mirroring scales).

    Attributes:
        vertices: ``(n_vertices, 3) float`` [m], in the collision element's frame.
        faces: ``(n_faces, 3) int64`` vertex indices, counter-clockwise seen from outside.
        path: The file it was read from.
        sha256: Hex digest of the file's bytes (cache key for decomposition).
    """

    vertices: np.ndarray
    faces: np.ndarray
    path: str
    sha256: str

    @property
    def n_faces(self) -> int:
        """Number of triangles."""
        return int(self.faces.shape[0])


@dataclass(frozen=True, slots=True)
class CollisionElement:
    """One ``<collision>`` element of a link.

    Attributes:
        link: Name of the link it belongs to.
        index: Position among the link's collision elements (URDF order).
        kind: ``box``, ``cylinder``, ``sphere``, ``capsule`` or ``mesh``.
        origin: ``(4, 4) float`` pose of the geometry in the link frame [m].
        size: Box ``(x, y, z)``; cylinder/capsule ``(radius, length)``; sphere ``(radius,)``;
            empty for meshes [m].
        mesh_uri: The ``filename`` attribute as written, for meshes.
        mesh_path: The resolved file, for meshes.
        scale: Mesh scale ``(sx, sy, sz)``; negative values mirror.
        mesh: Loaded triangles (scale applied), for meshes.
        name: The element's ``name`` attribute, if any.
        source: Where the element is in the description.
    """

    link: str
    index: int
    kind: GeometryKind
    origin: np.ndarray
    size: tuple[float, ...] = ()
    mesh_uri: str | None = None
    mesh_path: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mesh: MeshData | None = None
    name: str | None = None
    source: SourceLocation | None = None

    @property
    def label(self) -> str:
        """Short human-readable id, e.g. ``link3[1]:mesh``."""
        return f"{self.link}[{self.index}]:{self.kind}"


@dataclass(frozen=True, slots=True)
class Link:
    """A URDF link.

    Attributes:
        name: Link name.
        collisions: Its collision elements (possibly empty).
        has_visual: Whether it has at least one ``<visual>`` element.
        source: Where the ``<link>`` element is.
    """

    name: str
    collisions: tuple[CollisionElement, ...] = ()
    has_visual: bool = False
    source: SourceLocation | None = None

    @property
    def has_collision(self) -> bool:
        """Whether the link has collision geometry (and so takes part in the ACM)."""
        return bool(self.collisions)


@dataclass(frozen=True, slots=True)
class JointLimit:
    """Position and velocity limits of a joint.

    Attributes:
        lower: Hard lower position limit [rad] or [m] (``-inf`` when absent, e.g. continuous).
        upper: Hard upper position limit.
        velocity: Maximum velocity [rad/s] or [m/s] (``inf`` when absent).
        effort: Maximum effort [N·m] or [N] (``inf`` when absent).
        soft_lower: ``safety_controller`` soft lower limit, if given.
        soft_upper: ``safety_controller`` soft upper limit, if given.
    """

    lower: float
    upper: float
    velocity: float = float("inf")
    effort: float = float("inf")
    soft_lower: float | None = None
    soft_upper: float | None = None

    @property
    def bounds(self) -> tuple[float, float]:
        """Position bounds as MoveIt uses them: soft limits intersected with hard limits."""
        lo, hi = self.lower, self.upper
        if self.soft_lower is not None:
            lo = max(lo, self.soft_lower)
        if self.soft_upper is not None:
            hi = min(hi, self.soft_upper)
        return lo, hi


@dataclass(frozen=True, slots=True)
class Mimic:
    """``<mimic>``: value = multiplier · master + offset."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True, slots=True)
class Joint:
    """A URDF joint.

    Attributes:
        name: Joint name.
        type: One of :data:`JointType`.
        parent: Parent link name.
        child: Child link name.
        origin: ``(4, 4) float`` pose of the joint frame in the parent link frame [m].
        axis: ``(3,) float`` unit axis in the joint frame.
        limit: Limits, for revolute/prismatic (and optional for continuous).
        mimic: Mimic relation, if any.
        source: Where the ``<joint>`` element is.
    """

    name: str
    type: JointType
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    limit: JointLimit | None = None
    mimic: Mimic | None = None
    source: SourceLocation | None = None

    @property
    def is_single_dof(self) -> bool:
        """Revolute, continuous or prismatic."""
        return self.type in SINGLE_DOF_TYPES

    @property
    def is_active(self) -> bool:
        """A joint with its own variable: single-DOF and not a mimic."""
        return self.is_single_dof and self.mimic is None


@dataclass(frozen=True, slots=True)
class ResolvedMesh:
    """How one mesh URI was resolved (for ``inspect``)."""

    link: str
    uri: str
    path: str
    kind: Literal["collision", "visual"]


@dataclass(frozen=True)
class RobotModel:
    """The robot as MoveIt sees it: tree, active joints, bounds and collision geometry.

    Attributes:
        name: ``<robot name>``.
        source_path: The URDF or xacro file it was loaded from.
        urdf_xml: The (expanded) URDF text.
        links: All links in document order.
        joints: All joints in document order.
        root_link: The tree's single root.
        diagnostics: Non-fatal findings (visual-only links, dropped empty meshes, ...).
        resolved_meshes: Every mesh URI and the file it resolved to.
        xacro_args: The xacro arguments used (empty for plain URDF).
        package_paths: The ``--package-path`` values it was loaded with (``generate`` finds the
            same packages again when it checks its output).
        source_files: Every file the description was read from, in reading order: the file
            itself, then for xacro each file it included (and YAML it loaded).
        multi_dof: Planar/floating joints expanded into single-DOF chains
            (:func:`setup_assist.model.multidof.expand_multi_dof`; empty for a model as loaded).
    """

    name: str
    source_path: str
    urdf_xml: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    root_link: str
    diagnostics: tuple = ()
    resolved_meshes: tuple[ResolvedMesh, ...] = ()
    xacro_args: tuple[tuple[str, str], ...] = ()
    package_paths: tuple[str, ...] = ()
    source_files: tuple[str, ...] = ()
    multi_dof: tuple = ()
    _link_index: dict[str, int] = field(default_factory=dict, repr=False, compare=False)
    _joint_index: dict[str, int] = field(default_factory=dict, repr=False, compare=False)
    _parent_joint: dict[str, Joint] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._link_index.update({ln.name: i for i, ln in enumerate(self.links)})
        self._joint_index.update({j.name: i for i, j in enumerate(self.joints)})
        self._parent_joint.update({j.child: j for j in self.joints})

    # ---- lookup -------------------------------------------------------------------------
    def link(self, name: str) -> Link:
        """Return the link called ``name`` (KeyError if absent)."""
        return self.links[self._link_index[name]]

    def joint(self, name: str) -> Joint:
        """Return the joint called ``name`` (KeyError if absent)."""
        return self.joints[self._joint_index[name]]

    def has_link(self, name: str) -> bool:
        """Whether a link called ``name`` exists."""
        return name in self._link_index

    def has_joint(self, name: str) -> bool:
        """Whether a joint called ``name`` exists."""
        return name in self._joint_index

    def link_index(self, name: str) -> int:
        """Index of link ``name`` in :attr:`links` (and in FK output)."""
        return self._link_index[name]

    @property
    def link_names(self) -> tuple[str, ...]:
        """All link names, in document order (the FK output order)."""
        return tuple(ln.name for ln in self.links)

    # ---- tree ---------------------------------------------------------------------------
    def parent_joint(self, link: str) -> Joint | None:
        """The joint whose child is ``link`` (None for the root)."""
        return self._parent_joint.get(link)

    def child_joints(self, link: str) -> tuple[Joint, ...]:
        """Joints whose parent is ``link``."""
        return tuple(j for j in self.joints if j.parent == link)

    def chain(self, base: str, tip: str) -> tuple[Joint, ...]:
        """Joints from ``base`` down to ``tip`` (ValueError if tip is not below base)."""
        out: list[Joint] = []
        cur = tip
        while cur != base:
            j = self.parent_joint(cur)
            if j is None:
                raise ValueError(f"link '{tip}' is not below '{base}'")
            out.append(j)
            cur = j.parent
        return tuple(reversed(out))

    def ancestors(self, link: str) -> tuple[str, ...]:
        """Links from ``link`` up to the root, ``link`` first."""
        out = [link]
        j = self.parent_joint(link)
        while j is not None:
            out.append(j.parent)
            j = self.parent_joint(j.parent)
        return tuple(out)

    # ---- variables ----------------------------------------------------------------------
    @property
    def active_joints(self) -> tuple[Joint, ...]:
        """Joints with their own variable (single-DOF, not mimic), in document order."""
        return tuple(j for j in self.joints if j.is_active)

    @property
    def active_joint_names(self) -> tuple[str, ...]:
        """Names of :attr:`active_joints`: the columns of a configuration array."""
        return tuple(j.name for j in self.active_joints)

    @property
    def mimic_joints(self) -> tuple[Joint, ...]:
        """Single-DOF joints that follow another joint."""
        return tuple(j for j in self.joints if j.is_single_dof and j.mimic is not None)

    @property
    def bounds(self) -> np.ndarray:
        """``(n_dof, 2) float``: sampling bounds per active joint (soft ∩ hard).

        Continuous joints without limits get ``[-pi, pi]`` as MoveIt samples them.
        """
        out = np.empty((len(self.active_joints), 2))
        for i, j in enumerate(self.active_joints):
            out[i] = joint_bounds(j)
        return out

    @property
    def collision_links(self) -> tuple[str, ...]:
        """Names of links with collision geometry, in document order."""
        return tuple(ln.name for ln in self.links if ln.has_collision)

    def default_configuration(self) -> np.ndarray:
        """``(n_dof,) float``: MoveIt's default state (0 if within bounds, else the midpoint)."""
        b = self.bounds
        q = np.zeros(len(b))
        outside = (b[:, 0] > 0.0) | (b[:, 1] < 0.0)
        q[outside] = 0.5 * (b[outside, 0] + b[outside, 1])
        return q

    def configuration_dict(self, q: np.ndarray) -> dict[str, float]:
        """Map a ``(n_dof,)`` configuration to ``{joint name: value}``."""
        return {n: float(v) for n, v in zip(self.active_joint_names, q, strict=True)}

    def configuration_from_dict(self, values: dict[str, float], base: np.ndarray | None = None) -> np.ndarray:
        """Build a ``(n_dof,)`` configuration from ``{joint: value}`` (others from ``base``)."""
        q = self.default_configuration() if base is None else np.array(base, dtype=float)
        names = self.active_joint_names
        for k, v in values.items():
            if k not in names:
                raise KeyError(k)
            q[names.index(k)] = float(v)
        return q


def joint_bounds(joint: Joint) -> tuple[float, float]:
    """Sampling bounds of a single-DOF joint (soft ∩ hard; continuous → ``[-pi, pi]``)."""
    if joint.type == "continuous":
        return (-np.pi, np.pi)  # MoveIt ignores any <limit> position values on continuous joints
    if joint.limit is None:
        raise ValueError(f"joint '{joint.name}' has no limits")
    return joint.limit.bounds
