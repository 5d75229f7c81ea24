"""The standard tables of schemas/, loaded in this one place: from the installed package
(converter/schemas), or from schemas/ beside the package in a source checkout.
"""

from __future__ import annotations

import csv
import functools
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

HANIM_VERSIONS = ("1.0", "2.0")


def schemas_dir() -> Path:
    """The folder of the tables: the installed package's, else the source checkout's."""
    installed = resources.files("converter") / "schemas"
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parent.parent / "schemas"


def read_table(name: str) -> list[dict[str, str]]:
    """The rows of a tab-separated table, by column name, its # comment lines left out."""
    with open(schemas_dir() / name, encoding="utf-8", newline="") as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines, delimiter="\t"))


@dataclass(frozen=True)
class JointDef:
    name: str
    parent: str | None
    segment: str
    loa: int


@dataclass(frozen=True)
class Standard:
    """One edition of H-Anim: its joints, their hierarchy, and its site names."""

    version: str
    joints: dict[str, JointDef]
    sites: dict[str, str]
    vrml97_names: dict[str, str]

    @property
    def root(self) -> str:
        """The joint with no parent."""
        return next(j.name for j in self.joints.values() if j.parent is None)

    def ancestors(self, joint: str) -> list[str]:
        """The joint's parent, its parent's parent, and so on up to the root."""
        chain = []
        parent = self.joints[joint].parent
        while parent is not None:
            chain.append(parent)
            parent = self.joints[parent].parent
        return chain

    def is_site_name(self, name: str) -> bool:
        """Whether the name is a site of the standard, or a feature point's _pt, _tip or _view."""
        if name in self.sites:
            return True
        stem, _, suffix = name.rpartition("_")
        return suffix in ("pt", "tip", "view") and stem in self.feature_points

    @functools.cached_property
    def feature_points(self) -> frozenset[str]:
        """The sites' names without _pt or _tip, and their VRML97 names."""
        stems = {n.rsplit("_", 1)[0] if n.endswith(("_pt", "_tip")) else n for n in self.sites}
        return frozenset(stems | set(self.vrml97_sites))

    @functools.cached_property
    def vrml97_sites(self) -> frozenset[str]:
        """The sites' names as VRML97 has them."""
        return frozenset(self.vrml97_names.get(s, s) for s in self.sites)


@functools.lru_cache(maxsize=None)
def standard(version: str) -> Standard:
    """One edition of H-Anim (HANIM_VERSIONS), from its joints' and sites' tables."""
    if version not in HANIM_VERSIONS:
        raise ValueError(f"H-Anim version {version!r} is not one of {', '.join(HANIM_VERSIONS)}")
    joints = {}
    vrml97 = {}
    for row in read_table(f"hanim-{version}-joints.tsv"):
        joints[row["name"]] = JointDef(row["name"], row["parent"] or None, row["segment"], int(row["loa"]))
        if row.get("vrml97_name"):
            vrml97[row["name"]] = row["vrml97_name"]
    sites = {}
    for row in read_table(f"hanim-{version}-sites.tsv"):
        sites[row["name"]] = row["segment"]
        if row.get("vrml97_name"):
            vrml97[row["name"]] = row["vrml97_name"]
    return Standard(version, joints, sites, vrml97)


@dataclass(frozen=True)
class PartDef:
    """A row of poser-parts.tsv, with the joint and end site for one H-Anim version."""

    part: str
    parent: str | None
    joint: str
    spine: bool
    end_site: str | None
    centre_from: str = "seam"


CENTRE_SOURCES = ("seam", "sphere", "socket", "axis", "ends", "section", "dorsal")  # where a part's joint centre may come from (poser-parts.tsv, centre_from)


@functools.lru_cache(maxsize=None)
def poser_parts(version: str) -> dict[str, PartDef]:
    """poser-parts.tsv by part name, with the joints and end sites of the H-Anim version."""
    suffix = "" if version == "1.0" else "_2"
    return {
        row["part"]: PartDef(
            row["part"],
            row["parent"] or None,
            row["joint" + suffix],
            row["spine"] == "spine",
            row["end_site" + suffix] or None,
            row["centre_from"] or "seam",
        )
        for row in read_table("poser-parts.tsv")
    }


@dataclass(frozen=True)
class Proportion:
    """A row of limb-proportions.tsv: the bone from part's joint to next's is at most ``longest``
    times the bone from than's joint to than_next's."""

    part: str
    next: str
    longest: float
    than: str
    than_next: str


@functools.lru_cache(maxsize=None)
def limb_proportions() -> tuple[Proportion, ...]:
    """The rows of limb-proportions.tsv."""
    return tuple(Proportion(r["part"], r["next"], float(r["longest"]), r["than"], r["than_next"])
                 for r in read_table("limb-proportions.tsv"))


@functools.lru_cache(maxsize=None)
def hanim_1_equivalents() -> dict[str, str]:
    """HAnim 2.0 joint name -> the H-Anim 1.0 joint it corresponds to, where the names differ."""
    rows = read_table("hanim-1.0-joints.tsv")
    return {row["hanim2_name"]: row["name"] for row in rows if row["hanim2_name"] and row["hanim2_name"] != row["name"]}


@functools.lru_cache(maxsize=None)
def hanim_1_site_equivalents() -> dict[str, str]:
    """HAnim 2.0 end-site name -> the H-Anim 1.0 name poser-parts.tsv gives the same part's end site."""
    one, two = poser_parts("1.0"), poser_parts("2.0")
    return {two[p].end_site: one[p].end_site for p in one
            if one[p].end_site and two[p].end_site and one[p].end_site != two[p].end_site}


