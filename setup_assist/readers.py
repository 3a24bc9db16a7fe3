"""Reading untrusted input: capped byte reads, and the one YAML and one JSON loader of the project.

Every file the tool reads goes through :func:`read_capped`, which checks the size *before*
reading (``stat``), never reads more than the cap (a file that grows while read, or a pipe), and
refuses directories, FIFOs, sockets and devices unless the user named the file on the command
line (``named=True``; then it is read, up to the cap). The caps (:data:`CAPS`) can be raised for
all kinds at once with the environment variable ``SETUP_ASSIST_READ_CAP_MB``.

:func:`load_yaml` is a PyYAML safe load with limits checked on the event stream before any
object is built: nesting depth (:data:`YAML_MAX_DEPTH`), the size of the document with every
alias expanded (:data:`YAML_MAX_NODES`, so a 1 KB "billion laughs" is refused in
milliseconds), recursive aliases, and integers beyond 64 bits (which MoveIt's parameter types
cannot hold either). :func:`load_json` has the same depth and integer rules.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from setup_assist.errors import SetupAssistError

MiB = 1 << 20

#: Size caps [bytes] by kind of input.
CAPS: dict[str, int] = {
    "xml": 64 * MiB,  # URDF, xacro (each include), SRDF, package.xml
    "mesh": 256 * MiB,  # STL / DAE / OBJ
    "yaml": 16 * MiB,  # package YAML, spec, scene
    "json": 64 * MiB,  # manifests, decomposition.json, --json results read back
    "text": 16 * MiB,  # launch files, CMakeLists.txt and other text scanned with regexes
}
#: Deepest nesting of mappings/sequences accepted in YAML and JSON.
YAML_MAX_DEPTH = 64
#: Most nodes a YAML document may have once every alias is expanded.
YAML_MAX_NODES = 500_000
#: Integers outside this range are refused (ROS parameters are int64).
INT_LIMIT = 2**63

_ENV_CAP = "SETUP_ASSIST_READ_CAP_MB"


class InputTooLargeError(SetupAssistError):
    """An input file exceeds its size cap (or is an unbounded stream)."""


def cap_for(kind: str) -> int:
    """The byte cap for inputs of ``kind`` (see :data:`CAPS`), raised by ``SETUP_ASSIST_READ_CAP_MB``."""
    cap = CAPS[kind]
    raw = os.environ.get(_ENV_CAP, "").strip()
    if raw:
        try:
            cap = max(cap, int(float(raw) * MiB))
        except (ValueError, OverflowError):
            pass
    return cap


def file_kind(mode: int) -> str | None:
    """What a non-regular file is, for messages (``a FIFO``); None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_capped(
    path: str | Path,
    *,
    what: str,
    kind: str = "text",
    error: type[SetupAssistError] = SetupAssistError,
    missing: type[SetupAssistError] | None = None,
    named: bool = False,
) -> bytes:
    """Read ``path`` as bytes, refusing it before reading if it is over the cap or not a file.

    Args:
        path: The file.
        what: Its role, for messages (``"robot description"``, ``"scene file"``, ...).
        kind: Key of :data:`CAPS`.
        error: Exception class for refusals.
        missing: Exception class for a missing file or a directory (default: ``error``).
        named: The user named this file on the command line: FIFOs and devices are then read
            (up to the cap) instead of refused.

    Raises:
        error: too large, a special file (unless ``named``), unreadable.
        missing: does not exist, or is a directory.
    """
    p = Path(path)
    missing = missing or error
    cap = cap_for(kind)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise missing(f"{what} does not exist", path=p) from None
    except OSError as e:
        raise missing(f"cannot read {what}: {e.strerror or e}", path=p) from None
    special = file_kind(st.st_mode)
    if special == "a directory":
        raise missing(f"{what} path is a directory, expected a file", path=p)
    if special and not named:
        raise error(
            f"{what} is {special}, not a regular file; refusing to read it. Inputs found through other "
            "files must be regular files (a FIFO or device can only be named on the command line)",
            path=p,
        )
    if not special and st.st_size > cap:
        raise InputTooLargeError(_too_large(what, st.st_size, cap), path=p)
    flags = os.O_RDONLY | getattr(os, "O_NOCTTY", 0) | (0 if special else getattr(os, "O_NONBLOCK", 0))
    try:
        fd = os.open(p, flags)
    except OSError as e:
        raise error(f"cannot read {what}: {e.strerror or e}", path=p) from None
    try:
        st2 = os.fstat(fd)
        if not special and not stat.S_ISREG(st2.st_mode):  # swapped after the stat
            raise error(f"{what} changed into {file_kind(st2.st_mode)} while being opened; refusing it", path=p)
        chunks: list[bytes] = []
        total = 0
        while True:
            b = os.read(fd, min(1 << 20, cap + 1 - total))
            if not b:
                break
            chunks.append(b)
            total += len(b)
            if total > cap:
                raise InputTooLargeError(_too_large(what, None, cap), path=p)
    except OSError as e:
        raise error(f"cannot read {what}: {e.strerror or e}", path=p) from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def _too_large(what: str, size: int | None, cap: int) -> str:
    have = f"is {size} bytes" if size is not None else "is larger than the cap (or an endless stream)"
    return (
        f"{what} {have}; refusing inputs over {cap // MiB} MiB. If the file is genuine, raise the cap "
        f"with {_ENV_CAP}=MEGABYTES"
    )


