"""The hardware interfaces ros2_control's controller manager gets: the ``<ros2_control>`` blocks
of the expanded robot description.

The controller manager reads ``robot_description``, the URDF after xacro: every
``<ros2_control>`` element directly under ``<robot>``, with its ``<joint>`` children and their
``<command_interface>`` / ``<state_interface>`` children (``hardware_interface``'s component
parser). A block may come from anywhere in the include chain: the package's own
``config/<robot>.ros2_control.xacro``, or a vendor's macro two includes deep.

xacro keeps no source positions, so each expanded block is traced back to the block written in
one of the files xacro read (:attr:`~setup_assist.model.types.RobotModel.source_files`) by its
content: the raw block whose joint names (and name) match the expanded ones, where a
``${...}`` / ``$(...)`` in a raw name matches anything (``${prefix}joint_1`` matches
``left_joint_1``). The joint's own line in that file is kept, else the block's.

The package's ``config/*.ros2_control.xacro`` files that the description does not include are
read as they stand (raw XML), for joints the description does not declare.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

from setup_assist.errors import ModelLoadError
from setup_assist.readers import read_text_lenient

_SUBST = re.compile(r"\$\{[^}]*\}|\$\([^)]*\)")


class JointInterfaces(NamedTuple):
    """A joint's interfaces in the description, and where they are written.

    ``path``/``line``: the file and line of the ``<joint>`` element in its ``<ros2_control>``
    block (the block's line when the joint element is not found there); ``block``/``block_line``:
    the block's ``name`` and line. ``line`` is None when no file holds the block (it was built
    by a macro in a way that cannot be traced).
    """

    command: set
    state: set
    path: str
    line: int | None
    block: str = ""
    block_line: int | None = None


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _pattern(raw: str | None) -> tuple[re.Pattern | None, int]:
    """A raw (xacro) attribute as a regex matching its expansions, and its literal length."""
    if not raw:
        return None, 0
    parts = _SUBST.split(raw)
    return re.compile(".*".join(re.escape(p) for p in parts), re.S), sum(len(p) for p in parts)


class _RawBlock(NamedTuple):
    path: str
    line: int | None
    name: tuple[re.Pattern | None, int]
    joints: tuple[tuple[re.Pattern, int, int | None], ...]  # (pattern, literal length, line)


_NAME_RE = re.compile(r"""^<ros2_control\b[^>]*?\bname\s*=\s*["']([^"']*)["']""")


def _regex_blocks(path: str, text: str) -> list[_RawBlock]:
    """The blocks of a file lxml refuses (xacro accepts, e.g., an undeclared ``xacro:`` prefix)."""
    out = []
    for b in _BLOCK_RE.finditer(text):
        m = _NAME_RE.match(b.group(0))
        joints = []
        for j in _JOINT_RE.finditer(b.group(0)):
            pat, n = _pattern(j.group(1))
            joints.append((pat, n, text.count("\n", 0, b.start() + j.start()) + 1))
        out.append(_RawBlock(path, text.count("\n", 0, b.start()) + 1, _pattern(m.group(1) if m else None), tuple(joints)))
    return out


def _raw_blocks(files) -> list[_RawBlock]:
    from setup_assist.model.xmlsafe import parse_xml

    out: list[_RawBlock] = []
    for f in files:
        if str(f).endswith((".yaml", ".yml")):
            continue
        text = read_text_lenient(f, "xml")
        if text is None or "ros2_control" not in text:
            continue
        try:
            root = parse_xml(text.encode("utf-8"), f, "ros2_control xacro").getroot()
        except ModelLoadError:
            out += _regex_blocks(str(f), text)
            continue
        for el in root.iter():
            if _local(el.tag) != "ros2_control":
                continue
            joints = []
            for j in el.iter():
                if _local(j.tag) == "joint":
                    pat, n = _pattern(j.get("name"))
                    if pat is not None:
                        joints.append((pat, n, j.sourceline))
            out.append(_RawBlock(str(f), el.sourceline, _pattern(el.get("name")), tuple(joints)))
    return out


def _origin(name: str, joints: list[str], raw: list[_RawBlock]) -> _RawBlock | None:
    """The raw block an expanded block came from (best content match), or None."""
    best, best_key = None, (0, 0, 0)
    for rb in raw:
        hits = sum(any(p.fullmatch(j) for p, _, _ in rb.joints) for j in joints)
        named = int(rb.name[0] is not None and bool(rb.name[0].fullmatch(name)))
        literal = rb.name[1] * named + sum(max((n for p, n, _ in rb.joints if p.fullmatch(j)), default=0) for j in joints)
        key = (hits, named, literal)
        if (hits or named) and key > best_key:
            best, best_key = rb, key
    return best


def _joint_line(rb: _RawBlock, joint: str) -> int | None:
    cands = [(n, line) for p, n, line in rb.joints if p.fullmatch(joint)]
    return max(cands, key=lambda c: c[0])[1] if cands else rb.line


def description_interfaces(model) -> dict[str, JointInterfaces]:
    """``{joint: JointInterfaces}`` of every ``<ros2_control>`` block of the expanded description."""
    from setup_assist.model.xmlsafe import parse_xml

    try:
        root = parse_xml(model.urdf_xml.encode("utf-8"), model.source_path, "robot description").getroot()
    except ModelLoadError:
        return {}
    blocks = [el for el in root if _local(el.tag) == "ros2_control"]
    if not blocks:
        return {}
    raw = _raw_blocks(model.source_files or (model.source_path,))
    out: dict[str, JointInterfaces] = {}
    for b in blocks:
        bname = b.get("name") or ""
        js = [j for j in b if _local(j.tag) == "joint" and j.get("name")]
        rb = _origin(bname, [j.get("name") for j in js], raw)
        for j in js:
            name = j.get("name")
            cmd = {x.get("name") for x in j if _local(x.tag) == "command_interface" and x.get("name")}
            st = {x.get("name") for x in j if _local(x.tag) == "state_interface" and x.get("name")}
            if rb is not None:
                ji = JointInterfaces(cmd, st, rb.path, _joint_line(rb, name), bname, rb.line)
            else:
                ji = JointInterfaces(cmd, st, str(model.source_path), None, bname, None)
            if name in out:  # declared twice: the union (ros2_control itself refuses duplicates)
                prev = out[name]
                ji = prev._replace(command=prev.command | cmd, state=prev.state | st)
            out[name] = ji
    return out


_JOINT_RE = re.compile(r"<joint\s+[^>]*?name\s*=\s*[\"']([^\"']+)[\"'][^>]*?(/>|>(.*?)</joint>)", re.S)
_IFACE_RE = re.compile(r"<(command|state)_interface\s+[^>]*?name\s*=\s*[\"']([^\"']+)[\"']", re.S)
_BLOCK_RE = re.compile(r"<ros2_control\b.*?</ros2_control>", re.S)


def _parse_blocks(text: str, path) -> list[tuple[str, set, set, int]] | None:
    """``(joint, command, state, line)`` of every ``<ros2_control>`` joint, parsed as XML (entities
    decoded, any quoting), or None when the file is not well-formed XML."""
    from setup_assist.model.xmlsafe import parse_xml

    try:
        root = parse_xml(text.encode("utf-8"), path, "ros2_control xacro").getroot()
    except ModelLoadError:
        return None
    out = []
    for block in root.iter("{*}ros2_control", "ros2_control"):
        for j in block.iter("joint"):
            name = j.get("name")
            if not name:
                continue
            cmd = {x.get("name") for x in j.iter("command_interface") if x.get("name")}
            st = {x.get("name") for x in j.iter("state_interface") if x.get("name")}
            out.append((name, cmd, st, j.sourceline or 1))
    return out


def read_ros2_control_interfaces(files) -> dict[str, tuple[set, set, str, int]]:
    """``{joint: (command interfaces, state interfaces, file, line)}`` of every ``<ros2_control>`` block."""
    out: dict[str, tuple[set, set, str, int]] = {}
    for f in files:
        text = read_text_lenient(f, "xml")
        if text is None:
            continue
        parsed = _parse_blocks(text, f)
        if parsed is not None:  # read as an XML parser (and so xacro, then MoveIt) reads it
            for name, cmd, st, line in parsed:
                if name in out:
                    cmd |= out[name][0]
                    st |= out[name][1]
                out[name] = (cmd, st, str(f), line)
            continue
        for b in _BLOCK_RE.finditer(text):  # not well-formed: the best guess of the regexes
            for m in _JOINT_RE.finditer(b.group(0)):
                name = m.group(1)
                body = m.group(3) or ""
                cmd = {x for k, x in _IFACE_RE.findall(body) if k == "command"}
                st = {x for k, x in _IFACE_RE.findall(body) if k == "state"}
                line = text.count("\n", 0, b.start() + m.start()) + 1
                if name in out:
                    c0, s0, _, _ = out[name]
                    cmd |= c0
                    st |= s0
                out[name] = (cmd, st, str(f), line)
    return out


def package_interfaces(layout, model=None) -> dict[str, JointInterfaces]:
    """The interfaces the controller manager gets for ``layout``'s package.

    With ``model`` (the description as loaded for the package): its expanded ``<ros2_control>``
    blocks, then the joints of the package's ``config/*.ros2_control.xacro`` files it did not
    read. Without: those files and the description file as raw XML.
    """
    cfg = layout.root / "config"
    own = sorted(cfg.glob("*.ros2_control.xacro")) if cfg.is_dir() else []
    out: dict[str, JointInterfaces] = {}
    if model is not None:
        out = description_interfaces(model)
        read = {str(Path(f).resolve()) for f in (model.source_files or (model.source_path,))}
        own = [f for f in own if str(f.resolve()) not in read]
    elif layout.urdf_path is not None:
        own.append(layout.urdf_path)
    for name, (cmd, st, f, line) in read_ros2_control_interfaces(own).items():
        out.setdefault(name, JointInterfaces(cmd, st, f, line))
    return out
