"""The X3D scene tree read as typed fields, for the encodings that need each field's X3D type.

The XML encoding (ISO/IEC 19776-1) keeps every field as attribute text and says which field a child
node fills by its containerField, explicit or the node's default. The ClassicVRML, VRML97 and JSON
encoders read it through this module: a node's fields with their X3D types (ISO/IEC 19775-1, 5),
and its child nodes grouped by the field they fill. The types and default containerFields come from
schemas/x3d-fields.tsv and schemas/x3d-nodes.tsv; an attribute or node the tables do not know is an
error naming it, never a guess.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from lxml import etree

from .. import tables
from ..errors import ConversionError

# XML encoding syntax rather than fields: they say how the node is written, not what it holds
SYNTAX = frozenset({"DEF", "USE", "containerField"})
NODE_TYPES = frozenset({"SFNode", "MFNode"})
# SF types whose value is several numbers (an array in JSON)
VECTOR_TYPES = frozenset({"SFVec2f", "SFVec2d", "SFVec3f", "SFVec3d", "SFVec4f", "SFVec4d", "SFColor", "SFColorRGBA",
                          "SFRotation", "SFMatrix3f", "SFMatrix3d", "SFMatrix4f", "SFMatrix4d", "SFImage"})
_QUOTED = re.compile(r'"((?:[^"\\]|\\.)*)"', re.DOTALL)
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)


@dataclass(frozen=True)
class Field:
    """One attribute of an element: the field's name, its X3D type, and its text as the XML holds it."""

    name: str
    type: str
    text: str

    @property
    def is_array(self) -> bool:
        """Written as a list: every MF type, and the SF types of more than one number."""
        return self.type.startswith("MF") or self.type in VECTOR_TYPES


def elements(element: etree._Element) -> list[etree._Element]:
    """The element children, without comments and processing instructions."""
    return [child for child in element if isinstance(child.tag, str)]


def is_node(element: etree._Element) -> bool:
    return element.tag in tables.x3d_nodes()


def check_node(element: etree._Element) -> None:
    if not is_node(element):
        raise ConversionError(f"no X3D node type {element.tag} is known (schemas/x3d-nodes.tsv)")


def field_type(node: str, name: str) -> str:
    known = tables.x3d_field_types().get(node, {})
    if name not in known:
        raise ConversionError(f"{node} field {name}: no X3D type is known for it (schemas/x3d-fields.tsv)")
    return known[name].type


def attribute_name(element: etree._Element, key: str) -> str:
    """An attribute's name as the XML document spells it: {namespace}name becomes prefix:name."""
    if not key.startswith("{"):
        return key
    namespace, _, local = key[1:].partition("}")
    prefix = next((p for p, uri in element.nsmap.items() if uri == namespace and p), None)
    return f"{prefix}:{local}" if prefix else local


def fields(element: etree._Element) -> list[Field]:
    """The element's attributes as typed fields, in document order, DEF, USE and containerField left out."""
    typed = []
    for key, text in element.attrib.items():
        name = attribute_name(element, key)
        if name in SYNTAX:
            continue
        kind = field_type(element.tag, name)
        if kind in NODE_TYPES:
            raise ConversionError(f"{element.tag} field {name} holds nodes, and nodes cannot be attribute text")
        typed.append(Field(name, kind, text))
    return typed


def container(element: etree._Element) -> str:
    """The field of its parent a child node fills: its containerField, else its node type's default."""
    check_node(element)
    return element.get("containerField") or tables.x3d_nodes()[element.tag].container


def node_fields(element: etree._Element) -> list[tuple[str, str, list[etree._Element]]]:
    """The element's child nodes by the field they fill, as (field, SFNode or MFNode, nodes).

    Fields come in the order their first node appears, and nodes keep their order within a field,
    so a DEF that comes before its USEs in the XML still does in every field-by-field encoding.
    """
    grouped: dict[str, list[etree._Element]] = {}
    for child in elements(element):
        if child.tag == "ROUTE":
            continue
        grouped.setdefault(container(child), []).append(child)
    out = []
    for name, nodes in grouped.items():
        kind = field_type(element.tag, name)
        if kind not in NODE_TYPES:
            raise ConversionError(f"{element.tag} field {name} is an {kind}, so no {nodes[0].tag} node can fill it")
        if kind == "SFNode" and len(nodes) > 1:
            raise ConversionError(f"{element.tag} field {name} is an SFNode, but {len(nodes)} nodes fill it")
        out.append((name, kind, nodes))
    return out


def routes(element: etree._Element) -> list[etree._Element]:
    """Every ROUTE under the element, in document order."""
    return list(element.iter("ROUTE"))


def route_ends(route: etree._Element) -> tuple[str, str, str, str]:
    for name in route.attrib:
        field_type("ROUTE", attribute_name(route, name))
    ends = tuple(route.get(k) for k in ("fromNode", "fromField", "toNode", "toField"))
    if None in ends:
        raise ConversionError(f"a ROUTE lacks one of fromNode, fromField, toNode and toField: {dict(route.attrib)}")
    return ends


def mf_strings(text: str) -> list[str]:
    """An MFString's strings from its XML attribute text: each quoted, with backslash escapes.

    Text with no quotes at all is taken as one string, as browsers read an unquoted url.
    """
    if '"' not in text:
        return [text] if text.strip() else []
    return [_ESCAPE.sub(r"\1", s) for s in _QUOTED.findall(text)]


def sf_bool(field: Field, node: str) -> bool:
    value = field.text.strip()
    if value not in ("true", "false"):
        raise ConversionError(f"{node} field {field.name} is an SFBool, but its value is {value!r}, not true or false")
    return value == "true"
