"""Check an X3D document: the H-Anim rules, then the official X3D XML Schema.

Documents are parsed without expanding entities, without a DTD and without
network access, so a hostile file can neither read local files nor call out.
The ClassicVRML, VRML97 and JSON encodings are read back into the XML encoding's
tree (formats.SCENE_READERS) and checked by the same H-Anim rules; the XSD is the
XML encoding's, and does not apply to them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lxml import etree

from . import formats, tables
from .errors import ConversionError
from .formats import x3d
from .model import MAX_INFLUENCES, Geometry, Humanoid, Skin

SCHEMA_ENV = "POSER2HANIM_SCHEMA_DIR"
BOUNDS_MARGIN = 0.05  # joints may lie this fraction of the figure's size outside its geometry
NO_SCHEMA = "no X3D schema found (run `poser2hanim schema fetch`, or give --schema DIR)"
XML = "XML"  # the encoding the X3D XML Schema is written for
STDIN = "-"


@dataclass
class Problem:
    message: str
    line: int | None = None
    warning: bool = False  # a doubt, not a broken rule: it does not fail the document

    def __str__(self) -> str:
        return f"line {self.line}: {self.message}" if self.line else self.message


@dataclass
class Report:
    source: str
    problems: list[Problem] = dataclasses.field(default_factory=list)
    schema: str | None = None
    joints: int = 0
    warnings: list[Problem] = dataclasses.field(default_factory=list)
    encoding: str = XML

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def checked(self) -> str:
        """What the document was checked by, besides the H-Anim rules."""
        if self.schema:
            return f"X3D schema {os.path.basename(self.schema)}"
        return NO_SCHEMA if self.encoding == XML else f"the X3D XML Schema does not apply to {self.encoding}"


class Uncheckable(ConversionError):
    """A file in a form that cannot be checked at all (a web page): a usage error, not a failed check."""


parse_document = x3d.read


# The official schemas


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "poser2hanim" / "schemas"


def schema_file(x3d_version: str, explicit: str | Path | None = None) -> Path | None:
    """The X3D XSD to use: an explicit file or folder, else $POSER2HANIM_SCHEMA_DIR, else the cache;
    an explicit file must be the schema of x3d_version."""
    name = f"x3d-{x3d_version}.xsd"
    if explicit:
        given = Path(explicit)
        path = given / name if given.is_dir() else given
        if not path.is_file():
            raise ConversionError(f"no {name} here", str(given))
        version = schema_version(path)
        if version is not None and version != x3d_version:
            raise ConversionError(f"the schema's version does not match the document's: {path.name} is for X3D "
                                  f"{version}, the document is X3D {x3d_version}; give --schema {name}, or the folder "
                                  "that holds it", str(path))
        return path
    for folder in (os.environ.get(SCHEMA_ENV), cache_dir()):
        if folder and (Path(folder) / name).is_file():
            return Path(folder) / name
    return None


_XS = "{http://www.w3.org/2001/XMLSchema}"
HEAD_BYTES = 64  # enough of a document's start to tell its encoding


def schema_version(path: Path) -> str | None:
    """The X3D version an XSD declares on its xs:schema element, or None."""
    try:
        for _, element in etree.iterparse(str(path), events=("start",), no_network=True, resolve_entities=False):
            return element.get("version") if element.tag == f"{_XS}schema" else None
    except (etree.XMLSyntaxError, OSError):
        return None
    return None


@dataclass(frozen=True)
class Schema:
    """A compiled X3D XSD, and the elements it was compiled in full for (None: every one)."""

    path: Path
    xsd: etree.XMLSchema
    elements: frozenset[str] | None = None

    def covers(self, root: etree._Element) -> bool:
        return self.elements is None or document_elements(root) <= self.elements


def document_elements(root: etree._Element) -> frozenset[str]:
    return frozenset(e.tag for e in root.iter() if isinstance(e.tag, str))


@functools.lru_cache(maxsize=8)
def load_schema(path: Path, elements: frozenset[str] | None = None) -> Schema:
    """The official XSD, compiled; with ``elements``, only those element declarations keep their
    content (the others compile to an empty type), which gives the full schema's verdict and
    messages for a document of those elements alone (tests/test_validate.py, bench/RUNTIME.md)."""
    try:
        document = etree.parse(str(path), etree.XMLParser(no_network=True, remove_comments=True))
        if elements is not None:
            _focus(document.getroot(), elements)
        return Schema(Path(path), etree.XMLSchema(document), elements)
    except (etree.XMLSchemaParseError, etree.XMLSyntaxError, OSError) as e:
        raise ConversionError(f"not a usable XML Schema: {e}", str(path)) from None


def _focus(schema: etree._Element, elements: frozenset[str]) -> None:
    for annotation in list(schema.iter(f"{_XS}annotation")):  # documentation only
        annotation.getparent().remove(annotation)
    for declaration in schema.iterchildren(f"{_XS}element"):
        if declaration.get("name") not in elements:
            declaration.attrib.pop("type", None)
            for child in list(declaration):
                declaration.remove(child)
            etree.SubElement(declaration, f"{_XS}complexType")


def check_schema(tree: etree._ElementTree, schema: Schema, shorten_arrays: bool = False) -> list[Problem]:
    """The XSD's verdict.  With ``shorten_arrays`` the long geometry arrays are cut to their first
    few values while the XSD looks (its regular expressions crawl through megabytes of numbers);
    check_arrays then checks every value of them, and more strictly."""
    if not schema.covers(tree.getroot()):
        schema = load_schema(schema.path, document_elements(tree.getroot()))
    with _shortened(tree.getroot(), shorten_arrays):
        if schema.xsd.validate(tree):
            return []
        return [Problem(e.message, e.line or None) for e in schema.xsd.error_log]


# Geometry arrays: (node, field) -> values per item
ARRAYS = {
    ("Coordinate", "point"): 3, ("Normal", "vector"): 3, ("TextureCoordinate", "point"): 2,
    ("IndexedFaceSet", "coordIndex"): 1, ("IndexedFaceSet", "normalIndex"): 1, ("IndexedFaceSet", "texCoordIndex"): 1,
}
LONG_ARRAY = 4096  # characters: shorter arrays go to the XSD whole
KEPT_NUMBERS = 12  # how many numbers a shortened array keeps: whole items of 1, 2, 3 or 4


@contextlib.contextmanager
def _shortened(root: etree._Element, active: bool):
    saved = []
    if active:
        for (node, field), _ in ARRAYS.items():
            for element in root.iter(node):
                value = element.get(field)
                if value is not None and len(value) > LONG_ARRAY:
                    saved.append((element, field, value))
                    element.set(field, " ".join(value[:LONG_ARRAY].split()[:KEPT_NUMBERS]))
    try:
        yield
    finally:
        for element, field, value in saved:
            element.set(field, value)


def check_arrays(root: etree._Element) -> list[Problem]:
    """Every IndexedFaceSet's arrays: numbers all through, whole items, indices in range,
    index lists that match the coordinate index face for face; and the skins' weights."""
    problems = []
    defined = {e.get("DEF"): e for e in root.iter() if isinstance(e.tag, str) and e.get("DEF")}
    for faces in root.iter("IndexedFaceSet"):
        line = _line(faces)
        counts = {}
        for node, field in (("Coordinate", "point"), ("Normal", "vector"), ("TextureCoordinate", "point")):
            child = faces.find(node)
            if child is not None and child.get("USE"):
                child = defined.get(child.get("USE"))  # _check_defs reports a USE of nothing
            if child is None or child.tag != node:
                continue
            values = _numbers(child.get(field, ""))
            size = ARRAYS[node, field]
            if values is None or len(values) % size or not np.isfinite(values).all():
                problems.append(Problem(f"{node} {field} is not a list of finite {size}-vectors", _line(child)))
                continue
            counts[node] = len(values) // size
        coord = _indices(faces.get("coordIndex", ""))
        if coord is None:
            problems.append(Problem("coordIndex is not a list of integers", line))
            continue
        problems += _check_index(coord, counts.get("Coordinate"), "coordIndex", line)
        for field, node in (("normalIndex", "Normal"), ("texCoordIndex", "TextureCoordinate")):
            if faces.get(field) is None:
                continue
            index = _indices(faces.get(field))
            if index is None or len(index) != len(coord) or not np.array_equal(index < 0, coord < 0):
                problems.append(Problem(f"{field} does not match coordIndex face for face", line))
            else:
                problems += _check_index(index, counts.get(node), field, line)
    for humanoid in root.iter("HAnimHumanoid"):
        problems += _check_skin(humanoid, defined)
    return problems


