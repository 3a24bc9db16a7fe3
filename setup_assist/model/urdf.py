"""Parse URDF XML (already expanded from xacro) into a :class:`RobotModel`."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from lxml import etree

from setup_assist.errors import Diagnostic, ModelLoadError
from setup_assist.model.meshes import MAX_EXTENT, MeshLoader, resolve_mesh_uri
from setup_assist.model.packages import PackageMap
from setup_assist.model.ranges import ABSURD_RANGE, WINDOW_HALF_WIDTH, is_absurd
from setup_assist.model.types import (
    CollisionElement,
    Joint,
    JointLimit,
    Link,
    Mimic,
    ResolvedMesh,
    RobotModel,
    SourceLocation,
    frozen_array,
)

log = logging.getLogger(__name__)

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


class _Ctx:
    """Parsing context: where messages point to and where diagnostics go."""

    def __init__(self, display_path: str, base_dir: Path, packages: PackageMap, load_meshes: bool):
        self.path = display_path
        self.base_dir = base_dir
        self.packages = packages
        self.load_meshes = load_meshes
        self.diagnostics: list[Diagnostic] = []
        self.resolved: list[ResolvedMesh] = []
        self.meshes = MeshLoader()

    def error(self, el: etree._Element | None, what: str, message: str) -> ModelLoadError:
        return ModelLoadError(message, path=self.path, line=getattr(el, "sourceline", None), element=what)

    def diag(self, severity: str, code: str, message: str, el: etree._Element | None = None) -> None:
        self.diagnostics.append(
            Diagnostic(severity, code, message, path=self.path, line=getattr(el, "sourceline", None))  # type: ignore[arg-type]
        )


def _floats(
    ctx: _Ctx, el: etree._Element, attr: str, n: int, what: str, default: str | None = None
) -> tuple[float, ...]:
    raw = el.get(attr, default)
    if raw is None:
        raise ctx.error(el, what, f"missing attribute '{attr}' ({n} numbers expected)")
    parts = raw.split()
    if len(parts) != n:
        raise ctx.error(el, what, f'attribute {attr}="{raw}" must have {n} numbers, got {len(parts)}')
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise ctx.error(el, what, f'attribute {attr}="{raw}" is not a list of numbers') from None
    if not all(math.isfinite(v) for v in vals):
        raise ctx.error(el, what, f'attribute {attr}="{raw}" contains NaN or inf; use finite numbers')
    return vals


def _float(
    ctx: _Ctx, el: etree._Element, attr: str, what: str, default: float | None = None, allow_inf: bool = False
) -> float:
    raw = el.get(attr)
    if raw is None:
        if default is None:
            raise ctx.error(el, what, f"missing attribute '{attr}'")
        return default
    try:
        v = float(raw)
    except ValueError:
        raise ctx.error(el, what, f'attribute {attr}="{raw}" is not a number') from None
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ctx.error(el, what, f'attribute {attr}="{raw}" must be a finite number')
    return v


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``(3, 3)`` rotation of URDF's fixed-axis roll-pitch-yaw: ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _check_lengths(ctx: _Ctx, el: etree._Element, attr: str, what: str, vals: tuple[float, ...]) -> None:
    """Refuse lengths beyond :data:`~setup_assist.model.meshes.MAX_EXTENT` (a unit mistake, and
    squared distances would overflow in the collision checks)."""
    if any(abs(v) > MAX_EXTENT for v in vals):
        raise ctx.error(
            el, what, f'attribute {attr}="{el.get(attr)}" is beyond {MAX_EXTENT:g} m; URDF lengths are in metres'
        )


def _origin(ctx: _Ctx, parent: etree._Element, what: str) -> np.ndarray:
    T = np.eye(4)
    o = parent.find("origin")
    if o is None:
        return frozen_array(T)
    xyz = _floats(ctx, o, "xyz", 3, what, default="0 0 0")
    _check_lengths(ctx, o, "xyz", what, xyz)
    rpy = _floats(ctx, o, "rpy", 3, what, default="0 0 0")
    T[:3, :3] = rpy_matrix(*rpy)
    T[:3, 3] = xyz
    return frozen_array(T)


def _positive(ctx: _Ctx, el: etree._Element, attr: str, what: str) -> float:
    v = _float(ctx, el, attr, what)
    if v <= 0.0:
        raise ctx.error(el, what, f"{el.tag} {attr}={v:g} must be positive")
    _check_lengths(ctx, el, attr, what, (v,))
    return v


def _parse_collision(ctx: _Ctx, link: str, index: int, el: etree._Element) -> CollisionElement | None:
    what = f"collision {index} of link '{link}'"
    geom = el.find("geometry")
    if geom is None:
        raise ctx.error(el, what, "<collision> has no <geometry>; add one or remove the element")
    shapes = [c for c in geom if isinstance(c.tag, str)]
    if len(shapes) != 1:
        raise ctx.error(geom, what, f"<geometry> must hold exactly one shape, found {len(shapes)}")
    g = shapes[0]
    origin = _origin(ctx, el, what)
    loc = SourceLocation(ctx.path, g.sourceline)
    name = el.get("name")
    if g.tag == "box":
        size = _floats(ctx, g, "size", 3, what)
        if min(size) <= 0.0:
            raise ctx.error(g, what, f'box size="{g.get("size")}" must be positive in every dimension')
        _check_lengths(ctx, g, "size", what, size)
        return CollisionElement(link, index, "box", origin, size=size, name=name, source=loc)
    if g.tag in ("cylinder", "capsule"):
        r = _positive(ctx, g, "radius", what)
        h = _positive(ctx, g, "length", what)
        return CollisionElement(link, index, g.tag, origin, size=(r, h), name=name, source=loc)  # type: ignore[arg-type]
    if g.tag == "sphere":
        r = _positive(ctx, g, "radius", what)
        return CollisionElement(link, index, "sphere", origin, size=(r,), name=name, source=loc)
    if g.tag == "mesh":
        uri = g.get("filename")
        if not uri:
            raise ctx.error(g, what, "<mesh> has no filename attribute")
        scale = _floats(ctx, g, "scale", 3, what, default="1 1 1")
        if any(s == 0.0 for s in scale):
            raise ctx.error(g, what, f'mesh scale="{g.get("scale")}" has a zero component (the mesh would be flat)')
        path = resolve_mesh_uri(uri, ctx.base_dir, ctx.packages, source=ctx.path, line=g.sourceline, element=what)
        ctx.resolved.append(ResolvedMesh(link, uri, str(path), "collision"))
        mesh = None
        if ctx.load_meshes:
            mesh = ctx.meshes.load(path, scale, source=ctx.path, line=g.sourceline, element=what)  # type: ignore[arg-type]
            if mesh is None:
                ctx.diag(
                    "warning",
                    "empty-collision-mesh",
                    f"{what}: mesh '{uri}' holds no triangles; the element is ignored (MoveIt drops it too)",
                    g,
                )
                return None
            _warn_degenerate(ctx, g, what, uri, mesh.vertices)
        return CollisionElement(
            link,
            index,
            "mesh",
            origin,
            mesh_uri=uri,
            mesh_path=str(path),
            scale=scale,
            mesh=mesh,
            name=name,
            source=loc,  # type: ignore[arg-type]
        )
    raise ctx.error(g, what, f"unknown geometry <{g.tag}>; expected box, cylinder, sphere or mesh")


def _warn_degenerate(ctx: _Ctx, g: etree._Element, what: str, uri: str, vertices: np.ndarray) -> None:
    """A warning for a flat, colinear or single-point mesh: its hull becomes a thin box."""
    from setup_assist.model.degenerate import SLAB_MIN, SLAB_RATIO, degeneracy

    why = degeneracy(vertices)
    if why is not None:
        ctx.diag(
            "warning",
            "degenerate-collision-mesh",
            f"{what}: mesh '{uri}' is {why} (no volume); MoveIt checks its triangles as they are, and where "
            f"a convex hull is needed (--geometry hull, bounds) a box containing it, {SLAB_RATIO:g} of its size "
            f"(at least {SLAB_MIN:g} m) thick, stands in for it",
            g,
        )


def _parse_link(ctx: _Ctx, el: etree._Element) -> Link:
    name = el.get("name")
    if not name:
        raise ctx.error(el, "link", "<link> has no name attribute")
    collisions: list[CollisionElement] = []
    for i, c in enumerate(el.findall("collision")):
        ce = _parse_collision(ctx, name, i, c)
        if ce is not None:
            collisions.append(ce)
    # re-index in case empty meshes were dropped, so indices stay contiguous
    collisions = [
        CollisionElement(
            c.link, k, c.kind, c.origin, c.size, c.mesh_uri, c.mesh_path, c.scale, c.mesh, c.name, c.source
        )
        if c.index != k
        else c
        for k, c in enumerate(collisions)
    ]
    visuals = el.findall("visual")
    for v in visuals:
        m = v.find("geometry/mesh")
        if m is not None and m.get("filename"):
            try:
                p = resolve_mesh_uri(m.get("filename"), ctx.base_dir, ctx.packages, source=ctx.path, line=m.sourceline)
                ctx.resolved.append(ResolvedMesh(name, m.get("filename"), str(p), "visual"))
            except ModelLoadError as e:
                ctx.diag("warning", "visual-mesh-missing", f"link '{name}': {e.message}", m)
    if not collisions:
        if visuals:
            ctx.diag(
                "warning",
                "link-visual-only",
                f"link '{name}' has <visual> but no <collision> geometry: MoveIt ignores it for collision "
                "checking and it takes no part in the collision matrix",
                el,
            )
        else:
            ctx.diag("info", "link-no-geometry", f"link '{name}' has no collision geometry (a frame)", el)
    return Link(name, tuple(collisions), bool(visuals), SourceLocation(ctx.path, el.sourceline))


def _parse_joint(ctx: _Ctx, el: etree._Element) -> Joint:
    name = el.get("name")
    if not name:
        raise ctx.error(el, "joint", "<joint> has no name attribute")
    what = f"joint '{name}'"
    jtype = el.get("type")
    if jtype not in JOINT_TYPES:
        raise ctx.error(el, what, f"unknown joint type {jtype!r}; expected one of {', '.join(JOINT_TYPES)}")
    p, c = el.find("parent"), el.find("child")
    if p is None or not p.get("link"):
        raise ctx.error(el, what, "missing <parent link=...>")
    if c is None or not c.get("link"):
        raise ctx.error(el, what, "missing <child link=...>")
    origin = _origin(ctx, el, what)
    axis = np.array([1.0, 0.0, 0.0])
    a = el.find("axis")
    if a is not None:
        axis = np.array(_floats(ctx, a, "xyz", 3, what, default="1 0 0"))
    if jtype in ("revolute", "continuous", "prismatic", "planar"):
        big = float(np.abs(axis).max())
        n = float(np.linalg.norm(axis / big)) * big if big > 0 else 0.0  # scaled: no overflow
        if n < 1e-12:
            raise ctx.error(a, what, 'axis xyz="0 0 0" is a zero vector; give the joint a unit axis')
        if abs(n - 1.0) > 1e-6:
            ctx.diag("info", "axis-normalized", f"{what}: axis has norm {n:g}; normalised to unit length", a)
        axis = (axis / big) / np.linalg.norm(axis / big)
    limit = None
    lim = el.find("limit")
    if jtype in ("revolute", "prismatic"):
        if lim is None:
            raise ctx.error(el, what, f"a {jtype} joint needs <limit lower=.. upper=.. effort=.. velocity=..>")
    if lim is not None and jtype in ("revolute", "prismatic", "continuous"):
        lower = _float(ctx, lim, "lower", what, default=0.0)
        upper = _float(ctx, lim, "upper", what, default=0.0)
        if jtype != "continuous" and lower == upper:
            missing = [a for a in ("lower", "upper") if a not in lim.attrib]
            why = f" (no {' and no '.join(missing)} attribute: URDF defaults them to 0)" if missing else ""
            ctx.diag(
                "warning",
                "joint-zero-range",
                f"{what}: position range [{lower:g}, {upper:g}] has zero width{why}; the joint cannot move",
                lim,
            )
        if jtype != "continuous" and not math.isfinite(upper - lower):
            raise ctx.error(lim, what, f"position range [{lower:g}, {upper:g}] is too wide to sample (its width overflows)")
        if jtype != "continuous" and is_absurd(lower, upper):
            unit = "rad" if jtype == "revolute" else "m"
            ctx.diag(
                "warning",
                "absurd-joint-range",
                f"{what}: position range [{lower:g}, {upper:g}] {unit} is wider than {ABSURD_RANGE:g} {unit} "
                f"(a continuous joint, or a unit mistake?); random configurations and planners stay within "
                f"±{WINDOW_HALF_WIDTH:.3g} {unit} of zero (or of the start and goal) inside it",
                lim,
            )
        if jtype == "continuous":
            lower, upper = -math.inf, math.inf
        elif lower > upper:
            raise ctx.error(lim, what, f"limit lower={lower:g} is greater than upper={upper:g}; swap them")
        velocity = _float(ctx, lim, "velocity", what, default=math.inf, allow_inf=True)
        effort = _float(ctx, lim, "effort", what, default=math.inf, allow_inf=True)
        if velocity < 0:
            raise ctx.error(lim, what, f"limit velocity={velocity:g} must not be negative")
        if "velocity" not in lim.attrib:
            ctx.diag("warning", "joint-no-velocity", f"{what}: <limit> has no velocity; MoveIt will have no limit", lim)
        soft_lo = soft_hi = None
        sc = el.find("safety_controller")
        if sc is not None and jtype != "continuous":
            if sc.get("soft_lower_limit") is not None:
                soft_lo = _float(ctx, sc, "soft_lower_limit", what)
            if sc.get("soft_upper_limit") is not None:
                soft_hi = _float(ctx, sc, "soft_upper_limit", what)
            lo = max(lower, soft_lo) if soft_lo is not None else lower
            hi = min(upper, soft_hi) if soft_hi is not None else upper
            if lo > hi:
                raise ctx.error(
                    sc,
                    what,
                    f"soft limits [{soft_lo}, {soft_hi}] do not overlap the hard limits [{lower:g}, {upper:g}]",
                )
        limit = JointLimit(lower, upper, velocity, effort, soft_lo, soft_hi)
    mimic = None
    m = el.find("mimic")
    if m is not None:
        if jtype not in ("revolute", "continuous", "prismatic"):
            ctx.diag(
                "warning",
                "mimic-ignored",
                f"{what}: <mimic> on a {jtype} joint has no effect (it has no variable); MoveIt ignores it too",
                m,
            )
            m = None
    if m is not None:
        if not m.get("joint"):
            raise ctx.error(m, what, "<mimic> has no joint attribute")
        mimic = Mimic(m.get("joint"), _float(ctx, m, "multiplier", what, 1.0), _float(ctx, m, "offset", what, 0.0))
    return Joint(
        name,
        jtype,  # type: ignore[arg-type]
        p.get("link"),
        c.get("link"),
        origin,
        frozen_array(axis),
        limit,
        mimic,
        SourceLocation(ctx.path, el.sourceline),
    )


def _check_tree(ctx: _Ctx, robot: etree._Element, links: list[Link], joints: list[Joint]) -> str:
    names = {ln.name for ln in links}
    children: dict[str, Joint] = {}
    joint_els = {j.name: e for j, e in zip(joints, robot.findall("joint"), strict=True)}
    for j in joints:
        je = joint_els[j.name]
        for role, ln in (("parent", j.parent), ("child", j.child)):
            if ln not in names:
                raise ctx.error(
                    je, f"joint '{j.name}'", f"{role} link '{ln}' does not exist; define <link name=\"{ln}\">"
                )
        if j.parent == j.child:
            raise ctx.error(je, f"joint '{j.name}'", f"joint connects link '{j.parent}' to itself")
        if j.child in children:
            raise ctx.error(
                je,
                f"joint '{j.name}'",
                f"link '{j.child}' is already the child of joint '{children[j.child].name}': "
                "a URDF is a tree, each link has at most one parent joint",
            )
        children[j.child] = j
    roots = [ln.name for ln in links if ln.name not in children]
    if not roots:
        raise ctx.error(robot, "robot", "the joints form a cycle: no link is without a parent, so there is no root")
    if len(roots) > 1:
        raise ctx.error(
            robot,
            "robot",
            f"the description has {len(roots)} root links ({', '.join(roots[:8])}{'...' if len(roots) > 8 else ''}); "
            "a URDF must be one tree: connect them with joints",
        )
    # links unreachable from the root lie on a cycle
    reach = {roots[0]}
    by_parent: dict[str, list[str]] = {}
    for j in joints:
        by_parent.setdefault(j.parent, []).append(j.child)
    stack = [roots[0]]
    while stack:
        for ch in by_parent.get(stack.pop(), []):
            if ch not in reach:
                reach.add(ch)
                stack.append(ch)
    lost = [ln.name for ln in links if ln.name not in reach]
    if lost:
        bad = next(j for j in joints if j.child in lost)
        raise ctx.error(
            joint_els[bad.name], f"joint '{bad.name}'", f"joints form a cycle through links {', '.join(lost[:8])}"
        )
    jnames = {j.name for j in joints}
    for j in joints:
        if j.mimic is not None:
            if j.mimic.joint not in jnames:
                raise ctx.error(
                    joint_els[j.name], f"joint '{j.name}'", f"mimics joint '{j.mimic.joint}', which does not exist"
                )
            seen = {j.name}
            cur = j
            while cur.mimic is not None:
                nxt = next(k for k in joints if k.name == cur.mimic.joint)
                if nxt.name in seen:
                    raise ctx.error(joint_els[j.name], f"joint '{j.name}'", "mimic joints form a cycle")
                if not nxt.is_single_dof:
                    raise ctx.error(joint_els[j.name], f"joint '{j.name}'", f"mimics '{nxt.name}', a {nxt.type} joint")
                seen.add(nxt.name)
                cur = nxt
    return roots[0]


def _check_unique(ctx: _Ctx, robot: etree._Element, tag: str) -> None:
    seen: dict[str, int | None] = {}
    for el in robot.findall(tag):
        n = el.get("name")
        if n in seen:
            raise ctx.error(
                el,
                f"{tag} '{n}'",
                f"duplicate {tag} name '{n}' (first defined at line {seen[n]}); names must be unique",
            )
        seen[n] = el.sourceline


def parse_urdf_tree(
    tree: etree._ElementTree,
    *,
    display_path: str,
    base_dir: Path,
    packages: PackageMap,
    source_path: str,
    urdf_xml: str,
    load_meshes: bool = True,
    xacro_args: tuple[tuple[str, str], ...] = (),
    extra_diagnostics: tuple[Diagnostic, ...] = (),
    on_progress: Callable[[str], None] | None = None,
) -> RobotModel:
    """Turn a parsed URDF document into a validated :class:`RobotModel`."""
    ctx = _Ctx(display_path, base_dir, packages, load_meshes)
    robot = tree.getroot()
    if not isinstance(robot.tag, str) or robot.tag != "robot":
        raise ctx.error(robot, str(robot.tag), f"root element is <{robot.tag}>, expected <robot>")
    name = robot.get("name")
    link_els = robot.findall("link")
    if not link_els:
        raise ctx.error(
            robot,
            f"robot '{name or ''}'",
            "the <robot> element has no <link>: the description is empty; pass the real URDF",
        )
    if not name:
        raise ctx.error(robot, "robot", "<robot> has no name attribute")
    _check_unique(ctx, robot, "link")
    _check_unique(ctx, robot, "joint")
    links = []
    for el in link_els:
        if on_progress:
            on_progress(el.get("name", "?"))
        links.append(_parse_link(ctx, el))
    joints = [_parse_joint(ctx, el) for el in robot.findall("joint")]
    root = _check_tree(ctx, robot, links, joints)
    for j in joints:
        if j.type in ("floating", "planar"):
            ctx.diag(
                "info",
                "multi-dof-joint",
                f"joint '{j.name}' is {j.type}: it is held at identity for self-collision sampling "
                "(MoveIt samples its translation as 0)",
                robot,
            )
    return RobotModel(
        name=name,
        source_path=source_path,
        urdf_xml=urdf_xml,
        links=tuple(links),
        joints=tuple(joints),
        root_link=root,
        diagnostics=tuple(extra_diagnostics) + tuple(ctx.diagnostics),
        resolved_meshes=tuple(ctx.resolved),
        xacro_args=xacro_args,
    )
