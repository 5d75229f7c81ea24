"""X3D's JSON encoding (ISO/IEC 19776-5, the Web3D X3D JSON Encoding): the scene tree as .x3dj or .json.

Every field is an "@name" member with a typed JSON value: numbers, booleans, arrays of numbers for
vectors and MF types, arrays of strings for MFString. Child nodes are "-field" members, an object
for an SFNode field and an array for an MFNode one. ROUTEs stay where the XML has them, as
{"ROUTE": {...}} entries of a "-children" array.

A number list is the XML attribute text with commas for separators, spliced in as it is; Python's
C JSON parser checks it once, and only text that is not already JSON number syntax is rewritten.
"""

from __future__ import annotations

import json
import re

from lxml import etree

from .. import tables
from ..errors import ConversionError
from ..x3d_fields import mf_string
from . import _typed as typed
from ._typed import Field

_SEPARATORS = str.maketrans({" ": ",", "\t": ",", "\n": ",", "\r": ","})
# X3D writes numbers as C does; these are the forms JSON spells differently: +1, .5, 1., 007
_FIXES = (
    (re.compile(r"(?<![0-9eE.])\+"), ""),
    (re.compile(r"(?<![0-9])\.(?=[0-9])"), "0."),
    (re.compile(r"(?<=[0-9])\.(?![0-9])"), ""),
    (re.compile(r"(?<![0-9.eE])0+(?=[0-9])"), ""),
)
INDENT = " "


class Raw(str):
    """JSON text that is already valid and goes into the document as it is."""


def encode(tree: etree._ElementTree, **settings) -> bytes:
    return (dumps({"X3D": document(tree.getroot())}) + "\n").encode("utf-8")


def document(root: etree._Element) -> dict:
    version = root.get("version", "3.3")
    out: dict = {"encoding": "UTF-8"}
    out.update(members(root))
    out["JSON schema"] = f"https://www.web3d.org/specifications/x3d-{version}-JSONSchema.json"
    head = root.find("head")
    if head is not None:
        out["head"] = head_members(head)
    scene = root.find("Scene")
    out["Scene"] = {"-children": children(scene)} if scene is not None else {}
    return out


def head_members(head: etree._Element) -> dict:
    """The head's statements, each kind as an array: "component", "unit", "meta"."""
    out: dict[str, list] = {}
    for statement in typed.elements(head):
        out.setdefault(statement.tag, []).append(members(statement))
    return out


def children(parent: etree._Element) -> list:
    return [{e.tag: members(e)} if e.tag == "ROUTE" else node(e) for e in typed.elements(parent)]


def node(element: etree._Element) -> dict:
    typed.check_node(element)
    if element.get("USE") is not None:
        return {element.tag: {"@USE": element.get("USE")}}
    body: dict = {"@DEF": element.get("DEF")} if element.get("DEF") is not None else {}
    body.update(members(element))
    for name, kind, nodes in typed.node_fields(element):
        body["-" + name] = node(nodes[0]) if kind == "SFNode" else [node(n) for n in nodes]
    routes = [e for e in typed.elements(element) if e.tag == "ROUTE"]
    if routes:
        body.setdefault("-children", []).extend({"ROUTE": members(r)} for r in routes)
    return {element.tag: body}


def members(element: etree._Element) -> dict:
    """The element's fields as "@name": value members."""
    return {"@" + f.name: value(f, element.tag) for f in typed.fields(element)}


def value(field: Field, node_type: str) -> bool | str | list | Raw:
    kind = field.type
    if kind == "SFBool":
        return typed.sf_bool(field, node_type)
    if kind == "MFBool":
        return [typed.sf_bool(Field(field.name, "SFBool", t), node_type) for t in field.text.split()]
    if kind == "SFString":
        return field.text
    if kind == "MFString":
        return typed.mf_strings(field.text)
    return numbers(field, node_type)


def numbers(field: Field, node_type: str) -> Raw:
    """A numeric field's value as JSON: the attribute's own digits, one array or one number."""
    text = field.text.strip().translate(_SEPARATORS)
    if ",," in text:
        text = re.sub(",{2,}", ",", text)
    if not _is_json(text, field.is_array):
        for pattern, replacement in _FIXES:
            text = pattern.sub(replacement, text)
        if not _is_json(text, field.is_array):
            raise ConversionError(f"{node_type} field {field.name} is an {field.type}, but its value is not "
                                  f"{'a list of numbers' if field.is_array else 'one number'}: {field.text[:60]!r}")
    return Raw(f"[{text}]" if field.is_array else text)


