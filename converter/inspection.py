"""What the converter makes of a figure, before anyone converts it: its parts and their H-Anim
joints, every group and the part it maps to, its up axis, units and height, the level of
articulation, whether its seams are welded, the warnings a conversion would give, and a --map
sketch for the groups it does not know.

The facts come from the pipeline's own stages (pipeline.build), so they are the ones a
conversion acts on.  The dictionary's keys are a stable interface (`inspect --json`).  A figure
whose groups name no parts is not an error here: its facts are its groups and the sketch.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import re
from pathlib import Path

import numpy as np

from . import formats
from .extract_joints import WELD_TOLERANCE, seam_r0, standing_height, welded_vertices
from .geometry import NearestTree
from .jobs import STDIN_NAME, STDIO, readable
from .map_parts import PartMap, UnmappedError, group_part, part_map, shorten
from .model import Figure, Mesh, Units
from .options import Options
from .pipeline import build
from .units import axis_label, axis_name, units_text, up_text
from .scene import X3D_VERSIONS

HEIGHT_DECIMALS = 9  # of the height in the OBJ's units: the unit's scale, without float noise
UNKNOWN_PART = "?"  # a --map sketch's part for a group whose name resembles none
SKETCH_CLOSE = 0.8  # difflib's similarity from which a part is guessed: Hips -> hip, not LeftArm -> lEar (0.75)
# a side spelt out (LeftHand, Hand_R, hand.l) as the l or r that starts Poser's part names
_SIDE_WORD = re.compile(r"^(left|right)[_ .-]?|[_ .-](l|r)$")


def inspect_figure(source: str | Path, options: Options | None = None) -> dict:
    """The figure's facts as plain data (see the module doc); raises ConversionError as convert does,
    but for groups that name no parts, whose facts it gives instead."""
    options = options or Options()
    label = STDIN_NAME if str(source) == STDIO else str(source)
    mapping = part_map(X3D_VERSIONS[options.x3d_version].hanim, options.part_map)
    with readable(str(source)) as path:
        try:
            result = build(path, dataclasses.replace(options, animation=None))  # no motion: it says nothing here
        except UnmappedError as e:
            mesh = (formats.reader_for(path) or formats.READERS[".obj"])(path)
            groups = group_facts(mesh, mapping)
            unknown = [g for g in groups if g["part"] is None]
            return {"source": label, "error": e.message, "groups": groups, "unknown_groups": unknown,
                    "map_sketch": map_sketch(unknown, mapping)}
    figure, humanoid = result.figure, result.humanoid
    units = figure.units
    seams = seam_welds(figure)
    welded = sum(seam["welded"] for seam in seams.values())
    closed = sum(not seam["welded"] and seam["coincident_vertices"] > 0 for seam in seams.values())
    groups = group_facts(figure.mesh, mapping)
    unknown = unknown_groups(figure, X3D_VERSIONS[options.x3d_version].hanim, options.part_map)
    return {
        "source": label,
        "up": {"axis": axis_label(units.up), "how": units.up_how},
        "units": {
            "name": units.name,
            "detected": units.detected,
            "metres_per_unit": units.metres_per_unit,
            "height_in_units": round(units.height_in_units, HEIGHT_DECIMALS),
            "note": units.note,
        },
        "height": figure.height,
        "hanim_version": humanoid.version,
        "loa": humanoid.loa,
        "joints": len(humanoid.joints),
        "parts": [
            {
                "part": part.name,
                "joint": part.joint,
                "parent": part.parent,
                "groups": part.groups,
                "line": part.line,
                "faces": int(len(part.faces)),
                "vertices": int(len(part.vertices)),
                "seam": seams.get(part.name),
            }
            for part in figure.parts.values()
        ],
        "groups": groups,
        "unknown_groups": unknown,
        "map_sketch": map_sketch([g for g in groups if g["part"] is None], mapping),
        "seams": {"count": len(seams), "welded": welded, "coincident": closed, "apart": len(seams) - welded - closed},
        "welded": bool(seams) and welded == len(seams),
        "warnings": list(result.warnings),
    }


def group_facts(mesh: Mesh, mapping: PartMap) -> list[dict]:
    """Every group with faces: its name, first line, face count, and the part its name maps to (or None)."""
    counts = np.bincount(mesh.face_group, minlength=len(mesh.group_names))
    return [{"group": shorten(" ".join(tokens)), "line": mesh.group_lines[index], "faces": int(counts[index]),
             "part": group_part(tokens, mapping)[0]}
            for index, tokens in enumerate(mesh.group_names) if counts[index]]


def map_sketch(unknown: list[dict], mapping: PartMap) -> str:
    """A --map file (TOML) for the unknown groups: each an alias of the part its name resembles most,
    or of "?" to fill in; '' when every group is known."""
    if not unknown:
        return ""
    known = {_plain(name): mapping.canonical(name) for name in (*mapping.parts, *mapping.aliases)}
    lines = ["# poser2hanim --map sketch: give each group the Poser part it is, then convert with --map FILE",
             "# parts: " + ", ".join(mapping.parts), "[aliases]"]
    for group in unknown:
        close = difflib.get_close_matches(_plain(group["group"]), list(known), n=1, cutoff=SKETCH_CLOSE)
        part = known[close[0]] if close else UNKNOWN_PART
        note = "  # a guess from the name: check it" if close else ""
        lines.append(f"{json.dumps(group['group'])} = {json.dumps(part)}{note}")
    return "\n".join(lines) + "\n"


def seam_welds(figure: Figure) -> dict[str, dict]:
    """For each part below the root, how it meets its parent: the vertices both use (a welded
    seam), and the child's other vertices that lie where a parent vertex lies (coincident
    duplicates: closed, but not welded)."""
    vertices = figure.mesh.vertices
    height = standing_height(figure)
    seams = {}
    for part in figure.parts.values():
        if part.parent is None:
            continue
        tolerance = WELD_TOLERANCE * seam_r0(figure, part, height)  # as extract_joints tells one place
        parent = figure.parts[part.parent].vertices
        shared = welded_vertices(figure, part.name, part.parent)
        own = np.setdiff1d(part.vertices, shared, assume_unique=True)
        others = np.setdiff1d(parent, shared, assume_unique=True)
        coincident = 0
        if len(own) and len(others):
            distance, _ = NearestTree(vertices[others]).query(vertices[own], distance_upper_bound=tolerance)
            coincident = int(np.count_nonzero(distance <= tolerance))
        seams[part.name] = {
            "parent": part.parent,
            "shared_vertices": int(len(shared)),
            "coincident_vertices": coincident,
            "welded": bool(len(shared)),
        }
    return seams


def unknown_groups(figure: Figure, hanim_version: str, overrides: str | Path | None = None) -> list[dict]:
    """The groups that name no known part, and the part each one's faces joined (map_parts)."""
    mesh = figure.mesh
    mapping = part_map(hanim_version, overrides)
    counts = np.bincount(mesh.face_group, minlength=len(mesh.group_names))
    joined = {group: part.name for part in figure.parts.values() for group in part.groups}
    found = []
    for index, tokens in enumerate(mesh.group_names):
        if counts[index] == 0 or group_part(tokens, mapping)[0] is not None:
            continue
        name = " ".join(tokens)
        found.append({"group": shorten(name), "line": mesh.group_lines[index], "faces": int(counts[index]),
                      "joined": joined.get(name)})
    return found


