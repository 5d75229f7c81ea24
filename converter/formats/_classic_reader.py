"""Reading the curly-brace syntax of VRML97 and X3D's ClassicVRML back into the XML encoding's tree.

Each node becomes the element scene.x3d_document would have made: its fields as attribute text in
the XML encoding's form (ISO/IEC 19776-1), its child nodes as elements with the containerField of
the field they fill, where that is not their node type's default, DEF and USE as attributes, and
the ROUTEs at the end of the Scene. Field types come from schemas/x3d-fields.tsv; a field the
tables do not know is read by the look of its value. Number lists are copied, never parsed, and
each element keeps the line its node starts on, for the validator's messages. PROTO and
EXTERNPROTO declarations are passed over: their instances are read as the nodes they name.
"""

from __future__ import annotations

import re

from lxml import etree

from .. import tables
from ..errors import ConversionError

_GAP = re.compile(r"(?:[\s,]+|#[^\n]*)*")
_WORD = re.compile(r"[^\s,\[\]{}\"#]+")
_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_COMMENT = re.compile(r"#[^\n]*")
NUMBER_START = frozenset("0123456789+-.")
BOOLEANS = {"TRUE": "true", "FALSE": "false"}
# how many numbers one value of a numeric field type holds (MF types: each item)
NUMBERS = {"Float": 1, "Double": 1, "Int32": 1, "Time": 1, "Vec2f": 2, "Vec2d": 2, "Vec3f": 3, "Vec3d": 3,
           "Color": 3, "Rotation": 4, "ColorRGBA": 4, "Vec4f": 4, "Vec4d": 4, "Matrix3f": 9, "Matrix3d": 9,
           "Matrix4f": 16, "Matrix4d": 16}
HEAD = ("PROFILE", "COMPONENT", "UNIT", "META")


class Names:
    """How the encoding names node types and fields: ClassicVRML uses the XML encoding's own."""

    def node_type(self, name: str) -> str:
        return name

    def field(self, node_type: str, name: str) -> str:
        return name