def _is_json(text: str, array: bool) -> bool:
    # json.loads accepts NaN and Infinity, which JSON itself does not
    if "N" in text or "I" in text:
        return False
    try:
        parsed = json.loads(f"[{text}]")
    except ValueError:
        return False
    return array or len(parsed) == 1


def dumps(value: object, depth: int = 0) -> str:
    """JSON text, one member or item a line, Raw values as they are."""
    if isinstance(value, Raw):
        return value
    pad, inner = INDENT * depth, INDENT * (depth + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {dumps(v, depth + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if not value or not any(isinstance(v, (dict, list)) for v in value):
            return json.dumps(value, ensure_ascii=False)
        return "[\n" + ",\n".join(inner + dumps(v, depth + 1) for v in value) + "\n" + pad + "]"
    return json.dumps(value, ensure_ascii=False)


NAMESPACES = {"": None, "xsd": "http://www.w3.org/2001/XMLSchema-instance"}  # prefixes of "@" members read


class _Number(str):
    """A JSON number as its text: the XML attribute gets the digits the file has."""


def read(path) -> etree._ElementTree:
    """A .x3dj or .json file as the XML encoding's tree: "@" members as attribute text, "-" members
    as child elements with their containerField where it is not their type's default, and ROUTEs
    where they stand."""
    from ._classic_reader import file_bytes

    source = str(path)
    try:
        document = json.loads(file_bytes(path), parse_float=_Number, parse_int=_Number)
    except (ValueError, UnicodeDecodeError) as e:
        raise ConversionError(f"not valid JSON: {e}", source, getattr(e, "lineno", None)) from None
    top = document.get("X3D") if isinstance(document, dict) else None
    if not isinstance(top, dict):
        raise ConversionError("not X3D JSON: no top-level \"X3D\" object", source)
    root = etree.Element("X3D")
    _attributes(root, top, source)
    for name, kind in (("head", "head"), ("Scene", "Scene")):
        if isinstance(top.get(name), dict):
            part = etree.SubElement(root, kind)
            if name == "head":
                for statement, rows in top[name].items():
                    for row in rows if isinstance(rows, list) else [rows]:
                        _attributes(etree.SubElement(part, statement), row, source)
            else:
                part.extend(_children(top[name].get("-children", []), "children", source))
    return etree.ElementTree(root)


def _element(node_type: str, body: dict, field: str, source: str) -> etree._Element:
    element = etree.Element(node_type)
    if not isinstance(body, dict):
        raise ConversionError(f"not X3D JSON: {node_type} is not an object", source)
    _attributes(element, body, source)
    default = tables.x3d_nodes().get(node_type)
    if node_type != "ROUTE" and (default is None or default.container != field):
        element.set("containerField", field)
    for key, value in body.items():
        if key.startswith("-"):
            element.extend(_children(value if isinstance(value, list) else [value], key[1:], source))
    return element


def _children(items: list, field: str, source: str) -> list[etree._Element]:
    out = []
    for item in items:
        if not isinstance(item, dict) or len(item) != 1:
            raise ConversionError(f"not X3D JSON: an item of -{field} is not one {{\"Node\": {{...}}}} object", source)
        (node_type, body), = item.items()
        if not node_type.startswith("#"):  # "#comment" entries
            out.append(_element(node_type, body, field, source))
    return out


def _attributes(element: etree._Element, body: dict, source: str) -> None:
    for key, value in body.items():
        if not key.startswith("@"):
            continue
        prefix, _, name = key[1:].rpartition(":")
        if prefix in NAMESPACES:
            element.set(f"{{{NAMESPACES[prefix]}}}{name}" if prefix else name, _text(value, key, source))


def _text(value, key: str, source: str) -> str:
    """A JSON field value as XML attribute text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        if all(isinstance(v, _Number) for v in value):
            return " ".join(value)
        if all(isinstance(v, bool) for v in value):
            return " ".join("true" if v else "false" for v in value)
        if all(isinstance(v, str) for v in value):
            return mf_string(value)
        raise ConversionError(f"not X3D JSON: {key} mixes numbers, strings and booleans", source)
    if isinstance(value, str):
        return str(value)
    raise ConversionError(f"not X3D JSON: {key} holds {type(value).__name__}", source)
