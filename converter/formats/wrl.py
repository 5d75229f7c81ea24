"""VRML97 (ISO/IEC 14772-1) with the humanoid in H-Anim 1.1 form: the scene tree as a .wrl file.

H-Anim 1.1 defines its nodes as PROTOs (schemas/hanim-1.1-protos.wrl), so the file declares the ones
it uses, then holds the X3D scene with each node and field under its VRML97 name: HAnimHumanoid
becomes Humanoid and its skeleton field humanoidBody, joints and sites take their H-Anim 1.1 names
(humanoid_root is HumanoidRoot), and fields VRML97 lacks are left out and listed in a comment. The
X3D head becomes WorldInfo info strings. The tree must be X3D 3.3 with an H-Anim 1.0 humanoid, whose
joints are those of H-Anim 1.1; X3D 4.0 carries HAnim 2.0, which VRML97 has no form for. read() turns
such a file back into the X3D 3.3 tree.
"""

from __future__ import annotations

from lxml import etree

from .. import tables
from ..errors import ConversionError
from . import _classic as classic
from . import _classic_reader as reading
from . import _typed as typed
from ._typed import Field

HANIM_VERSION = "1.1"  # what an H-Anim 1.1 Humanoid's version field says
HEADER = "#VRML V2.0"
WHAT = "VRML97"
X3D_VERSION, X3D_HANIM, PROFILE = "3.3", "1.0", "Immersive"  # the scene a .wrl is read back into
RENAMED = ("HAnimJoint", "HAnimSite")  # the node types whose names H-Anim 1.1 spells differently


def encode(tree: etree._ElementTree, **settings) -> bytes:
    root = tree.getroot()
    check_version(root)
    scene = root.find("Scene")
    children = [e for e in typed.elements(scene) if e.tag != "ROUTE"] if scene is not None else []
    dialect = VRML97(root)
    body = classic.nodes(children, dialect)
    routes = classic.route_statements(scene, dialect) if scene is not None else []
    chunks = [f"{HEADER} utf8\n", *comments(root, dialect), "\n", *protos(root, dialect), *body]
    chunks += ["\n", *routes] if routes else []
    return "".join(chunks).encode("utf-8")


def check_version(root: etree._Element) -> None:
    version = root.get("version", "3.3")
    if version != "3.3":
        raise ConversionError(f".wrl carries H-Anim 1.1 (VRML97), which only an X3D 3.3 humanoid maps to, and this "
                              f"scene is X3D {version}: convert with --x3d-version 3.3")
    for humanoid in root.iter("HAnimHumanoid"):
        if humanoid.get("USE") is None and humanoid.get("version", "1.0") != "1.0":
            raise ConversionError(f".wrl carries H-Anim 1.1, and this humanoid is HAnim {humanoid.get('version')}: "
                                  f"convert with --x3d-version 3.3")


class VRML97(classic.Dialect):
    """X3D 3.3 names and fields as VRML97 and H-Anim 1.1 spell them, from the tables' vrml97 columns."""

    def __init__(self, root: etree._Element):
        self.standard = tables.standard("1.0")
        self.renames = def_renames(root, self.standard.vrml97_names)
        self.info = head_info(root)
        self.info_written = False
        self.dropped: dict[str, list[str]] = {}  # node type -> X3D fields VRML97 lacks, left out

    def node_type(self, element: etree._Element) -> str:
        vrml = tables.x3d_nodes()[element.tag].vrml97
        if vrml is None:
            raise ConversionError(f"VRML97 has no {element.tag} node")
        return vrml

    def field(self, element: etree._Element, field: Field) -> Field | None:
        vrml = tables.x3d_field_types()[element.tag][field.name].vrml97
        if vrml is None:
            if field.name not in self.dropped.setdefault(element.tag, []):
                self.dropped[element.tag].append(field.name)
            return None
        text = field.text
        if element.tag in RENAMED and field.name == "name":
            text = self.standard.vrml97_names.get(text, text)
        elif element.tag == "HAnimHumanoid" and field.name == "version":
            text = HANIM_VERSION
        elif element.tag == "WorldInfo" and field.name == "info" and not self.info_written:
            self.info_written = True
            text = " ".join([classic.quote(s) for s in self.info] + [text])
        return Field(vrml, field.type, text)

    def node_field(self, element: etree._Element, name: str) -> str | None:
        vrml = tables.x3d_field_types()[element.tag][name].vrml97
        if vrml is None:
            raise ConversionError(f"VRML97 has no {element.tag} field {name}, and nodes fill it")
        return vrml

    def added_fields(self, element: etree._Element) -> list[Field]:
        # the head's facts go into the first WorldInfo, whether or not it has info strings of its own
        if element.tag != "WorldInfo" or self.info_written or element.get("info") is not None:
            return []
        self.info_written = True
        return [Field("info", "MFString", " ".join(classic.quote(s) for s in self.info))] if self.info else []

    def name(self, name: str) -> str:
        return self.renames.get(name, name)