class Reader:
    """A cursor over the text that turns its statements into elements of a Scene and a head."""

    def __init__(self, text: str, source: str, names: Names, what: str):
        self.text, self.source, self.names, self.what = text, source, names, what
        self.pos, self._counted, self._line = 0, 0, 1
        self.defined: dict[str, str] = {}  # DEF name -> node type
        self.routes: list[etree._Element] = []

    def line(self, pos: int | None = None) -> int:
        pos = self.pos if pos is None else pos
        self._line += self.text.count("\n", self._counted, pos)
        self._counted = pos
        return self._line

    def fail(self, message: str) -> ConversionError:
        return ConversionError(f"not valid {self.what}: {message}", self.source, self.line())

    def peek(self) -> str:
        """The next token's first character ('' at the end), after spaces, commas and comments."""
        self.pos = _GAP.match(self.text, self.pos).end()
        return self.text[self.pos:self.pos + 1]

    def word(self) -> str:
        first = self.peek()
        match = _WORD.match(self.text, self.pos)
        if not match:
            raise self.fail(f"expected a name or a number, found {first!r}" if first else "the file ends early")
        self.pos = match.end()
        return match.group()

    def string(self) -> str:
        """The next quoted string as written, quotes and escapes kept."""
        self.peek()
        match = _STRING.match(self.text, self.pos)
        if not match:
            raise self.fail("expected a quoted string")
        self.pos = match.end()
        return match.group()

    def expect(self, char: str) -> None:
        if self.peek() != char:
            raise self.fail(f"expected {char!r}, found {self.text[self.pos:self.pos + 12]!r}")
        self.pos += 1

    def statements(self, scene: etree._Element, head: etree._Element | None) -> None:
        """Every top-level statement: the head's into head, nodes into scene, ROUTEs after them."""
        while self.peek():
            start = self.pos
            keyword = self.word()
            if keyword in ("PROTO", "EXTERNPROTO"):
                self._skip_proto(keyword)
            elif keyword == "ROUTE":
                self.routes.append(self._route(start))
            elif keyword in HEAD and head is not None:
                self._head_statement(keyword, head)
            else:
                self.pos = start
                scene.append(self.node())
        scene.extend(self.routes)

    def node(self) -> etree._Element:
        start = self.pos
        line = self.line(start)
        keyword = self.word()
        if keyword == "USE":
            name = self.word()
            if name not in self.defined:
                raise self.fail(f"USE {name} names no node DEF'd before it")
            element = etree.Element(self.defined[name], USE=name)
        else:
            name = self.word() if keyword == "DEF" else None
            node_type = self.names.node_type(self.word() if name is not None else keyword)
            element = etree.Element(node_type)
            if name is not None:
                element.set("DEF", name)
                self.defined[name] = node_type
            self.expect("{")
            while self.peek() != "}":
                if not self.peek():
                    raise self.fail(f"the {node_type} node that starts on line {line} is not closed")
                self._field(element)
            self.pos += 1
        element.sourceline = line
        return element

    def _field(self, element: etree._Element) -> None:
        at = self.pos
        written = self.word()
        if written == "ROUTE":
            self.routes.append(self._route(at))
            return
        name = self.names.field(element.tag, written)
        known = tables.x3d_field_types().get(element.tag, {}).get(name)
        kind = known.type if known else None
        if kind in ("SFNode", "MFNode") or (kind is None and self._holds_nodes()):
            for child in self._nodes():
                default = tables.x3d_nodes().get(child.tag)
                if default is None or default.container != name:
                    child.set("containerField", name)
                element.append(child)
        else:
            element.set(name, self._value(kind))

    def _holds_nodes(self) -> bool:
        """Whether an untyped field's value is nodes: a node type, DEF, USE or NULL, alone or listed."""
        first = self.peek()
        at = self.pos + 1 if first == "[" else self.pos
        follows = _GAP.match(self.text, at).end()
        match = _WORD.match(self.text, follows)
        if match is None:
            return False
        return match.group() not in BOOLEANS and match.group()[0] not in NUMBER_START

    def _nodes(self) -> list[etree._Element]:
        if self.peek() == "[":
            self.pos += 1
            nodes = []
            while self.peek() != "]":
                if not self.peek():
                    raise self.fail("a list of nodes is not closed")
                nodes.append(self.node())
            self.pos += 1
            return nodes
        start = self.pos
        if self.word() == "NULL":
            return []
        self.pos = start
        return [self.node()]

    def _value(self, kind: str | None) -> str:
        """A field's value as the XML encoding's attribute text."""
        first = self.peek()
        if first == "[":
            return self._list(kind)
        if first == '"':
            text = self.string()
            return text if kind == "MFString" else _ESCAPE.sub(r"\1", text[1:-1])
        word = self.word()
        if word in BOOLEANS:
            return BOOLEANS[word]
        numbers = [word]
        if kind:  # as many numbers as one value of the type holds
            while len(numbers) < NUMBERS.get(kind[2:], 1):
                numbers.append(self.word())
        else:  # every number that follows
            while self.peek() and self.peek() in NUMBER_START:
                numbers.append(self.word())
        return " ".join(numbers)

    def _list(self, kind: str | None) -> str:
        self.pos += 1
        first = self.peek()
        if first == '"':
            strings = []
            while self.peek() == '"':
                strings.append(self.string())
            self.expect("]")
            return " ".join(strings)
        end = self.text.find("]", self.pos)
        if end < 0:
            raise self.fail("a list of values is not closed")
        inside = self.text[self.pos:end]
        self.pos = end + 1
        if "#" in inside:
            inside = _COMMENT.sub(" ", inside)
        words = inside.replace(",", " ").split()
        return " ".join(BOOLEANS.get(w, w) for w in words)

    def _route(self, start: int) -> etree._Element:
        ends = [self.word(), self.word(), self.word()]
        if ends[1] != "TO" or "." not in ends[0] or "." not in ends[2]:
            raise self.fail("a ROUTE is ROUTE Node.field TO Node.field")
        (from_node, from_field), (to_node, to_field) = (e.split(".", 1) for e in (ends[0], ends[2]))
        route = etree.Element("ROUTE", fromNode=from_node, fromField=from_field, toNode=to_node, toField=to_field)
        route.sourceline = self.line(start)
        return route

    def _head_statement(self, keyword: str, head: etree._Element) -> None:
        if keyword == "PROFILE":
            head.getparent().set("profile", self.word())
        elif keyword == "COMPONENT":
            name, _, level = self.word().partition(":")
            etree.SubElement(head, "component", name=name, level=level or self.word())
        elif keyword == "UNIT":
            etree.SubElement(head, "unit", category=self.word(), name=self.word(), conversionFactor=self.word())
        else:
            name, content = (_ESCAPE.sub(r"\1", self.string()[1:-1]) for _ in range(2))
            etree.SubElement(head, "meta", name=name, content=content)

    def _skip_proto(self, keyword: str) -> None:
        self.word()  # its name
        self._skip_block("[", "]")
        if keyword == "PROTO":
            self._skip_block("{", "}")
        elif self.peek() == "[":
            self._skip_block("[", "]")
        else:
            self.string()

    def _skip_block(self, opening: str, closing: str) -> None:
        self.expect(opening)
        depth = 1
        while depth:
            first = self.peek()
            if not first:
                raise self.fail(f"a PROTO's {opening}{closing} is not closed")
            if first == '"':
                self.string()
            elif first in "[]{}":
                self.pos += 1
                depth += (first == opening) - (first == closing)
            else:
                self.word()


def file_bytes(path) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise ConversionError(f"cannot read: {e.strerror}", str(path)) from None


def read_text(data: bytes, source: str, what: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConversionError(f"not valid {what}: not UTF-8 text at byte {e.start}", source) from None


def x3d_tree(version: str, profile: str | None = None) -> tuple[etree._ElementTree, etree._Element, etree._Element]:
    """An empty document of the XML encoding: the tree, its head and its Scene."""
    root = etree.Element("X3D", version=version)
    if profile:
        root.set("profile", profile)
    head = etree.SubElement(root, "head")
    return etree.ElementTree(root), head, etree.SubElement(root, "Scene")
