"""The curly-brace syntax that VRML97 (ISO/IEC 14772-1, 5) and X3D's ClassicVRML encoding (ISO/IEC 19776-2, 5) share.

Nodes as ``DEF name Type { field value ... }``, child nodes under the field they fill, ``USE name``,
ROUTE statements after the nodes. Field values are the XML attribute text itself wherever the two
syntaxes agree, which is every number list: a mesh's arrays are copied, never parsed. A Dialect says
what each encoding calls a node and a field, and what it leaves out.
"""

from __future__ import annotations

import re

from lxml import etree

from ..errors import ConversionError
from . import _typed as typed
from ._typed import Field

INDENT = "  "
# ISO/IEC 14772-1 5.3: a name starts with no digit, sign or point, and holds no quote, comma, point or bracket
_NAME = re.compile(r"[^\x00-\x20\x22\x23\x27\x2b\x2c\x2d\x2e\x30-\x39\x5b-\x5d\x7b\x7d\x7f]"
                   r"[^\x00-\x20\x22\x23\x27\x2c\x2e\x5b-\x5d\x7b\x7d\x7f]*")


class Dialect:
    """ClassicVRML as it is: the XML encoding's node and field names, every field kept."""

    def node_type(self, element: etree._Element) -> str:
        return element.tag

    def field(self, element: etree._Element, field: Field) -> Field | None:
        """The field as written, or None to leave it out."""
        return field

    def node_field(self, element: etree._Element, name: str) -> str | None:
        """The name of a field that holds nodes, or None to leave it and its nodes out."""
        return name

    def added_fields(self, element: etree._Element) -> list[Field]:
        """Fields to write that the element has no attribute for."""
        return []

    def name(self, name: str) -> str:
        """A DEF name as written, in DEF, USE and ROUTE alike."""
        return name


def nodes(elements: list[etree._Element], dialect: Dialect, depth: int = 0) -> list[str]:
    """Text chunks of the nodes, each on its own lines."""
    out: list[str] = []
    for element in elements:
        out += node(element, dialect, depth)
    return out


def node(element: etree._Element, dialect: Dialect, depth: int) -> list[str]:
    typed.check_node(element)
    pad = INDENT * depth
    if element.get("USE") is not None:
        return [f"{pad}USE {identifier(dialect.name(element.get('USE')))}\n"]
    head = f"DEF {identifier(dialect.name(element.get('DEF')))} " if element.get("DEF") is not None else ""
    return [f"{pad}{head}{dialect.node_type(element)} {{\n", *body(element, dialect, depth + 1), f"{pad}}}\n"]


def body(element: etree._Element, dialect: Dialect, depth: int) -> list[str]:
    pad = INDENT * depth
    out: list[str] = []
    written = [dialect.field(element, field) for field in typed.fields(element)] + dialect.added_fields(element)
    for field in written:
        if field is not None:
            out += [f"{pad}{field.name} ", *value(field, element.tag), "\n"]
    for name, kind, children in typed.node_fields(element):
        field_name = dialect.node_field(element, name)
        if field_name is None:
            continue
        if kind == "SFNode":
            first = node(children[0], dialect, depth)
            out += [f"{pad}{field_name} {first[0].lstrip()}", *first[1:]]
        else:
            out += [f"{pad}{field_name} [\n", *nodes(children, dialect, depth + 1), f"{pad}]\n"]
    return out


def value(field: Field, node_type: str) -> list[str]:
    """A field's value in the curly-brace syntax, from its XML attribute text (ISO/IEC 19776-2, 5.3)."""
    kind, text = field.type, field.text
    if kind == "SFBool":
        return ["TRUE" if typed.sf_bool(field, node_type) else "FALSE"]
    if kind == "MFBool":
        return ["[ ", text.upper(), " ]"]
    if kind == "SFString":
        return [quote(text)]
    if kind == "MFString":
        # the XML attribute already holds the strings quoted and escaped as the classic syntax writes them
        return ["[ ", text if '"' in text else (quote(text) if text.strip() else ""), " ]"]
    if kind.startswith("MF"):
        return ["[ ", text.strip(), " ]"]
    return [text.strip()]


def quote(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def identifier(name: str) -> str:
    if not _NAME.fullmatch(name):
        raise ConversionError(f"DEF name {name!r} cannot be written as a VRML name (ISO/IEC 14772-1 5.3)")
    return name


def route_statements(root: etree._Element, dialect: Dialect) -> list[str]:
    """Every ROUTE of the tree as a top-level statement: VRML97 allows none inside a field's nodes."""
    out = []
    for route in typed.routes(root):
        from_node, from_field, to_node, to_field = typed.route_ends(route)
        out.append(f"ROUTE {identifier(dialect.name(from_node))}.{from_field} "
                   f"TO {identifier(dialect.name(to_node))}.{to_field}\n")
    return out