def check_geometry(humanoid: Humanoid) -> list[Problem]:
    """check_arrays for the humanoid's own arrays, before they are written, and its skin's weights."""
    problems = []
    for segment in humanoid.segments:
        if segment.geometry is not None:
            problems += _check_mesh(segment.geometry, f"segment {segment.name}: ")
    if humanoid.skin is not None:
        problems += _check_mesh(humanoid.skin.geometry, "skin: ") + _check_weights(humanoid.skin)
    return problems


WEIGHT_TOLERANCE = 1e-4  # the written weights keep 6 decimals


def _check_weights(skin: Skin) -> list[Problem]:
    """Every skin vertex weighed by one to four joints, its weights positive and summing to 1."""
    count = len(skin.geometry.points)
    totals, influences = np.zeros(count), np.zeros(count, dtype=np.int64)
    for joint, (indices, weights) in skin.weights.items():
        if len(indices) != len(weights) or (len(indices) and (indices.min() < 0 or indices.max() >= count)):
            return [Problem(f"joint {joint}: skinCoordIndex reaches outside the {count} skin points, "
                            "or skinCoordWeight differs in length")]
        if not (np.isfinite(weights).all() and (weights > 0).all()):
            return [Problem(f"joint {joint}: skinCoordWeight holds weights that are not positive numbers")]
        np.add.at(totals, indices, weights)
        np.add.at(influences, indices, 1)
    problems = []
    if (np.abs(totals - 1) > WEIGHT_TOLERANCE).any():
        problems.append(Problem(f"skin: {int((np.abs(totals - 1) > WEIGHT_TOLERANCE).sum())} vertices' weights do not sum to 1"))
    if influences.max(initial=0) > MAX_INFLUENCES:
        problems.append(Problem(f"skin: a vertex is weighed by {influences.max()} joints, more than {MAX_INFLUENCES}"))
    return problems


