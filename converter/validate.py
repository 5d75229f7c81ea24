"""Stage 8: check an X3D document: the H-Anim rules, then the official X3D XML Schema.

Documents are parsed without expanding entities, without a DTD and without
network access, so a hostile file can neither read local files nor call out.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from . import tables
from .errors import ConversionError

SCHEMA_ENV = "POSER2HANIM_SCHEMA_DIR"
BOUNDS_MARGIN = 0.05  # joints may lie this fraction of the figure's size outside its geometry


@dataclass
class Problem:
    message: str
    line: int | None = None

    def __str__(self) -> str:
        return f"line {self.line}: {self.message}" if self.line else self.message


@dataclass
class Report:
    source: str
    problems: list[Problem] = field(default_factory=list)
    schema: str | None = None
    joints: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems


def safe_parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=True)


def parse_document(path: str | Path) -> etree._ElementTree:
    try:
        return etree.parse(str(path), safe_parser())
    except OSError as e:
        raise ConversionError(f"cannot read: {e}", str(path)) from None
    except etree.XMLSyntaxError as e:
        raise ConversionError(f"not well-formed XML: {e.msg}", str(path), e.lineno) from None


# The official schemas


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "poser2hanim" / "schemas"


def schema_file(x3d_version: str, explicit: str | Path | None = None) -> Path | None:
    """The X3D XSD to use: an explicit file or folder, else $POSER2HANIM_SCHEMA_DIR, else the cache."""
    name = f"x3d-{x3d_version}.xsd"
    if explicit:
        given = Path(explicit)
        path = given / name if given.is_dir() else given
        if not path.is_file():
            raise ConversionError(f"no {name} here", str(given))
        return path
    for folder in (os.environ.get(SCHEMA_ENV), cache_dir()):
        if folder and (Path(folder) / name).is_file():
            return Path(folder) / name
    return None


@functools.lru_cache(maxsize=4)
def load_schema(path: Path) -> etree.XMLSchema:
    try:
        return etree.XMLSchema(etree.parse(str(path), etree.XMLParser(no_network=True)))
    except (etree.XMLSchemaParseError, etree.XMLSyntaxError, OSError) as e:
        raise ConversionError(f"not a usable XML Schema: {e}", str(path)) from None


def check_schema(tree: etree._ElementTree, schema: etree.XMLSchema) -> list[Problem]:
    if schema.validate(tree):
        return []
    return [Problem(e.message, e.line or None) for e in schema.error_log]


# The H-Anim rules


def check_hanim(tree: etree._ElementTree) -> list[Problem]:
    root = tree.getroot()
    problems = _check_defs(root) + _check_routes(root)
    humanoids = root.findall(".//HAnimHumanoid")
    if not humanoids:
        problems.append(Problem("no HAnimHumanoid"))
    for humanoid in humanoids:
        problems += _check_humanoid(humanoid)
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


def _check_humanoid(humanoid: etree._Element) -> list[Problem]:
    version = humanoid.get("version", "1.0")
    if version not in tables.HANIM_VERSIONS:
        return [Problem(f"HAnimHumanoid version {version} is not one of {', '.join(tables.HANIM_VERSIONS)}", _line(humanoid))]
    standard = tables.standard(version)
    defined = {kind: [e for e in humanoid.iter(kind) if e.get("USE") is None] for kind in ("HAnimJoint", "HAnimSegment", "HAnimSite")}
    problems = _check_names(defined, standard)
    problems += _check_hierarchy(humanoid, defined["HAnimJoint"], standard)
    problems += _check_use_lists(humanoid, defined)
    problems += _check_centres(humanoid, defined["HAnimJoint"])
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


def _check_centres(humanoid, joints: list) -> list[Problem]:
    points = [_numbers(c.get("point", "")) for c in humanoid.iter("Coordinate") if c.get("USE") is None]
    points = [p.reshape(-1, 3) for p in points if p is not None and len(p) and len(p) % 3 == 0]
    bounds = None
    if points:
        allpoints = np.concatenate(points)
        low, high = allpoints.min(axis=0), allpoints.max(axis=0)
        margin = BOUNDS_MARGIN * np.linalg.norm(high - low)
        bounds = (low - margin, high + margin)
    problems = []
    for joint in joints:
        centre = _numbers(joint.get("center", "0 0 0"))
        if centre is None or len(centre) != 3 or not np.isfinite(centre).all():
            problems.append(Problem(f"joint {joint.get('name')} has no finite centre", _line(joint)))
        elif bounds is not None and ((centre < bounds[0]).any() or (centre > bounds[1]).any()):
            problems.append(Problem(f"joint {joint.get('name')} lies outside the figure", _line(joint)))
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


def validate(tree: etree._ElementTree, schema: etree.XMLSchema | None = None, source: str = "") -> Report:
    problems = check_hanim(tree)
    if schema is not None:
        problems += check_schema(tree, schema)
    joints = sum(1 for e in tree.getroot().iter("HAnimJoint") if e.get("USE") is None)
    return Report(source=source, problems=problems, joints=joints)


def validate_file(path: str | Path, schema_path: str | Path | None = None) -> Report:
    tree = parse_document(path)
    version = tree.getroot().get("version", "")
    found = schema_file(version, schema_path) if version in ("3.3", "4.0") else None
    report = validate(tree, load_schema(found) if found else None, str(path))
    report.schema = str(found) if found else None
    return report
