"""X3D's XML encoding (ISO/IEC 19776-1): the scene tree as UTF-8 XML."""

from __future__ import annotations

from lxml import etree

from ..scene import doctype


def encode(tree: etree._ElementTree, **settings) -> bytes:
    version = tree.getroot().get("version", "3.3")
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True, doctype=doctype(version))