def _check_mesh(geometry: Geometry, where: str) -> list[Problem]:
    problems = []
    for name, values, size in (("points", geometry.points, 3), ("normals", geometry.normals, 3),
                               ("texture coordinates", geometry.texcoords, 2)):
        if values is not None and (values.ndim != 2 or values.shape[1] != size or not np.isfinite(values).all()):
            problems.append(Problem(where + f"{name} are not finite {size}-vectors"))
    problems += [Problem(where + p.message) for p in _check_index(geometry.coord_index, len(geometry.points), "coordIndex", None)]
    for field, index, values in (("normalIndex", geometry.normal_index, geometry.normals),
                                 ("texCoordIndex", geometry.texcoord_index, geometry.texcoords)):
        if index is None:
            continue
        if len(index) != len(geometry.coord_index) or not np.array_equal(index < 0, geometry.coord_index < 0):
            problems.append(Problem(where + f"{field} does not match coordIndex face for face"))
        else:
            problems += [Problem(where + p.message) for p in _check_index(index, len(values), field, None)]
    return problems


def _indices(text: str) -> np.ndarray | None:
    values = _numbers(text)
    if values is None or not np.array_equal(values, np.round(values)):
        return None
    return values.astype(np.int64)


def _check_index(index: np.ndarray, count: int | None, field: str, line: int | None) -> list[Problem]:
    if count is None:
        return [Problem(f"{field} has no values to index", line)] if len(index) else []
    if len(index) and (index.min() < -1 or index.max() >= count):
        return [Problem(f"{field} reaches outside its {count} values", line)]
    ends = np.flatnonzero(index == -1)
    sizes = np.diff(np.r_[-1, ends])
    if len(index) and (index[-1] != -1 or (sizes < 4).any()):
        return [Problem(f"{field} has a face of fewer than 3 corners, or one not ended by -1", line)]
    return []


