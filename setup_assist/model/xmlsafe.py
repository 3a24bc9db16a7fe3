"""Safe XML parsing: no entity expansion, no external entities, no network, line numbers kept."""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from setup_assist.errors import InputNotFoundError, ModelLoadError

_MAX_BYTES = 512 * 1024 * 1024


def _parser() -> etree.XMLParser:
    return etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_blank_text=False,
    )


def read_text_file(path: Path, what: str = "robot description") -> bytes:
    """Read ``path`` as bytes, refusing missing, empty and binary files with clear errors."""
    if not path.exists():
        raise InputNotFoundError(f"{what} file does not exist", path=path)
    if path.is_dir():
        raise InputNotFoundError(f"{what} path is a directory, expected a file", path=path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputNotFoundError(f"cannot read {what}: {e.strerror}", path=path) from e
    check_xml_bytes(data, path, what)
    return data


def check_xml_bytes(data: bytes, path: str | Path, what: str = "robot description") -> None:
    """Refuse empty, oversized and binary inputs before they reach a parser."""
    if len(data) > _MAX_BYTES:
        raise ModelLoadError(f"{what} is {len(data)} bytes; refusing files over {_MAX_BYTES} bytes", path=path)
    if not data.strip():
        raise ModelLoadError(f"{what} is empty; expected a URDF <robot> document (or xacro)", path=path)
    head = data[:4096]
    if b"\x00" in head:
        raise ModelLoadError(
            f"{what} looks like a binary file (it contains NUL bytes), not XML; "
            "pass the .urdf or .xacro file, not a mesh or archive",
            path=path,
        )


def parse_xml(data: bytes, path: str | Path, what: str = "robot description") -> etree._ElementTree:
    """Parse ``data`` safely and return the tree (elements keep ``sourceline``).

    Raises:
        ModelLoadError: malformed XML (with the parser's line), or a DTD declaring entities
            (entity expansion and external entities are refused, never evaluated).
    """
    check_xml_bytes(data, path, what)
    try:
        tree = etree.ElementTree(etree.fromstring(data, _parser()))
    except etree.XMLSyntaxError as e:
        line = e.position[0] if e.position else e.lineno
        msg = e.msg if hasattr(e, "msg") and e.msg else str(e)
        raise ModelLoadError(f"malformed XML: {msg}. Fix the XML syntax at this line", path=path, line=line) from e
    except ValueError as e:  # e.g. unicode strings with encoding declarations
        raise ModelLoadError(f"cannot parse XML: {e}", path=path) from e
    dtd = tree.docinfo.internalDTD
    if dtd is not None:
        entities = list(dtd.iterentities())
        if entities:
            names = ", ".join(sorted({e.name for e in entities}))
            raise ModelLoadError(
                f"the document declares XML entities ({names}) in a <!DOCTYPE>; entity expansion and "
                "external entities are refused for safety (billion-laughs / XXE). Remove the DOCTYPE",
                path=path,
                line=1,
            )
    return tree
