"""The spec file's YAML: a safe loader that remembers the line of every key and item.

Mappings load as :class:`_Map` (a dict with ``line`` and ``key_lines``), sequences as
:class:`_Seq` (a list with ``line`` and ``item_lines``); duplicate and non-scalar keys are
refused with their line. Limits on depth, aliases and integers come from
:func:`setup_assist.readers.load_yaml`.
"""

from __future__ import annotations

from typing import Any

import yaml

from setup_assist.errors import SpecError


class _Map(dict):
    """A mapping that remembers the line of each key (1-based) and its own line."""

    line: int | None = None
    key_lines: dict


class _Seq(list):
    line: int | None = None
    item_lines: list


class _LineLoader(yaml.SafeLoader):
    pass


def _construct_map(loader: _LineLoader, node: yaml.MappingNode) -> _Map:
    m = _Map()
    m.line = node.start_mark.line + 1
    m.key_lines = {}
    for knode, vnode in node.value:
        k = loader.construct_object(knode, deep=True)
        if isinstance(k, (list, dict)):
            raise SpecError("a mapping key must be a plain value", line=knode.start_mark.line + 1)
        if k in m:
            raise SpecError(f"duplicate key {k!r}", line=knode.start_mark.line + 1)
        m[k] = loader.construct_object(vnode, deep=True)
        m.key_lines[k] = knode.start_mark.line + 1
    return m


def _construct_seq(loader: _LineLoader, node: yaml.SequenceNode) -> _Seq:
    s = _Seq(loader.construct_object(n, deep=True) for n in node.value)
    s.line = node.start_mark.line + 1
    s.item_lines = [n.start_mark.line + 1 for n in node.value]
    return s


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_map)
_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_seq)


def _line(obj: Any, key: Any = None) -> int | None:
    if key is not None and isinstance(obj, _Map):
        return obj.key_lines.get(key, obj.line)
    return getattr(obj, "line", None)
