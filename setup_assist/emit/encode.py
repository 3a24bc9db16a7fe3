"""Encode untrusted strings (robot, joint, link, group, controller names, spec text) for the
format they land in: XML, xacro, YAML keys, Python launch files.

Every template prints names through one of these (as jinja filters, see
:mod:`setup_assist.emit.render`), so a name with a newline, a quote, a brace, ``${...}`` or
``--`` reads back as the same name, and the generated package loads. A name a format cannot
hold (a control character in XML, a YAML key over 1,024 characters) is refused with
:class:`~setup_assist.names.UnsafeNameError` naming it, before anything is written.
"""

from __future__ import annotations

import re

from setup_assist.emit.yamlfmt import yaml_scalar
from setup_assist.names import UnsafeNameError

#: Characters XML 1.0 cannot hold at all (not even as ``&#...;``).
_XML_ILLEGAL_RE = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")
_XML_ESC = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\t": "&#9;", "\n": "&#10;", "\r": "&#13;"}
_XML_ESC_RE = re.compile('[&<>"\t\n\r]')
#: A run of ``$`` that xacro would read as the start of ``${...}`` / ``$(...)``.
_XACRO_DOLLAR_RE = re.compile(r"(\$+)(?=[{(])")
#: PyYAML refuses an implicit mapping key longer than this (in characters, quotes included).
YAML_KEY_MAX = 1024



def _escape_code(c: int) -> str:
    """A code point as a Python/YAML-style escape: ``\\xHH``, ``\\uHHHH`` or ``\\UHHHHHHHH``."""
    if c < 0x100:
        return f"\\x{c:02x}"
    return f"\\u{c:04x}" if c < 0x10000 else f"\\U{c:08x}"

def _short(s: str) -> str:
    return repr(s if len(s) <= 60 else s[:57] + "...")


def xml(s: object) -> str:
    """Text for an XML attribute value or element text: ``& < > "`` escaped, and tab, newline,
    CR as character references (an attribute keeps them, instead of reading them as spaces)."""
    s = str(s)
    m = _XML_ILLEGAL_RE.search(s)
    if m:
        raise UnsafeNameError(
            f"{_short(s)} contains U+{ord(m.group()):04X}, which XML (URDF, SRDF, package.xml) cannot hold; "
            "remove it from the robot description or spec"
        )
    return _XML_ESC_RE.sub(lambda x: _XML_ESC[x.group()], s)


def xacro(s: object) -> str:
    """Like :func:`xml`, for a xacro file: also ``${`` / ``$(`` doubled to ``$${`` / ``$$(`` so xacro
    prints them instead of evaluating them."""
    return _XACRO_DOLLAR_RE.sub(r"$\1", xml(s))


_FIND_RE = re.compile(r"^\$\(find ([^)]*)\)/")


def xacro_include(location: str) -> str:
    """An include ``filename``: a leading ``$(find PKG)/`` is kept as xacro code, the rest escaped.

    Raises:
        UnsafeNameError: ``PKG`` is not a plain package name (it would change the expression).
    """
    m = _FIND_RE.match(location)
    if not m:
        return xacro(location)
    pkg = m.group(1)
    if not re.fullmatch(r"[A-Za-z0-9_-]+", pkg):
        raise UnsafeNameError(
            f"package name {_short(pkg)} cannot be written in a xacro $(find ...); rename the package"
        )
    return f"$(find {pkg})/" + xacro(location[m.end() :])


def xacro_string(s: object) -> str:
    """A Python string literal for inside a xacro ``${...}`` expression.

    Every character but ``[A-Za-z0-9_ .-]`` is written as a ``\\x``/``\\u``/``\\U`` escape, so the
    literal holds no ``}`` (which would end the expression), quote, ``$`` or XML markup.
    """
    out = []
    for ch in str(s):
        c = ord(ch)
        if ch.isascii() and (ch.isalnum() or ch in "_ .-"):
            out.append(ch)
        else:
            out.append(_escape_code(c))
    return "'" + "".join(out) + "'"


def xml_comment(s: object) -> str:
    """Text safe inside ``<!-- -->``: no ``--``, no trailing ``-``, no line breaks."""
    s = re.sub(r"[\x00-\x1f\x7f]", " ", str(s))
    s = s.replace("--", "- -").replace("--", "- -")
    return s + " " if s.endswith("-") else s


def yaml_comment(s: object) -> str:
    """Text safe in a ``# ...`` YAML comment (no line break can end the comment early)."""
    return re.sub(r"[\x00-\x1f\x7f\x85\u2028\u2029]", " ", str(s))


def yaml_key(s: object) -> str:
    """A mapping key: :func:`~setup_assist.emit.yamlfmt.yaml_scalar`, refused over 1,024 characters."""
    text = yaml_scalar(s)
    if len(text) > YAML_KEY_MAX:
        raise UnsafeNameError(
            f"name {_short(str(s))} is {len(text)} characters as a YAML key; YAML (and so MoveIt's "
            f"parameter files) allows at most {YAML_KEY_MAX}: shorten it"
        )
    return text


def python_string(s: object) -> str:
    """A double-quoted Python string literal for a launch file: printable ASCII as is, every
    other character as an escape (``\\n``, ``\\xNN``, ``\\uNNNN``, ``\\UNNNNNNNN``)."""
    out = []
    for ch in str(s):
        c = ord(ch)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 0x20 <= c < 0x7F:
            out.append(ch)
        elif ch == "\n":
            out.append("\\n")
        else:
            out.append(_escape_code(c))
    return '"' + "".join(out) + '"'


def macro_name(robot_name: str) -> str:
    """The xacro macro of ``<robot>.ros2_control.xacro``: ``<robot>_ros2_control`` as MSA names it,
    made a valid xacro macro name: only ``[A-Za-z0-9_-]`` (xacro reserves ``.`` for namespaces),
    starting with a letter or ``_`` (a robot called ``2dof_planar`` gets ``robot_2dof_planar_ros2_control``)."""
    name = re.sub(r"[^A-Za-z0-9_-]", "_", robot_name)
    if not re.match(r"[A-Za-z_]", name):
        name = f"robot_{name}"
    return f"{name}_ros2_control"