@dataclass(frozen=True)
class RestDirection:
    """A row of rest-poses.tsv: a direction of the rest pose, per pose (hanim, tpose)."""

    kind: str  # bone: joint -> toward; across: from -> to, turning their common parent's segment
    joint: str
    start: str
    toward: str
    direction: dict[str, tuple[float, float, float]]
    hinge: dict[str, tuple[float, float, float] | None]


@functools.lru_cache(maxsize=None)
def rest_directions() -> list[RestDirection]:
    """The rows of rest-poses.tsv."""
    vector = lambda text: tuple(float(v) for v in text.split()) if text.strip() else None  # noqa: E731
    return [RestDirection(row["kind"], row["joint"], row["from"], row["toward"],
                          {pose: vector(row[pose]) for pose in ("hanim", "tpose")},
                          {pose: vector(row[f"hinge_{pose}"]) for pose in ("hanim", "tpose")})
            for row in read_table("rest-poses.tsv")]


@functools.lru_cache(maxsize=None)
def poser_aliases() -> dict[str, str]:
    """Alias -> the Poser part it names (poser-aliases.tsv)."""
    return {row["alias"]: row["part"] for row in read_table("poser-aliases.tsv")}


@functools.lru_cache(maxsize=None)
def x3d_fields() -> dict[str, dict[str, str]]:
    """Node type -> field name -> access type (initializeOnly, inputOnly, outputOnly, inputOutput)."""
    # statements' attributes have no access: they are not fields a ROUTE can reach
    nodes = {node: {name: f.access for name, f in fields.items() if f.access}
             for node, fields in x3d_field_types().items()}
    return {node: fields for node, fields in nodes.items() if fields}


@dataclass(frozen=True)
class FieldDef:
    """A row of x3d-fields.tsv: a field of an X3D node, or an attribute of a statement (no access)."""

    node: str
    name: str
    access: str
    type: str
    vrml97: str | None  # the field's name in VRML97 or H-Anim 1.1; None where VRML97 has no such field


@functools.lru_cache(maxsize=None)
def x3d_field_types() -> dict[str, dict[str, FieldDef]]:
    """Node or statement -> field name -> its X3D type, access and VRML97 name."""
    fields: dict[str, dict[str, FieldDef]] = {}
    for row in read_table("x3d-fields.tsv"):
        fields.setdefault(row["node"], {})[row["field"]] = FieldDef(
            row["node"], row["field"], row["access"] or "", row["type"], row.get("vrml97") or None)
    return fields


@dataclass(frozen=True)
class NodeDef:
    """A row of x3d-nodes.tsv."""

    name: str
    container: str  # the containerField of an element that names none
    vrml97: str | None  # the node's name in VRML97 or H-Anim 1.1; None where VRML97 has no such node


@functools.lru_cache(maxsize=None)
def x3d_nodes() -> dict[str, NodeDef]:
    """The rows of x3d-nodes.tsv, by node name."""
    return {row["node"]: NodeDef(row["node"], row["containerField"], row.get("vrml97") or None)
            for row in read_table("x3d-nodes.tsv")}


@functools.lru_cache(maxsize=None)
def hanim_protos() -> dict[str, str]:
    """The H-Anim 1.1 PROTO declarations of hanim-1.1-protos.wrl, by node name, each as VRML97 text."""
    text = (schemas_dir() / "hanim-1.1-protos.wrl").read_text(encoding="utf-8")
    blocks = re.split(r"^(?=PROTO )", text, flags=re.MULTILINE)[1:]
    return {block.split(None, 2)[1]: block.strip() + "\n" for block in blocks}


@dataclass(frozen=True)
class BvhJoint:
    """A row of bvh-skeletons.tsv: a joint of a known BVH skeleton, its parent there, and the
    H-Anim 1.0 joint it drives (None: its motion folds into its nearest mapped ancestor)."""

    name: str
    parent: str | None
    hanim: str | None


@functools.lru_cache(maxsize=None)
def bvh_conventions() -> dict[str, str]:
    """The known BVH skeletons (bvh-conventions.tsv): key -> title."""
    return {row["convention"]: row["title"] for row in read_table("bvh-conventions.tsv")}


@functools.lru_cache(maxsize=None)
def bvh_skeletons() -> dict[str, dict[str, BvhJoint]]:
    """Each known BVH skeleton's joints (bvh-skeletons.tsv), by their names in lower case."""
    skeletons: dict[str, dict[str, BvhJoint]] = {key: {} for key in bvh_conventions()}
    for row in read_table("bvh-skeletons.tsv"):
        skeletons[row["convention"]][row["joint"].lower()] = BvhJoint(row["joint"], row["parent"] or None,
                                                                      row["hanim"] or None)
    return skeletons


@dataclass(frozen=True)
class JointRange:
    """A row of joint-ranges.tsv: a joint's turn about one axis (x, y, z, bone, knuckles or palm),
    from least to most degrees."""

    joint: str
    motion: str
    axis: str
    least: float
    most: float


MIRRORED_AXES = ("y", "z", "bone", "knuckles")  # a mirror image negates the turns about these (joint-ranges.tsv)


@functools.lru_cache(maxsize=None)
def joint_ranges() -> tuple[JointRange, ...]:
    """The rows of joint-ranges.tsv, with the right side's rows mirrored from the left's."""
    rows = [JointRange(r["joint"], r["motion"], r["axis"], float(r["least"]), float(r["most"]))
            for r in read_table("joint-ranges.tsv")]
    right = [JointRange("r_" + r.joint[2:], r.motion, r.axis,
                        *((-r.most, -r.least) if r.axis in MIRRORED_AXES else (r.least, r.most)))
             for r in rows if r.joint.startswith("l_")]
    return tuple(rows + right)