# The H-Anim rules


def check_hanim(tree: etree._ElementTree, bounds: np.ndarray | None = None) -> list[Problem]:
    """The H-Anim rules; joint centres are checked against bounds, or the document's own geometry."""
    root = tree.getroot()
    problems = _check_defs(root) + _check_routes(root)
    humanoids = root.findall(".//HAnimHumanoid")
    if not humanoids:
        problems.append(Problem("no HAnimHumanoid"))
    for humanoid in humanoids:
        problems += _check_humanoid(humanoid, bounds)
    return problems


def _line(element: etree._Element) -> int | None:
    return element.sourceline


def _check_defs(root: etree._Element) -> list[Problem]:
    problems, seen = [], set()
    for element in root.iter():
        name = element.get("DEF") if isinstance(element.tag, str) else None
        if name is None:
            continue
        if name in seen:
            problems.append(Problem(f"DEF {name} is used twice", _line(element)))
        seen.add(name)
    return problems


def _check_humanoid(humanoid: etree._Element, bounds: np.ndarray | None) -> list[Problem]:
    version = humanoid.get("version", "1.0")
    if version not in tables.HANIM_VERSIONS:
        return [Problem(f"HAnimHumanoid version {version} is not one of {', '.join(tables.HANIM_VERSIONS)}", _line(humanoid))]
    standard = tables.standard(version)
    defined = {kind: [e for e in humanoid.iter(kind) if e.get("USE") is None] for kind in ("HAnimJoint", "HAnimSegment", "HAnimSite")}
    problems = _check_names(defined, standard)
    problems += _check_hierarchy(humanoid, defined["HAnimJoint"], standard)
    problems += _check_use_lists(humanoid, defined)
    problems += _check_centres(humanoid, defined["HAnimJoint"], bounds)
    return problems


