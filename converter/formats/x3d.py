"""X3D's XML encoding (ISO/IEC 19776-1): the scene tree as UTF-8 XML, and back.

Documents are read without expanding entities, without a DTD and without network access, so a
hostile file can neither read local files nor call out.
"""

from __future__ import annotations

from pathlib import Path

from lxml import etree

from ..errors import ConversionError
from ..scene import doctype


def encode(tree: etree._ElementTree, **settings) -> bytes:
    version = tree.getroot().get("version", "3.3")
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True, doctype=doctype(version))


def write(tree: etree._ElementTree, file, **settings) -> None:
    """encode's bytes written into an open binary file as they are made, never held whole."""
    version = tree.getroot().get("version", "3.3")
    tree.write(file, xml_declaration=True, encoding="UTF-8", pretty_print=True, doctype=doctype(version))


def safe_parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=True)


def read(path: str | Path) -> etree._ElementTree:
    try:
        return etree.parse(str(path), safe_parser())
    except OSError as e:
        raise ConversionError(f"cannot read: {e}", str(path)) from None
    except etree.XMLSyntaxError as e:
        raise ConversionError(f"not well-formed XML: {e.msg}", str(path), e.lineno) from None
