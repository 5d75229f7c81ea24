"""What the converter makes of a figure, before anyone converts it: its parts and their H-Anim
joints, the groups it does not know, its units and height, the level of articulation, whether
its seams are welded, and the warnings a conversion would give.

The facts come from the pipeline's own stages (pipeline.build), so they are the ones a
conversion acts on.  The dictionary's keys are a stable interface (`inspect --json`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .extract_joints import WELD_TOLERANCE, seam_r0, standing_height, welded_vertices
from .jobs import STDIN_NAME, STDIO, readable
from .map_parts import group_part, part_map, shorten
from .model import Figure
from .options import Options
from .pipeline import build
from .units import height_text
from .scene import X3D_VERSIONS

HEIGHT_DECIMALS = 9  # of the height in the OBJ's units: the unit's scale, without float noise


def inspect_figure(source: str | Path, options: Options | None = None) -> dict:
    """The figure's facts as plain data (see the module doc); raises ConversionError as convert does."""
    options = options or Options()
    with readable(str(source)) as path:
        result = build(path, dataclasses.replace(options, animation=None))  # no motion: it says nothing here
    figure, humanoid = result.figure, result.humanoid
    units = figure.units
    seams = seam_welds(figure)
    welded = sum(seam["welded"] for seam in seams.values())
    closed = sum(not seam["welded"] and seam["coincident_vertices"] > 0 for seam in seams.values())
    return {
        "source": STDIN_NAME if str(source) == STDIO else str(source),
        "units": {
            "name": units.name,
            "detected": units.detected,
            "metres_per_unit": units.metres_per_unit,
            "height_in_units": round(units.height_in_units, HEIGHT_DECIMALS),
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
        "unknown_groups": unknown_groups(figure, X3D_VERSIONS[options.x3d_version].hanim, options.part_map),
        "seams": {"count": len(seams), "welded": welded, "coincident": closed, "apart": len(seams) - welded - closed},
        "welded": bool(seams) and welded == len(seams),
        "warnings": list(result.warnings),
    }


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
            distance, _ = cKDTree(vertices[others]).query(vertices[own], distance_upper_bound=tolerance)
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


def format_text(facts: dict) -> str:
    """The facts for a person to read."""
    units = facts["units"]
    how = "detected" if units["detected"] else "given"
    seams = facts["seams"]
    lines = [
        f"{facts['source']}: {len(facts['parts'])} parts, {facts['joints']} joints, "
        f"H-Anim {facts['hanim_version']}, LOA {facts['loa']}",
        f"units: {units['name']} ({how}), height {height_text(units['name'], units['height_in_units'], facts['height'])}",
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
        lines.append(f"  '{group['group']}' (line {group['line']}, {group['faces']} faces) joins {group['joined']}")
    lines.append("warnings: " + ("none" if not facts["warnings"] else ""))
    lines += [f"  {warning}" for warning in facts["warnings"]]
    return "\n".join(lines) + "\n"


def _seam_text(seam: dict | None) -> str:
    if seam is None:
        return "root"
    parent = seam["parent"]
    if seam["welded"]:
        return f"welded to {parent} ({seam['shared_vertices']} shared vertices)"
    if seam["coincident_vertices"]:
        return f"meets {parent} at {seam['coincident_vertices']} coincident vertices, not welded"
    return f"not welded to {parent}"