def def_renames(root: etree._Element, vrml97_names: dict[str, str]) -> dict[str, str]:
    """DEF names that carry a joint's or site's name, with the H-Anim 1.1 name in its place.

    H-Anim asks that a node's DEF be its name with a prefix (hanim_humanoid_root), so the DEF
    follows the name; a new name that another node already has leaves the DEF as it was.
    """
    taken = {e.get("DEF") for e in root.iter() if isinstance(e.tag, str) and e.get("DEF")}
    renames = {}
    for element in root.iter(*RENAMED):
        name, def_ = element.get("name"), element.get("DEF")
        if not def_ or name not in vrml97_names or not def_.endswith(name):
            continue
        renamed = def_[: len(def_) - len(name)] + vrml97_names[name]
        if renamed != def_ and renamed not in taken:
            renames[def_] = renamed
            taken.add(renamed)
    return renames


def head_info(root: etree._Element) -> list[str]:
    """The X3D head's meta statements as "name: content" strings, for WorldInfo's info."""
    head = root.find("head")
    if head is None:
        return []
    return [f"{m.get('name', '')}: {m.get('content', '')}" for m in head.iter("meta")]


def comments(root: etree._Element, dialect: VRML97) -> list[str]:
    head = root.find("head")
    components = [f"{c.get('name')} level {c.get('level')}" for c in head.iter("component")] if head is not None else []
    lines = [f"# H-Anim {HANIM_VERSION} humanoid, from an X3D {root.get('version', '3.3')} scene "
             f"(profile {root.get('profile', 'Full')}" + "".join(f", component {c}" for c in components) + ")\n"]
    if dialect.dropped:
        left_out = "; ".join(f"{node} {', '.join(names)}" for node, names in dialect.dropped.items())
        lines.append(f"# X3D fields VRML97 has no form for, left out: {left_out}\n")
    return lines


def protos(root: etree._Element, dialect: VRML97) -> list[str]:
    """The H-Anim 1.1 PROTO declarations of the node types the scene uses."""
    used = {tables.x3d_nodes()[e.tag].vrml97 for e in root.iter() if isinstance(e.tag, str) and typed.is_node(e)}
    return [text + "\n" for name, text in tables.hanim_protos().items() if name in used]


class FromVRML97(reading.Names):
    """VRML97 and H-Anim 1.1 node types and fields under their X3D names, from the tables' vrml97 columns."""

    def __init__(self):
        self.types = {n.vrml97: n.name for n in tables.x3d_nodes().values() if n.vrml97}
        self.fields = {node: {f.vrml97: f.name for f in fields.values() if f.vrml97}
                       for node, fields in tables.x3d_field_types().items()}

    def node_type(self, name: str) -> str:
        return self.types.get(name, name)

    def field(self, node_type: str, name: str) -> str:
        return self.fields.get(node_type, {}).get(name, name)


def read(path) -> etree._ElementTree:
    """A .wrl file as the X3D 3.3 tree it was written from: the H-Anim 1.1 PROTO instances as HAnim
    nodes, joints and sites under their H-Anim 1.0 names and DEFs, the humanoid's version 1.0."""
    source = str(path)
    text = reading.read_text(reading.file_bytes(path), source, WHAT)
    if not text.startswith(HEADER):
        raise ConversionError(f"not {WHAT}: the first line is not '{HEADER} utf8'", source, 1)
    tree, _, scene = reading.x3d_tree(X3D_VERSION, PROFILE)
    reading.Reader(text, source, FromVRML97(), WHAT).statements(scene, None)
    in_hanim_1_0(tree.getroot())
    return tree


def in_hanim_1_0(root: etree._Element) -> None:
    """Joint and site names, their DEFs (and the USEs and ROUTEs of those) and the humanoids'
    version as X3D 3.3 has them: def_renames, undone."""
    standard = tables.standard(X3D_HANIM)
    back = {vrml: name for name, vrml in standard.vrml97_names.items()}
    renames = def_renames(root, back)
    for element in root.iter():
        if not isinstance(element.tag, str):
            continue
        if element.tag in RENAMED and element.get("name") in back:
            element.set("name", back[element.get("name")])
        if element.tag == "HAnimHumanoid" and element.get("version") == HANIM_VERSION:
            element.set("version", X3D_HANIM)
        for key in ("DEF", "USE", "fromNode", "toNode"):
            if element.get(key) in renames:
                element.set(key, renames[element.get(key)])
