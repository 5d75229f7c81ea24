"""The standard tables of schemas/, loaded in this one place.

The tables ship inside the installed package (converter/schemas) and sit in
schemas/ beside the package in a source checkout.
"""

from __future__ import annotations

import csv
import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

HANIM_VERSIONS = ("1.0", "2.0")


def schemas_dir() -> Path:
    installed = resources.files("converter") / "schemas"
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parent.parent / "schemas"


def read_table(name: str) -> list[dict[str, str]]:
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
        return next(j.name for j in self.joints.values() if j.parent is None)

    def ancestors(self, joint: str) -> list[str]:
        chain = []
        parent = self.joints[joint].parent
        while parent is not None:
            chain.append(parent)
            parent = self.joints[parent].parent
        return chain

    def is_site_name(self, name: str) -> bool:
        if name in self.sites:
            return True
        stem, _, suffix = name.rpartition("_")
        return suffix in ("pt", "tip", "view") and stem in self.feature_points

    @functools.cached_property
    def feature_points(self) -> frozenset[str]:
        stems = {n.rsplit("_", 1)[0] if n.endswith(("_pt", "_tip")) else n for n in self.sites}
        return frozenset(stems | set(self.vrml97_sites))

    @functools.cached_property
    def vrml97_sites(self) -> frozenset[str]:
        return frozenset(self.vrml97_names.get(s, s) for s in self.sites)


@functools.lru_cache(maxsize=None)
def standard(version: str) -> Standard:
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


@functools.lru_cache(maxsize=None)
def poser_parts(version: str) -> dict[str, PartDef]:
    suffix = "" if version == "1.0" else "_2"
    return {
        row["part"]: PartDef(
            row["part"],
            row["parent"] or None,
            row["joint" + suffix],
            row["spine"] == "spine",
            row["end_site" + suffix] or None,
        )
        for row in read_table("poser-parts.tsv")
    }


@functools.lru_cache(maxsize=None)
def poser_aliases() -> dict[str, str]:
    return {row["alias"]: row["part"] for row in read_table("poser-aliases.tsv")}


@functools.lru_cache(maxsize=None)
def x3d_fields() -> dict[str, dict[str, str]]:
    """Node type -> field name -> access type (initializeOnly, inputOnly, outputOnly, inputOutput)."""
    fields: dict[str, dict[str, str]] = {}
    for row in read_table("x3d-fields.tsv"):
        fields.setdefault(row["node"], {})[row["field"]] = row["access"]
    return fields