def _check_skin(humanoid: etree._Element, defined: dict[str, etree._Element]) -> list[Problem]:
    """Each joint's skinCoordIndex lies within the skinCoord points, one skinCoordWeight per index
    (check_geometry checks the same of the arrays a conversion writes)."""
    weighted = [j for j in humanoid.iter("HAnimJoint") if j.get("USE") is None
                and (j.get("skinCoordIndex") is not None or j.get("skinCoordWeight") is not None)]
    if not weighted:
        return []
    coordinate = next((e for e in humanoid.iterchildren() if e.get("containerField") == "skinCoord"), None)
    if coordinate is not None and coordinate.get("USE"):
        coordinate = defined.get(coordinate.get("USE"))
    points = _numbers(coordinate.get("point", "")) if coordinate is not None else None
    if points is None:
        return [Problem("joints carry skinCoordIndex but the humanoid has no skinCoord points", _line(humanoid))]
    problems = []
    for joint in weighted:
        index, weights = _indices(joint.get("skinCoordIndex", "")), _numbers(joint.get("skinCoordWeight", ""))
        name = joint.get("name")
        if index is None or weights is None or len(index) != len(weights) or not np.isfinite(weights).all():
            problems.append(Problem(f"joint {name}: skinCoordIndex and skinCoordWeight are not lists of equal length", _line(joint)))
        elif len(index) and (index.min() < 0 or index.max() >= len(points) // 3):
            problems.append(Problem(f"joint {name}: skinCoordIndex reaches outside the {len(points) // 3} skin points", _line(joint)))
    return problems


def _check_names(defined: dict[str, list], standard: tables.Standard) -> list[Problem]:
    problems = []
    legal = {
        "HAnimJoint": lambda n: n in standard.joints,
        "HAnimSegment": lambda n: n in {j.segment for j in standard.joints.values()},
        "HAnimSite": standard.is_site_name,
    }
    for kind, elements in defined.items():
        seen = set()
        for element in elements:
            name = element.get("name")
            if not name:
                problems.append(Problem(f"{kind} without a name", _line(element)))
                continue
            if not legal[kind](name):
                problems.append(Problem(f"{kind} name {name} is not an H-Anim {standard.version} name", _line(element)))
            if name in seen:
                problems.append(Problem(f"two {kind} nodes are named {name}", _line(element)))
            seen.add(name)
    return problems


def _check_hierarchy(humanoid, joints: list, standard: tables.Standard) -> list[Problem]:
    problems = []
    for joint in joints:
        name = joint.get("name")
        if name not in standard.joints:
            continue
        parent = _parent_joint(joint)
        if parent is None:
            if name != standard.root:
                problems.append(Problem(f"the skeleton starts at {name}, not {standard.root}", _line(joint)))
        elif parent.get("name") not in standard.ancestors(name):
            problems.append(Problem(f"joint {name} is a child of {parent.get('name')}, which is not its ancestor in H-Anim {standard.version}", _line(joint)))
        for segment in joint.findall("HAnimSegment"):
            wanted = standard.joints[name].segment
            if segment.get("USE") is None and segment.get("name") != wanted:
                problems.append(Problem(f"joint {name} moves segment {segment.get('name')}, not {wanted}", _line(segment)))
    return problems


def _parent_joint(joint: etree._Element) -> etree._Element | None:
    parent = joint.getparent()
    while parent is not None and parent.tag not in ("HAnimJoint", "HAnimHumanoid"):
        parent = parent.getparent()
    return parent if parent is not None and parent.tag == "HAnimJoint" else None


def _check_use_lists(humanoid, defined: dict[str, list]) -> list[Problem]:
    problems = []
    for kind, container in (("HAnimJoint", "joints"), ("HAnimSegment", "segments"), ("HAnimSite", "sites")):
        listed = {e.get("USE") for e in humanoid if e.tag == kind and e.get("containerField") == container and e.get("USE")}
        present = {e.get("DEF") for e in defined[kind]}
        for missing in sorted(present - listed - {None}):
            problems.append(Problem(f"{missing} is missing from the humanoid's {container} list", _line(humanoid)))
        for stray in sorted(listed - present):
            problems.append(Problem(f"the humanoid's {container} list names {stray}, which is not in its skeleton", _line(humanoid)))
        unnamed = [e for e in defined[kind] if e.get("DEF") is None]
        if unnamed:
            problems.append(Problem(f"{kind} {unnamed[0].get('name')} has no DEF, so no {container} list can hold it", _line(unnamed[0])))
    return problems


def _check_centres(humanoid, joints: list, bounds: np.ndarray | None) -> list[Problem]:
    if bounds is None:
        points = [_numbers(c.get("point", "")) for c in humanoid.iter("Coordinate") if c.get("USE") is None]
        points = [p.reshape(-1, 3) for p in points if p is not None and len(p) and len(p) % 3 == 0]
        if points:
            every = np.concatenate(points)
            bounds = np.array([every.min(axis=0), every.max(axis=0)])
    if bounds is not None:
        margin = BOUNDS_MARGIN * np.linalg.norm(bounds[1] - bounds[0])
        bounds = (bounds[0] - margin, bounds[1] + margin)
    problems = []
    for joint in joints:
        centre = _numbers(joint.get("center", "0 0 0"))
        if centre is None or len(centre) != 3 or not np.isfinite(centre).all():
            problems.append(Problem(f"joint {joint.get('name')} has no finite centre", _line(joint)))
        elif bounds is not None and ((centre < bounds[0]).any() or (centre > bounds[1]).any()):
            # a heuristic of this checker's, not a rule of H-Anim's: a doubt, not a failure
            problems.append(Problem(f"joint {joint.get('name')} lies outside the figure", _line(joint), warning=True))
    return problems


def _numbers(text: str) -> np.ndarray | None:
    text = text.replace(",", " ")
    if not text.strip():
        return np.zeros(0)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(text, sep=" ")
        except (ValueError, DeprecationWarning):
            return None


def _check_routes(root: etree._Element) -> list[Problem]:
    nodes = {e.get("DEF"): e for e in root.iter() if isinstance(e.tag, str) and e.get("DEF")}
    fields = tables.x3d_fields()
    problems = []
    for route in root.iter("ROUTE"):
        for end, field_attr, sends in (("fromNode", "fromField", True), ("toNode", "toField", False)):
            name, field_name = route.get(end), route.get(field_attr)
            node = nodes.get(name)
            if node is None:
                problems.append(Problem(f"ROUTE {end} {name} names no node", _line(route)))
            elif node.tag in fields and not _has_event(fields[node.tag], field_name, sends):
                direction = "send" if sends else "receive"
                problems.append(Problem(f"ROUTE: {node.tag} {name} cannot {direction} {field_name}", _line(route)))
    return problems


def _has_event(node_fields: dict[str, str], name: str | None, sends: bool) -> bool:
    if name is None:
        return False
    access = node_fields.get(name)
    if access is not None:
        return access == "inputOutput" or access == ("outputOnly" if sends else "inputOnly")
    affix = name.removesuffix("_changed") if sends else name.removeprefix("set_")
    return affix != name and node_fields.get(affix) == "inputOutput"


# Everything together


def validate(tree: etree._ElementTree, schema: Schema | None = None, source: str = "",
             humanoid: Humanoid | None = None) -> Report:
    """The Report of the H-Anim rules, the geometry arrays and the XSD when given; with the humanoid
    the tree was written from, its arrays are checked as numbers, not parsed back from the text."""
    if humanoid is None:
        problems = check_hanim(tree) + check_arrays(tree.getroot())
    else:
        problems = check_hanim(tree, humanoid.bounds) + check_geometry(humanoid)
    if schema is not None:
        problems += check_schema(tree, schema, shorten_arrays=humanoid is not None)
    joints = sum(1 for e in tree.getroot().iter("HAnimJoint") if e.get("USE") is None)
    return Report(source=source, problems=[p for p in problems if not p.warning], joints=joints,
                  warnings=[p for p in problems if p.warning])


def validate_file(path: str | Path, schema_path: str | Path | None = None) -> Report:
    """Check a file ('-': standard input) in any encoding the converter writes; an Uncheckable
    error for a form that holds no document to check (an .html page)."""
    from .jobs import STDIN_NAME, readable

    with readable(str(path)) as readable_path:
        with open(readable_path, "rb") as f:
            head = f.read(HEAD_BYTES)
        suffix = formats.scene_suffix(str(path) if str(path) != STDIN else "", head) or ".x3d"
        read = formats.SCENE_READERS.get(suffix)
        if read is None:
            why = ("glTF is no X3D document; the Khronos glTF-Validator checks it" if suffix in formats.FROM_RESULT else
                   "a web page shows the scene but is no X3D document; validate the .x3d (or .x3dv, .x3dj) it was made from")
            raise Uncheckable(f"cannot check {suffix} files: {why}", str(path))
        tree = read(readable_path)
    label = STDIN_NAME if str(path) == STDIN else str(path)
    encoding = formats.SCENE_ENCODINGS[suffix]
    version = tree.getroot().get("version", "")
    found = schema_file(version, schema_path) if encoding == XML and version in ("3.3", "4.0") else None
    report = validate(tree, load_schema(found, document_elements(tree.getroot())) if found else None, label)
    report.schema, report.encoding = (str(found) if found else None), encoding
    return report
