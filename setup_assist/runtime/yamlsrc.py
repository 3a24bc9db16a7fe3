"""YAML files with line numbers, so findings can point at ``file:line``.

:func:`read_yaml` parses a file with PyYAML's safe loader and records, for every mapping key
and sequence item, the 1-based line it starts on (keyed by its path of keys/indices), plus
duplicate keys (which PyYAML silently resolves to the last value).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from setup_assist.errors import ConfigPackageError
from setup_assist.readers import (
    YamlLimitError,
    check_yaml_limits,
    compose_yaml,
    construct_yaml,
    read_text_capped,
    yaml_error_message,
)

KeyPath = tuple[Any, ...]


@dataclass(frozen=True)
class YamlDoc:
    """A parsed YAML file.

    Attributes:
        path: File it was read from.
        data: The document (``None`` for an empty file).
        lines: ``{key path: 1-based line}`` for every mapping key and sequence item.
        duplicates: ``(key path, line)`` of keys that appear twice in one mapping.
    """

    path: str
    data: Any
    lines: dict[KeyPath, int] = field(default_factory=dict, repr=False)
    duplicates: tuple[tuple[KeyPath, int], ...] = ()

    def line(self, *keys: Any) -> int | None:
        """Line of the deepest known prefix of ``keys`` (None if not even the first is known)."""
        for n in range(len(keys), 0, -1):
            ln = self.lines.get(tuple(keys[:n]))
            if ln is not None:
                return ln
        return None

    def get(self, *keys: Any, default: Any = None) -> Any:
        """``data[k0][k1]...`` or ``default`` when any step is missing or not a mapping/list."""
        cur = self.data
        for k in keys:
            if isinstance(cur, dict) and k in cur:
                cur = cur[k]
            elif isinstance(cur, list) and isinstance(k, int) and 0 <= k < len(cur):
                cur = cur[k]
            else:
                return default
        return cur


def _walk(node: yaml.Node, path: KeyPath, lines: dict, dups: list) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: set = set()
        for k, v in node.value:
            key = k.value if isinstance(k, yaml.ScalarNode) else None
            if isinstance(k, yaml.ScalarNode):
                try:  # resolve 1, true, ... the way the constructor will
                    key = yaml.SafeLoader("").construct_object(k)
                except Exception:  # noqa: BLE001 - keep the raw text
                    key = k.value
            p = (*path, key)
            if key in seen:
                dups.append((p, k.start_mark.line + 1))
            seen.add(key)
            lines[p] = k.start_mark.line + 1
            _walk(v, p, lines, dups)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            p = (*path, i)
            lines[p] = v.start_mark.line + 1
            _walk(v, p, lines, dups)


def index_node(root: yaml.Node | None) -> tuple[dict[KeyPath, int], list[tuple[KeyPath, int]]]:
    """``(lines, duplicates)`` of a composed YAML node tree, whatever loader composed it.

    ``lines``: ``{key path: 1-based line}`` of every mapping key and sequence item;
    ``duplicates``: ``(key path, line of the repeated key)`` for keys that appear twice in one
    mapping (YAML loaders silently keep the last value).
    """
    lines: dict[KeyPath, int] = {}
    dups: list = []
    if root is not None:
        _walk(root, (), lines, dups)
    return lines, dups


def duplicate_keys(text: str, loader=yaml.SafeLoader) -> list[tuple[KeyPath, int]]:
    """``(key path, line)`` of every duplicate mapping key in YAML ``text``.

    Works from the composed node tree (no construction), so it sits on top of any loader class
    (pass it as ``loader``). Raises ``yaml.YAMLError`` for invalid YAML.
    """
    check_yaml_limits(text)  # the walk follows aliases: refuse bombs and deep nesting first
    return index_node(yaml.compose(text, Loader=loader))[1]


def parse_yaml_text(text: str, path: str) -> YamlDoc:
    """Parse YAML ``text`` (``path`` is used in messages).

    Raises:
        ConfigPackageError: the text is not valid YAML (with the parser's line).
    """
    try:
        root = compose_yaml(text, path)  # depth and alias-expansion limits first
        data = construct_yaml(root, path)
    except YamlLimitError as e:
        raise ConfigPackageError(e.message, path=path, line=e.line) from None
    except yaml.YAMLError as e:
        problem, line = yaml_error_message(e)
        raise ConfigPackageError(problem, path=path, line=line) from e
    lines, dups = index_node(root)
    return YamlDoc(path=path, data=data, lines=lines, duplicates=tuple(dups))


def read_yaml(path: str | Path) -> YamlDoc:
    """Read and parse a YAML file.

    Raises:
        ConfigPackageError: missing/unreadable file or invalid YAML.
    """
    p = Path(path)
    text = read_text_capped(p, what="file", kind="yaml", error=ConfigPackageError, errors="strict")
    return parse_yaml_text(text, str(p))
