"""Read, write and edit SRDF files (MoveIt's semantic robot description).

:func:`parse_srdf` reads an SRDF into a frozen :class:`Srdf` (with line numbers for messages);
:func:`write_srdf` writes one in srdfdom's format and element order; the text editors
:func:`update_disabled_collisions` and :func:`remove_disabled_pairs` change only the
``disable_collisions`` entries of an existing file and keep every other byte.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

from setup_assist.errors import ModelLoadError, SrdfError
from setup_assist.model.xmlsafe import parse_xml

#: MoveIt's reason strings (``disabledReasonFromString``); anything else is read as ``User``.
REASONS = ("Never", "Default", "Adjacent", "Always", "User")


@dataclass(frozen=True, slots=True)
class Group:
    """``<group>``: chains ``(base_link, tip_link)``, joints, links and subgroups, in file order."""

    name: str
    chains: tuple[tuple[str, str], ...] = ()
    joints: tuple[str, ...] = ()
    links: tuple[str, ...] = ()
    subgroups: tuple[str, ...] = ()
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class GroupState:
    """``<group_state>``: a named pose. ``values`` maps joint → value(s) as floats."""

    name: str
    group: str
    values: tuple[tuple[str, tuple[float, ...]], ...] = ()
    line: int | None = field(default=None, compare=False)

    def as_dict(self) -> dict[str, float]:
        """``{joint: value}`` for single-variable joints (first value otherwise)."""
        return {j: v[0] for j, v in self.values if v}


@dataclass(frozen=True, slots=True)
class EndEffector:
    """``<end_effector>``."""

    name: str
    parent_link: str
    group: str
    parent_group: str | None = None
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class VirtualJoint:
    """``<virtual_joint>`` connecting ``child_link`` to an external ``parent_frame``."""

    name: str
    type: str
    parent_frame: str
    child_link: str
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class PassiveJoint:
    """``<passive_joint>``."""

    name: str
    line: int | None = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class DisabledPair:
    """``<disable_collisions>``; ``reason`` is None when the attribute is absent."""

    link1: str
    link2: str
    reason: str | None = None
    line: int | None = field(default=None, compare=False)

    @property
    def key(self) -> tuple[str, str]:
        """The pair sorted (``link1 < link2``), as MoveIt stores it."""
        return (self.link1, self.link2) if self.link1 <= self.link2 else (self.link2, self.link1)

    def normalized(self) -> DisabledPair:
        """The same entry with ``link1 < link2``."""
        a, b = self.key
        return replace(self, link1=a, link2=b)


@dataclass(frozen=True)
class Srdf:
    """A parsed SRDF.

    Attributes:
        robot_name: ``<robot name>``; must equal the URDF's.
        unknown_elements: ``(tag, line)`` of top-level elements MoveIt does not know
            (pinocchio/HPP extensions such as ``rotor_params``); ignored, reported by validate.
        skipped: ``(element, line, why)`` of elements a lenient parse left out, as srdfdom
            does (it logs an error and goes on); reported by validate, audit and plan.
        path: File it was read from, if any.
    """

    robot_name: str
    groups: tuple[Group, ...] = ()
    group_states: tuple[GroupState, ...] = ()
    end_effectors: tuple[EndEffector, ...] = ()
    virtual_joints: tuple[VirtualJoint, ...] = ()
    passive_joints: tuple[PassiveJoint, ...] = ()
    disabled: tuple[DisabledPair, ...] = ()
    enabled: tuple[DisabledPair, ...] = ()
    disable_default_links: tuple[str, ...] = ()
    unknown_elements: tuple[tuple[str, int | None], ...] = ()
    skipped: tuple[tuple[str, int | None, str], ...] = ()
    path: str | None = field(default=None, compare=False)

    def group(self, name: str) -> Group:
        """The group called ``name`` (KeyError if absent)."""
        for g in self.groups:
            if g.name == name:
                return g
        raise KeyError(name)

    def disabled_keys(self) -> set[tuple[str, str]]:
        """Sorted link pairs of every ``disable_collisions`` entry."""
        return {d.key for d in self.disabled}


#: Top-level SRDF elements srdfdom knows (others are ignored and reported by validate).
KNOWN_ELEMENTS = frozenset(
    {
        "group",
        "group_state",
        "end_effector",
        "virtual_joint",
        "passive_joint",
        "disable_collisions",
        "enable_collisions",
        "disable_default_collisions",
        "joint_properties",
        "link_sphere_approximation",
    }
)


def _req(el, attr: str, path: str) -> str:
    v = el.get(attr)
    if v is None or v == "":
        raise SrdfError(f"<{el.tag}> is missing the '{attr}' attribute", path=path, line=el.sourceline)
    return v


def _values(raw: str, path: str, line: int | None) -> tuple[float, ...]:
    try:
        return tuple(float(x) for x in raw.split())
    except ValueError:
        raise SrdfError(f"joint value {raw!r} is not a number", path=path, line=line) from None


def parse_srdf(source: str | Path, *, text: str | None = None, lenient: bool = False, keep_lines: bool = True) -> Srdf:
    """Parse an SRDF file (or ``text``, with ``source`` used as its display name).

    Args:
        source: The file (or, with ``text``, its display name).
        text: The SRDF text (e.g. expanded from xacro) instead of reading ``source``.
        lenient: Read as srdfdom does: an element it skips with an error message (a
            ``virtual_joint`` without a name, a ``disable_collisions`` without ``link2``, a
            ``group_state`` joint whose value is not a number, ...) is left out and recorded in
            :attr:`Srdf.skipped` instead of raising (also a ``<robot>`` without a name: srdfdom
            logs an error and goes on). A document srdfdom refuses (malformed XML, another root
            element) still raises.
        keep_lines: Record line numbers (False for expanded xacro text, whose lines are not the file's).

    Raises:
        SrdfError: unreadable file, malformed XML, wrong root element, and (unless ``lenient``)
            a missing robot name, missing attributes or unparsable values.
    """
    path = str(source)
    if text is None:
        from setup_assist.readers import read_capped

        data = read_capped(Path(source), what="SRDF file", kind="xml", error=SrdfError)
    else:
        data = text.encode("utf-8")
    try:
        tree = parse_xml(data, path, what="SRDF")
    except ModelLoadError as e:
        raise SrdfError(e.message, path=e.path, line=e.line) from e
    root = tree.getroot()
    if root.tag != "robot":
        raise SrdfError(f"root element is <{root.tag}>, expected <robot>", path=path, line=root.sourceline)
    groups, states, ees, vjs, pjs, dis, ena, ddl, unknown, skipped = [], [], [], [], [], [], [], [], [], []

    def line_of(el) -> int | None:
        return el.sourceline if keep_lines else None

    def guarded(el, target: list, build) -> None:
        """Append ``build(el)`` to ``target``; when lenient, an SrdfError skips ``el`` (as
        srdfdom's ``continue``)."""
        try:
            target.append(build(el))
        except SrdfError as e:
            if not lenient:
                raise
            name = el.get("name")
            what = f"<{el.tag}{f' name={name!r}' if name else ''}>"
            skipped.append((what, line_of(el), e.message))

    def name_of(el) -> str:
        return _req(el, "name", path)

    def read_chain(el) -> tuple[str, str]:
        return _req(el, "base_link", path), _req(el, "tip_link", path)

    def read_group(el) -> Group:
        gname = name_of(el)
        chains, joints, links, subs = [], [], [], []
        members = {
            "chain": (chains, read_chain),
            "joint": (joints, name_of),
            "link": (links, name_of),
            "group": (subs, name_of),
        }
        for c in el:
            if not isinstance(c.tag, str):
                continue
            if c.tag in members:
                guarded(c, *members[c.tag])
            else:
                unknown.append((f"group/{c.tag}", line_of(c)))
        return Group(gname, tuple(chains), tuple(joints), tuple(links), tuple(subs), line_of(el))

    def read_value(j) -> tuple[str, tuple[float, ...]]:
        return name_of(j), _values(_req(j, "value", path), path, j.sourceline)

    def read_state(el) -> GroupState:
        sname, sgroup = name_of(el), _req(el, "group", path)
        vals: list = []
        for j in el.findall("joint"):
            guarded(j, vals, read_value)
        return GroupState(sname, sgroup, tuple(vals), line_of(el))

    def read_end_effector(el) -> EndEffector:
        return EndEffector(
            name_of(el), _req(el, "parent_link", path), _req(el, "group", path), el.get("parent_group"), line_of(el)
        )

    def read_virtual_joint(el) -> VirtualJoint:
        return VirtualJoint(
            name_of(el),
            _req(el, "type", path),
            _req(el, "parent_frame", path),
            _req(el, "child_link", path),
            line_of(el),
        )

    def read_pair(el) -> DisabledPair:
        return DisabledPair(_req(el, "link1", path), _req(el, "link2", path), el.get("reason"), line_of(el))

    readers = {
        "group": (groups, read_group),
        "group_state": (states, read_state),
        "end_effector": (ees, read_end_effector),
        "virtual_joint": (vjs, read_virtual_joint),
        "passive_joint": (pjs, lambda el: PassiveJoint(name_of(el), line_of(el))),
        "disable_collisions": (dis, read_pair),
        "enable_collisions": (ena, read_pair),
        "disable_default_collisions": (ddl, lambda el: _req(el, "link", path)),
    }
    for el in root:
        if not isinstance(el.tag, str):
            continue
        if el.tag in readers:
            guarded(el, *readers[el.tag])
        elif el.tag not in KNOWN_ELEMENTS:
            unknown.append((el.tag, line_of(el)))
    robot_name = root.get("name")
    if not robot_name:
        if not lenient:
            raise SrdfError("<robot> has no name attribute", path=path, line=root.sourceline)
        skipped.append(
            ("<robot> name", line_of(root), "the robot has no name attribute (srdfdom: 'No name given for the robot')")
        )
        robot_name = ""
    return Srdf(
        robot_name=robot_name,
        groups=tuple(groups),
        group_states=tuple(states),
        end_effectors=tuple(ees),
        virtual_joints=tuple(vjs),
        passive_joints=tuple(pjs),
        disabled=tuple(dis),
        enabled=tuple(ena),
        disable_default_links=tuple(ddl),
        unknown_elements=tuple(unknown),
        skipped=tuple(skipped),
        path=path,
    )


# ---------------------------------------------------------------------------------------------
# writing (srdfdom's SRDFWriter format and element order)

_HEADER = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    "<!--This does not replace URDF, and is not an extension of URDF.\n"
    "    This is a format for representing semantic information about the robot structure.\n"
    "    A URDF file must exist for this robot as well, where the joints and the links that are referenced are defined\n"
    "-->\n"
)
_C_GROUPS = (
    "    <!--GROUPS: Representation of a set of joints and links. This can be useful for specifying DOF to plan for, defining arms, end effectors, etc-->\n"
    "    <!--LINKS: When a link is specified, the parent joint of that link (if it exists) is automatically included-->\n"
    "    <!--JOINTS: When a joint is specified, the child link of that joint (which will always exist) is automatically included-->\n"
    "    <!--CHAINS: When a chain is specified, all the links along the chain (including endpoints) are included in the group. Additionally, all the joints that are parents to included links are also included. This means that joints along the chain and the parent joint of the base link are included in the group-->\n"
    "    <!--SUBGROUPS: Groups can also be formed by referencing to already defined group names-->\n"
)
_C_STATES = "    <!--GROUP STATES: Purpose: Define a named state for a particular group, in terms of joint values. This is useful to define states like 'folded arms'-->\n"
_C_EE = "    <!--END EFFECTOR: Purpose: Represent information about an end effector.-->\n"
_C_VJ = "    <!--VIRTUAL JOINT: Purpose: this element defines a virtual joint between a robot link and an external frame of reference (considered fixed with respect to the robot)-->\n"
_C_PJ = "    <!--PASSIVE JOINT: Purpose: this element is used to mark joints that are not actuated-->\n"
_C_DC = "    <!--DISABLE COLLISIONS: By default it is assumed that any link of the robot could potentially come into collision with any other link in the robot. This tag disables collision checking between a specified pair of links. -->\n"


def _esc(s: str) -> str:
    # tab/newline/CR as character references: raw, an XML parser reads them back as spaces
    return (
        s.replace("&", "&amp;")
        .replace('"', "&quot;")
        .replace("<", "&lt;")
        .replace(">", "&gt;")
        .replace("\t", "&#9;")
        .replace("\n", "&#10;")
        .replace("\r", "&#13;")
    )


def format_value(v: float) -> str:
    """Shortest exact text of a joint value (``0`` rather than ``0.0``)."""
    if float(v).is_integer():
        return str(int(v))
    return repr(float(v))


def disabled_pair_line(p: DisabledPair) -> str:
    """One ``<disable_collisions .../>`` line (4-space indent, reason always written)."""
    return (
        f'    <disable_collisions link1="{_esc(p.link1)}" link2="{_esc(p.link2)}" reason="{_esc(p.reason or "")}"/>\n'
    )


def sorted_pairs(pairs: Iterable[DisabledPair]) -> list[DisabledPair]:
    """Normalise to ``link1 < link2``, drop duplicates (first wins), sort by (link1, link2)."""
    out: dict[tuple[str, str], DisabledPair] = {}
    for p in pairs:
        out.setdefault(p.key, p.normalized())
    return [out[k] for k in sorted(out)]


def write_srdf(srdf: Srdf) -> str:
    """SRDF text in srdfdom's element order; ``disable_collisions`` sorted, reasons written."""
    out = [_HEADER, f'<robot name="{_esc(srdf.robot_name)}">\n', _C_GROUPS]
    for g in srdf.groups:
        out.append(f'    <group name="{_esc(g.name)}">\n')
        out += [f'        <link name="{_esc(x)}"/>\n' for x in g.links]
        out += [f'        <joint name="{_esc(x)}"/>\n' for x in g.joints]
        out += [f'        <chain base_link="{_esc(b)}" tip_link="{_esc(t)}"/>\n' for b, t in g.chains]
        out += [f'        <group name="{_esc(x)}"/>\n' for x in g.subgroups]
        out.append("    </group>\n")
    if srdf.group_states:
        out.append(_C_STATES)
    for s in srdf.group_states:
        out.append(f'    <group_state name="{_esc(s.name)}" group="{_esc(s.group)}">\n')
        for j, vals in s.values:
            out.append(f'        <joint name="{_esc(j)}" value="{" ".join(format_value(v) for v in vals)}"/>\n')
        out.append("    </group_state>\n")
    if srdf.end_effectors:
        out.append(_C_EE)
    for e in srdf.end_effectors:
        pg = f' parent_group="{_esc(e.parent_group)}"' if e.parent_group else ""
        out.append(
            f'    <end_effector name="{_esc(e.name)}" parent_link="{_esc(e.parent_link)}" group="{_esc(e.group)}"{pg}/>\n'
        )
    if srdf.virtual_joints:
        out.append(_C_VJ)
    for v in srdf.virtual_joints:
        out.append(
            f'    <virtual_joint name="{_esc(v.name)}" type="{_esc(v.type)}" parent_frame="{_esc(v.parent_frame)}" child_link="{_esc(v.child_link)}"/>\n'
        )
    if srdf.passive_joints:
        out.append(_C_PJ)
    out += [f'    <passive_joint name="{_esc(p.name)}"/>\n' for p in srdf.passive_joints]
    out += [f'    <disable_default_collisions link="{_esc(x)}"/>\n' for x in srdf.disable_default_links]
    out += [
        f'    <enable_collisions link1="{_esc(p.link1)}" link2="{_esc(p.link2)}" reason="{_esc(p.reason or "")}"/>\n'
        for p in sorted_pairs(srdf.enabled)
    ]
    pairs = sorted_pairs(srdf.disabled)
    if pairs:
        out.append(_C_DC)
    out += [disabled_pair_line(p) for p in pairs]
    out.append("</robot>\n")
    return "".join(out)


def render_minimal_srdf(robot_name: str, pairs: Iterable[DisabledPair]) -> str:
    """An SRDF holding only the ACM (for ``collisions -o`` without ``--srdf``)."""
    return write_srdf(Srdf(robot_name=robot_name, disabled=tuple(pairs)))


# ---------------------------------------------------------------------------------------------
# editing existing files, keeping every other byte

_ENTRY_RE = re.compile(
    r"(?P<indent>[ \t]*)<disable_collisions\b(?P<attrs>[^>]*?)(?:/>|>\s*</disable_collisions\s*>)(?P<tail>[ \t]*\r?\n?)",
    re.S,
)
_ATTR_RE = re.compile(r"""(\w+)\s*=\s*(?:"([^"]*)"|'([^']*)')""")
_COMMENT_RE = re.compile(r"<!--.*?-->", re.S)


def _entry_spans(text: str) -> list[tuple[int, int, DisabledPair]]:
    """Every ``disable_collisions`` element outside comments: (start, end, pair)."""
    comments = [(m.start(), m.end()) for m in _COMMENT_RE.finditer(text)]
    out = []
    for m in _ENTRY_RE.finditer(text):
        if any(a <= m.start() < b for a, b in comments):
            continue
        attrs = {
            k: (v1 if v1 is not None and v1 != "" or v2 is None else v2)
            for k, v1, v2 in _ATTR_RE.findall(m.group("attrs"))
        }
        if "link1" not in attrs or "link2" not in attrs:
            continue
        start = m.start()
        # take the whole line when the element stands alone on it
        line_start = text.rfind("\n", 0, start) + 1
        if text[line_start:start].strip() == "":
            start = line_start
        end = m.end()
        if not m.group("tail").endswith("\n") and end < len(text) and text[end] == "\n":
            end += 1
        out.append((start, end, DisabledPair(attrs["link1"], attrs["link2"], attrs.get("reason"))))
    return out


def remove_disabled_pairs(text: str, pairs: Iterable[tuple[str, str]]) -> str:
    """Remove the ``disable_collisions`` entries for ``pairs`` (either order); keep all else byte for byte."""
    drop = {tuple(sorted(p)) for p in pairs}
    out, pos = [], 0
    for start, end, p in _entry_spans(text):
        if p.key in drop:
            out.append(text[pos:start])
            pos = end
    out.append(text[pos:])
    return "".join(out)


def update_disabled_collisions(text: str, pairs: Iterable[DisabledPair], *, keep_user: bool = True) -> str:
    """Replace the ACM of an SRDF text with ``pairs``; keep everything else.

    Entries with reason ``User`` (or a reason MoveIt does not know, which it reads as User)
    are kept when ``keep_user``; they win over a computed entry for the same pair. The new
    block is written, sorted, where the first old entry was (else before ``</robot>``).
    """
    spans = _entry_spans(text)
    merged: dict[tuple[str, str], DisabledPair] = {}
    if keep_user:
        for _, _, p in spans:
            if p.reason not in REASONS[:4]:  # User, unknown or missing-but-hand-written reasons
                if p.reason is None:
                    continue  # reason-less entries (old SRDFs) are recomputed
                merged.setdefault(p.key, DisabledPair(*p.key, "User" if p.reason not in REASONS else p.reason))
    for p in pairs:
        merged.setdefault(p.key, p.normalized())
    block = "".join(disabled_pair_line(merged[k]) for k in sorted(merged))
    if spans:
        insert_at = spans[0][0]
        out, pos = [], 0
        for start, end, _ in spans:
            out.append(text[pos:start])
            if start == insert_at:
                out.append(block)
            pos = end
        out.append(text[pos:])
        return "".join(out)
    idx = text.rfind("</robot>")
    if idx < 0:
        raise SrdfError("SRDF text has no </robot> closing tag")
    line_start = text.rfind("\n", 0, idx) + 1
    prefix = "" if "DISABLE COLLISIONS" in text else _C_DC
    return text[:line_start] + prefix + block + text[line_start:]