def _plain(name: str) -> str:
    """A name as the sketch compares it: lower case, its side as a leading l or r."""
    name = name.lower()
    match = _SIDE_WORD.search(name)
    if match is None:
        return name
    side = (match.group(1) or match.group(2))[0]
    return side + name[:match.start()] + name[match.end():]


def format_text(facts: dict) -> str:
    """The facts for a person to read."""
    if "error" in facts:
        return _groups_text(facts)
    units = facts["units"]
    found = Units(units["name"], units["metres_per_unit"], units["detected"], units["height_in_units"],
                  axis_name(facts["up"]["axis"]), facts["up"]["how"], units["note"])
    seams = facts["seams"]
    lines = [
        f"{facts['source']}: {len(facts['parts'])} parts, {facts['joints']} joints, "
        f"H-Anim {facts['hanim_version']}, LOA {facts['loa']}",
        f"up: {up_text(found)}",
        f"units: {units_text(found, facts['height'])}",
        f"seams: {seams['welded']} of {seams['count']} welded, {seams['coincident']} closed by coincident vertices, "
        f"{seams['apart']} apart" + (" (welded)" if facts["welded"] else ""),
        "parts:",
    ]
    width = max((len(p["part"]) for p in facts["parts"]), default=len("part"))
    joint_width = max((len(p["joint"]) for p in facts["parts"]), default=len("joint"))
    for part in facts["parts"]:
        lines.append(f"  {part['part']:<{width}}  -> {part['joint']:<{joint_width}}  {_seam_text(part['seam'])}")
    lines.append("unknown groups: " + ("none" if not facts["unknown_groups"] else ""))
    for group in facts["unknown_groups"]:
        lines.append(f"  '{group['group']}' (line {group['line']}, {faces_text(group['faces'])}) joins {group['joined']}")
    lines.append("warnings: " + ("none" if not facts["warnings"] else ""))
    lines += [f"  {warning}" for warning in facts["warnings"]]
    if facts["map_sketch"]:
        lines += ["--map sketch (TOML):", facts["map_sketch"].rstrip("\n")]
    return "\n".join(lines) + "\n"


def _groups_text(facts: dict) -> str:
    """A figure whose groups name no parts: why, each group, and the --map sketch."""
    lines = [f"{facts['source']}: {facts['error']}", "groups:"]
    lines += [f"  '{g['group']}' (line {g['line']}, {faces_text(g['faces'])})" for g in facts["groups"]]
    if facts["map_sketch"]:
        lines += ["--map sketch (TOML):", facts["map_sketch"].rstrip("\n")]
    return "\n".join(lines) + "\n"


def faces_text(count: int) -> str:
    return "1 face" if count == 1 else f"{count} faces"


def _seam_text(seam: dict | None) -> str:
    if seam is None:
        return "root"
    parent = seam["parent"]
    if seam["welded"]:
        return f"welded to {parent} ({seam['shared_vertices']} shared vertices)"
    if seam["coincident_vertices"]:
        return f"meets {parent} at {seam['coincident_vertices']} coincident vertices, not welded"
    return f"not welded to {parent}"
