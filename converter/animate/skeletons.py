"""Which H-Anim joint each joint of a BVH clip drives: the known skeletons (schemas/bvh-skeletons.tsv),
the one a clip follows decided from its whole hierarchy, and a --motion-map file's own names.

A clip follows the skeleton of which most of its joints have both the name and the parent; a joint
with no H-Anim joint of its own folds into its nearest mapped ancestor.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

from .. import tables
from ..errors import ConversionError
from ..map_parts import load_map_file
from ..model import Clip

ROOT = "humanoid_root"  # the figure's root joint: the clip's root always drives it
LEGS = ("l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle")  # a clip must drive these to move the legs
SPINE_PREFIXES = ("vl", "vt", "vc")  # H-Anim's vertebrae; with the skull base, the spine
SPINE_END = "skullbase"
MAP_TABLES = {"base", "joints"}  # what a --motion-map file holds
SHOWN_NAMES = 6  # an error names this many of the clip's joints
NAMESPACE = ":"  # "mixamorig:Hips": the part before the last one is a namespace


@dataclass(frozen=True)
class ClipNames:
    """The H-Anim 1.0 joint each clip joint drives (None: folded into its nearest mapped ancestor),
    and the skeleton that named them: its title, and how many clip joints matched it."""

    hanim: list[str | None]
    convention: str | None
    title: str
    matched: int

    @functools.cached_property
    def index(self) -> dict[str, int]:
        """H-Anim joint -> the clip joint that drives it."""
        return {name: i for i, name in enumerate(self.hanim) if name is not None}


def plain_name(name: str) -> str:
    """A joint's name without its namespace, in lower case: how the tables match it."""
    return name.rsplit(NAMESPACE, 1)[-1].strip().lower()


def name_clip(clip: Clip, motion_map: str | Path | None = None) -> ClipNames:
    """The clip's joints named as H-Anim joints, by the skeleton it follows and the motion map's
    own names; a ConversionError when no legs or no spine can be named."""
    overrides, base = _motion_map(Path(motion_map)) if motion_map is not None else ({}, None)
    convention, matched = (base, _score(clip, base)) if base else detect(clip)
    known = tables.bvh_skeletons().get(convention, {}) if convention else {}
    hanim = [known[plain_name(n)].hanim if plain_name(n) in known else None for n in clip.names]
    for i, name in enumerate(clip.names):
        for key in (name, plain_name(name)):
            if key in overrides:
                hanim[i] = overrides[key]
    hanim = _first_of_each(hanim)
    if ROOT not in hanim:
        hanim[0] = ROOT
    title = tables.bvh_conventions()[convention] if convention else "named by the motion map"
    if motion_map is not None and convention:
        title += ", with the motion map"
    names = ClipNames(hanim, convention, title, matched)
    _check_coverage(clip, names, motion_map)
    _check_order(clip, names, motion_map)
    return names


def detect(clip: Clip) -> tuple[str | None, int]:
    """The known skeleton most of whose joints the clip has with their parents, and how many; None, 0
    when it has none of them."""
    scores = {key: _score(clip, key) for key in tables.bvh_conventions()}
    best = max(scores, key=lambda key: scores[key])  # the first of equals, in the table's order
    return (best, scores[best]) if scores[best] else (None, 0)


def _score(clip: Clip, convention: str) -> int:
    known = tables.bvh_skeletons()[convention]
    found = 0
    for name, parent in zip(clip.names, clip.parents):
        row = known.get(plain_name(name))
        if row is None:
            continue
        parent_name = plain_name(clip.names[parent]) if parent >= 0 else None
        found += (row.parent.lower() if row.parent else None) == parent_name
    return found


def _first_of_each(hanim: list[str | None]) -> list[str | None]:
    """Each H-Anim joint driven by its first clip joint only (parents come first: the one nearest the root)."""
    seen: set[str] = set()
    out = []
    for name in hanim:
        out.append(name if name not in seen else None)
        if name is not None:
            seen.add(name)
    return out


def _motion_map(path: Path) -> tuple[dict[str, str | None], str | None]:
    """A motion map's joint names (clip joint -> H-Anim 1.0 joint, None to fold) and its base skeleton."""
    data = load_map_file(path, "motion map", "'joints' and an optional 'base'")
    unknown = set(data) - MAP_TABLES
    if unknown:
        raise ConversionError(f"unknown entry {sorted(unknown)[0]!r}; a motion map holds 'base' and 'joints'", str(path))
    base = data.get("base")
    if base is not None and base not in tables.bvh_conventions():
        raise ConversionError(f"base {base!r} is no known skeleton; known: {', '.join(tables.bvh_conventions())}",
                              str(path))
    joints = data.get("joints", {})
    if not isinstance(joints, dict):
        raise ConversionError("'joints' is a table of BVH joint = H-Anim joint", str(path))
    standard = tables.standard("1.0").joints
    older = tables.hanim_1_equivalents()
    out: dict[str, str | None] = {}
    for name, hanim in joints.items():
        if not isinstance(hanim, str):
            raise ConversionError(f"joint {name!r}: the H-Anim joint is a name, or \"\" for none", str(path))
        hanim = older.get(hanim, hanim) if hanim else None
        if hanim is not None and hanim not in standard:
            raise ConversionError(f"joint {name!r}: {joints[name]!r} is no H-Anim joint", str(path))
        out[name] = hanim
    return out, base


def _check_coverage(clip: Clip, names: ClipNames, motion_map) -> None:
    driven = set(names.index)
    spine = any(n == SPINE_END or n.startswith(SPINE_PREFIXES) for n in driven)
    missing = [n for n in LEGS if n not in driven]
    if missing or not spine:
        shown = ", ".join(clip.names[:SHOWN_NAMES]) + (", ..." if len(clip.names) > SHOWN_NAMES else "")
        what = f"no legs ({', '.join(missing)})" if missing else "no spine"
        how = "" if motion_map else "; name them with --motion-map"
        raise ConversionError(f"{what} can be mapped among the clip's joints ({shown}){how}", clip.source, clip.lines[0])


def _check_order(clip: Clip, names: ClipNames, motion_map) -> None:
    """Each mapped joint's nearest mapped ancestor drives one of its H-Anim ancestors."""
    standard = tables.standard("1.0")
    for i, name in enumerate(names.hanim):
        parent = nearest_mapped_ancestor(clip, names, i)
        if name is None or parent is None:
            continue
        above = names.hanim[parent]
        if above not in standard.ancestors(name):
            where = str(motion_map) if motion_map else clip.source
            raise ConversionError(f"joint {clip.names[i]} drives {name}, but its ancestor {clip.names[parent]} drives "
                                  f"{above}, which is not above {name} in H-Anim", where,
                                  None if motion_map else clip.lines[i])


def nearest_mapped_ancestor(clip: Clip, names: ClipNames, joint: int) -> int | None:
    """The nearest ancestor of a clip joint that drives an H-Anim joint, or None."""
    parent = int(clip.parents[joint])
    while parent >= 0 and names.hanim[parent] is None:
        parent = int(clip.parents[parent])
    return parent if parent >= 0 else None
