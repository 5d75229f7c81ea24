"""X3D's ClassicVRML encoding (ISO/IEC 19776-2): the scene tree as .x3dv text, and back.

The header line carries the tree's X3D version; PROFILE, COMPONENT, UNIT and META statements carry
its head; then the nodes, then the ROUTEs.
"""

from __future__ import annotations

import re
from pathlib import Path

from lxml import etree

from ..errors import ConversionError
from . import _classic as classic
from . import _classic_reader as reading
from . import _typed as typed

HEAD_STATEMENTS = ("component", "unit", "meta")
HEADER = re.compile(r"#X3D V(\d+\.\d+) utf8\b")
WHAT = "ClassicVRML"


def encode(tree: etree._ElementTree, **settings) -> bytes:
    root = tree.getroot()
    dialect = classic.Dialect()
    chunks = [*header(root), "\n"]
    scene = root.find("Scene")
    if scene is not None:
        chunks += classic.nodes([e for e in typed.elements(scene) if e.tag != "ROUTE"], dialect)
        routes = classic.route_statements(scene, dialect)
        chunks += ["\n", *routes] if routes else []
    return "".join(chunks).encode("utf-8")


def header(root: etree._Element) -> list[str]:
    """The header line and the head's statements (ISO/IEC 19776-2, 6.2 and 7)."""
    for key in root.attrib:
        typed.field_type("X3D", typed.attribute_name(root, key))
    version = root.get("version", "3.3")
    lines = [f"#X3D V{version} utf8\n", f"PROFILE {root.get('profile', 'Full')}\n"]
    head = root.find("head")
    statements = typed.elements(head) if head is not None else []
    for kind in HEAD_STATEMENTS:
        for statement in (s for s in statements if s.tag == kind):
            lines.append(head_statement(statement))
    unknown = [s.tag for s in statements if s.tag not in HEAD_STATEMENTS]
    if unknown:
        raise ConversionError(f"the X3D head holds {unknown[0]}, which has no ClassicVRML statement")
    return lines


def head_statement(statement: etree._Element) -> str:
    values = {f.name: f for f in typed.fields(statement)}
    if statement.tag == "component":
        return f"COMPONENT {values['name'].text}:{values['level'].text.strip()}\n"
    if statement.tag == "unit":
        return f"UNIT {values['category'].text} {values['name'].text} {values['conversionFactor'].text.strip()}\n"
    name, content = values.get("name"), values.get("content")
    return f"META {classic.quote(name.text if name else '')} {classic.quote(content.text if content else '')}\n"


def read(path: str | Path) -> etree._ElementTree:
    """A .x3dv file as the XML encoding's tree (formats._classic_reader), with its header's version
    and its PROFILE, COMPONENT, UNIT and META statements in the X3D element and its head."""
    source = str(path)
    text = reading.read_text(reading.file_bytes(path), source, WHAT)
    header = HEADER.match(text)
    if header is None:
        raise ConversionError(f"not {WHAT}: the first line is not '#X3D V3.3 utf8' (or another version)", source, 1)
    tree, head, scene = reading.x3d_tree(header.group(1))
    reading.Reader(text, source, reading.Names(), WHAT).statements(scene, head)
    return tree