def decode_utf8(data: bytes, path: str | Path, error: type[SetupAssistError] = SetupAssistError) -> str:
    """``data`` as UTF-8 text, or ``error`` naming the line of the first invalid byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise error(
            f"not UTF-8 text (invalid byte 0x{data[e.start]:02x} at offset {e.start}); save the file as UTF-8",
            path=path,
            line=line,
        ) from None


def read_text_capped(path: str | Path, *, errors: str = "replace", **kw: Any) -> str:
    """:func:`read_capped`, decoded as UTF-8 (``errors`` as for :meth:`bytes.decode`; ``"strict"``
    raises the ``error`` class given, naming the line)."""
    data = read_capped(path, **kw)
    if errors == "strict":
        return decode_utf8(data, path, kw.get("error", SetupAssistError))
    return data.decode("utf-8", errors=errors)


# ---------------------------------------------------------------------------------------------
# YAML


class YamlLimitError(SetupAssistError):
    """A YAML or JSON document breaks a structural limit (depth, alias expansion, integer size)."""


#: The parser for events and nodes: libyaml's when PyYAML has it (same events, about 10x faster).
_FAST_LOADER: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader) if yaml.__with_libyaml__ else yaml.SafeLoader


def check_yaml_limits(text: str, path: str | Path | None = None) -> None:
    """Refuse YAML whose structure would exhaust the machine, before any object is built.

    Walks the event stream once (PyYAML's parser keeps an explicit stack, so deep nesting cannot
    overflow Python's), tracking depth and the expanded size of every anchored node, so an alias
    costs what its target expands to.

    Raises:
        YamlLimitError: nesting deeper than :data:`YAML_MAX_DEPTH`, more than
            :data:`YAML_MAX_NODES` nodes once aliases are expanded, or an alias to a node
            that contains it; with the line.
        yaml.YAMLError: the text is not valid YAML (let the caller word it).
    """
    try:
        _walk_events(text, path)
    except yaml.YAMLError as e:  # libyaml has its own depth limit (1000): word it as ours
        if "nesting depth" not in str(e):
            raise
        raise YamlLimitError(
            f"YAML nested deeper than {YAML_MAX_DEPTH} levels; refusing it", path=path, line=yaml_error_message(e)[1]
        ) from None


def _walk_events(text: str, path: str | Path | None) -> None:
    sizes: dict[str, int] = {}
    stack: list[list[Any]] = []  # [anchor, node count so far] of each open collection
    total = 0
    open_anchors: set[str] = set()
    for ev in yaml.parse(text, Loader=_FAST_LOADER):
        line = ev.start_mark.line + 1 if ev.start_mark is not None else None
        if isinstance(ev, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            if len(stack) >= YAML_MAX_DEPTH:
                raise YamlLimitError(
                    f"YAML nested deeper than {YAML_MAX_DEPTH} levels; refusing it", path=path, line=line
                )
            stack.append([ev.anchor, 1])
            if ev.anchor:
                open_anchors.add(ev.anchor)
            continue
        if isinstance(ev, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            anchor, n = stack.pop()
            if anchor:
                sizes[anchor] = n
                open_anchors.discard(anchor)
            cost = n
        elif isinstance(ev, yaml.ScalarEvent):
            cost = 1
            if ev.anchor:
                sizes[ev.anchor] = 1
        elif isinstance(ev, yaml.AliasEvent):
            if ev.anchor in open_anchors:
                raise YamlLimitError(
                    f"recursive YAML alias *{ev.anchor} (a node that contains itself); refusing it",
                    path=path,
                    line=line,
                )
            cost = sizes.get(ev.anchor, 1)
        else:
            continue
        if stack:
            stack[-1][1] += cost
            if stack[-1][1] > YAML_MAX_NODES:
                raise _bomb(path, line)
        else:
            total += cost
        if total > YAML_MAX_NODES:
            raise _bomb(path, line)


def _bomb(path: str | Path | None, line: int | None) -> YamlLimitError:
    return YamlLimitError(
        f"YAML expands to more than {YAML_MAX_NODES} nodes through aliases (an alias bomb?); refusing it",
        path=path,
        line=line,
    )


class _LimitedSafeLoader(yaml.SafeLoader):
    """SafeLoader whose integers stay within 64 bits (checked on the text, before ``int()``)."""


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    raw = str(node.value)
    digits = raw.lstrip("+-").replace("_", "")
    if len(digits) > 40:  # far beyond 2**63 in any base: do not even convert (int() of 5,000 digits raises)
        raise YamlLimitError(
            f"integer of {len(digits)} digits is out of range (ROS parameters are 64-bit)",
            line=node.start_mark.line + 1,
        )
    v = yaml.SafeLoader.construct_yaml_int(loader, node)
    if not -INT_LIMIT <= v < INT_LIMIT:
        raise YamlLimitError(
            f"integer {raw} is out of range (ROS parameters are 64-bit)", line=node.start_mark.line + 1
        )
    return v


_LimitedSafeLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def limited_loader(base: type = yaml.SafeLoader) -> type:
    """A subclass of the SafeLoader subclass ``base`` with the 64-bit integer rule."""
    if base is yaml.SafeLoader:
        return _LimitedSafeLoader
    cls = type(f"Limited{base.__name__}", (base,), {})
    cls.add_constructor("tag:yaml.org,2002:int", _construct_int)
    return cls


def compose_yaml(text: str, path: str | Path | None = None) -> yaml.Node | None:
    """The node graph of YAML ``text`` (None when empty), after :func:`check_yaml_limits`.

    Raises:
        YamlLimitError: see :func:`check_yaml_limits`.
        yaml.YAMLError: invalid YAML, or more than one document.
    """
    check_yaml_limits(text, path)
    return yaml.compose(text, Loader=_FAST_LOADER)


def construct_yaml(node: yaml.Node | None, path: str | Path | None = None, *, loader: type = yaml.SafeLoader) -> Any:
    """Python objects of a node graph from :func:`compose_yaml`, built by the SafeLoader
    subclass ``loader`` with the 64-bit integer rule.

    Raises:
        YamlLimitError: an out-of-range integer (path and line set).
        yaml.YAMLError: a value the safe constructor rejects.
    """
    if node is None:
        return None
    inst = limited_loader(loader)("")
    try:
        return inst.construct_document(node)
    except YamlLimitError as e:
        raise YamlLimitError(e.message, path=path, line=e.line) from None
    finally:
        inst.dispose()


def load_yaml(text: str, path: str | Path | None = None, *, loader: type = yaml.SafeLoader) -> Any:
    """Parse YAML ``text`` safely: :func:`compose_yaml` (limits first), then :func:`construct_yaml`.

    Args:
        text: The document.
        path: For messages.
        loader: A :class:`yaml.SafeLoader` subclass (e.g. one that records lines).

    Raises:
        YamlLimitError: see :func:`check_yaml_limits`, or an out-of-range integer (path set).
        yaml.YAMLError: invalid YAML.
    """
    return construct_yaml(compose_yaml(text, path), path, loader=loader)


def yaml_error_message(e: yaml.YAMLError) -> tuple[str, int | None]:
    """``(problem, line)`` of a PyYAML error, for messages that point at the line."""
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    line = mark.line + 1 if mark is not None else None
    problem = getattr(e, "problem", None) or str(e).splitlines()[0]
    return f"invalid YAML: {problem}", line


# ---------------------------------------------------------------------------------------------
# JSON

_JSON_STR = re.compile(rb'"(?:[^"\\]|\\.)*"', re.S)


def json_depth(data: bytes) -> int:
    """Deepest nesting of ``[``/``{`` in JSON ``data`` (strings skipped), computed without recursion."""
    import numpy as np

    stripped = _JSON_STR.sub(b'""', data)
    a = np.frombuffer(stripped, dtype=np.uint8)
    step = np.isin(a, (ord("["), ord("{"))).astype(np.int64) - np.isin(a, (ord("]"), ord("}"))).astype(np.int64)
    return int(np.cumsum(step).max()) if len(step) else 0


def _json_int(s: str) -> int:
    if len(s.lstrip("-")) > 40:
        raise YamlLimitError(f"integer of {len(s)} digits is out of range (64-bit)")
    v = int(s)
    if not -INT_LIMIT <= v < INT_LIMIT:
        raise YamlLimitError(f"integer {s} is out of range (64-bit)")
    return v


def load_json(data: bytes | str, path: str | Path | None = None) -> Any:
    """Parse JSON with the depth and 64-bit integer limits of :func:`load_yaml`.

    Raises:
        YamlLimitError: too deep, out-of-range integer (path set).
        ValueError: invalid JSON or not UTF-8 (``json.JSONDecodeError`` has ``lineno``).
    """
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if json_depth(raw) > YAML_MAX_DEPTH:
        raise YamlLimitError(f"JSON nested deeper than {YAML_MAX_DEPTH} levels; refusing it", path=path)
    try:
        return json.loads(raw, parse_int=_json_int)
    except YamlLimitError as e:
        raise YamlLimitError(e.message, path=path) from None
    except RecursionError:  # pragma: no cover - json_depth bounds the depth first
        raise YamlLimitError("JSON nested too deeply; refusing it", path=path) from None


def json_error_message(e: ValueError) -> tuple[str, int | None]:
    """``(problem, line)`` of a JSON decoding error."""
    if isinstance(e, json.JSONDecodeError):
        return f"not valid JSON: {e.msg} (column {e.colno})", e.lineno
    return f"not valid JSON: {e}", None


def read_json_file(
    path: str | Path,
    *,
    what: str,
    error: type[SetupAssistError] = SetupAssistError,
    missing: type[SetupAssistError] | None = None,
    named: bool = False,
) -> Any:
    """Read (capped) and parse (:func:`load_json`) a JSON file; every failure is ``error`` with the line."""
    data = read_capped(path, what=what, kind="json", error=error, missing=missing, named=named)
    try:
        return load_json(data, path)
    except YamlLimitError as e:
        raise error(e.message, path=path) from None
    except ValueError as e:  # JSONDecodeError, UnicodeDecodeError
        msg, line = json_error_message(e)
        raise error(msg, path=path, line=line) from None


def read_text_lenient(path: str | Path, kind: str = "text") -> str | None:
    """For optional scans (a package name, a robot name in a launch file): the file as text
    (capped, undecodable bytes replaced), or None if it is missing, too large, special or unreadable."""
    try:
        return read_capped(path, what="file", kind=kind).decode("utf-8", errors="replace")
    except SetupAssistError:
        return None
