"""Safe XML parsing: no entity expansion, no external entities, no network, line numbers kept."""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from setup_assist.errors import InputNotFoundError, ModelLoadError


def _parser() -> etree.XMLParser:
    return etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_blank_text=False,
    )


def read_text_file(path: Path, what: str = "robot description", *, named: bool = True) -> bytes:
    """Read ``path`` as bytes (capped before reading, see :mod:`setup_assist.readers`), refusing
    missing, empty and binary files with clear errors.

    Args:
        named: The user named the file on the command line (a FIFO or device is then read, capped).
    """
    from setup_assist.readers import read_capped

    data = read_capped(
        path, what=f"{what} file", kind="xml", error=ModelLoadError, missing=InputNotFoundError, named=named
    )
    check_xml_bytes(data, path, what)
    return data


def check_xml_bytes(data: bytes, path: str | Path, what: str = "robot description") -> None:
    """Refuse empty, oversized and binary inputs before they reach a parser."""
    from setup_assist.readers import cap_for

    if len(data) > cap_for("xml"):
        raise ModelLoadError(f"{what} is {len(data)} bytes; refusing XML over {cap_for('xml')} bytes", path=path)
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
