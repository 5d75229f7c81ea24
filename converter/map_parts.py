"""Name the mesh's groups as body parts (poser-parts.tsv and its aliases) and map each to its
H-Anim joint: a part's parent is its nearest present Poser ancestor, and a group that is no known
part joins the part it touches most.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import tables
from .errors import ConversionError
from .geometry import NearestTree
from .joint_names import did_you_mean, joint_hint
from .model import Figure, Mesh, Part

_FIGURE_SUFFIX = re.compile(r"^(.*?):(\d+)$")  # a group name's ":N" figure number
SHOWN_GROUPS = 30  # an error for a file of no known parts names its groups, up to this many: a Poser figure's main parts
NAME_WIDTH = 60  # a name in a message is cut to this many characters
MOST_UNMAPPED = 0.5  # more than this share of the faces in no known part: not a segmented figure the table knows
NO_GROUP = ("default",)  # the group of faces that come before any g or o line (formats.obj)
HINT = "map them with --map FILE (`poser2hanim inspect FILE` sketches one)"


@dataclass(frozen=True)
class PartMap:
    """The Poser part table for one H-Anim version, with any user overrides."""

    parts: dict[str, tables.PartDef]
    aliases: dict[str, str]

    def canonical(self, name: str) -> str | None:
        """The part a name or alias stands for, or None."""
        if name in self.parts:
            return name
        return self.aliases.get(name)


def part_map(version: str = "1.0", overrides: str | Path | None = None) -> PartMap:
    """The part table for the H-Anim version, with the overrides of a TOML or JSON part map file."""
    parts = dict(tables.poser_parts(version))
    aliases = dict(tables.poser_aliases())
    if overrides is not None:
        _apply_overrides(parts, aliases, Path(overrides), version)
    return PartMap(parts, aliases)


def _apply_overrides(parts, aliases, path: Path, version: str) -> None:
    data = load_map_file(path)
    unknown = set(data) - {"aliases", "parts"}
    if unknown:
        raise ConversionError(f"unknown table {sorted(unknown)[0]!r}; use 'aliases' and 'parts'", str(path))
    for alias, part in data.get("aliases", {}).items():
        if part not in parts:
            raise ConversionError(f"alias {alias!r} names {part!r}, which is no part{did_you_mean(part, parts)}",
                                  str(path))
        aliases[alias] = part
    joints = tables.standard(version).joints
    for name, row in data.get("parts", {}).items():
        base = parts.get(name)
        if base is None and "joint" not in row:
            raise ConversionError(f"new part {name!r} needs a joint", str(path))
        joint = row.get("joint", base.joint if base else None)
        if joint not in joints:
            raise ConversionError(f"part {name!r}: {joint!r} is no H-Anim {version} joint{joint_hint(joint, version)}",
                                  str(path))
        parent = row.get("parent", base.parent if base else None)
        if parent is not None and parent not in parts:
            raise ConversionError(f"part {name!r}: parent {parent!r} is no part{did_you_mean(parent, parts)}",
                                  str(path))
        centre_from = row.get("centre_from", base.centre_from if base else "seam")
        if centre_from not in tables.CENTRE_SOURCES:
            raise ConversionError(f"part {name!r}: centre_from must be one of {', '.join(tables.CENTRE_SOURCES)}",
                                  str(path))
        parts[name] = tables.PartDef(
            name, parent, joint, bool(row.get("spine", base.spine if base else False)),
            row.get("end_site", base.end_site if base else None), centre_from,
        )


def load_map_file(path: Path, what: str = "part map", holds: str = "'aliases' and 'parts'") -> dict:
    """A TOML (or, by its .json name, JSON) table of tables: the ``what`` file, which holds ``holds``."""
    try:
        text = path.read_bytes()
    except OSError as e:
        raise ConversionError(f"cannot read the {what}: {e.strerror}", str(path)) from None
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            data = tomllib.loads(text.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as e:
        line = getattr(e, "lineno", None)
        raise ConversionError(f"not a valid {what}: {e}", str(path), line) from None
    if not isinstance(data, dict):
        raise ConversionError(f"a {what} is a table of {holds}", str(path))
    return data


def map_parts(mesh: Mesh, version: str = "1.0", mapping: PartMap | None = None) -> Figure:
    """Cut the mesh into Poser parts mapped to H-Anim joints of the given version."""
    mapping = mapping or part_map(version)
    warnings: list[str] = []
    if mesh.face_count == 0:
        raise ConversionError("no faces: the file holds no polygon mesh", mesh.source, mesh.line_count)
    names = _hierarchy_order(mapping)
    group_code = _name_groups(mesh, mapping, names, warnings)
    face_code = group_code[mesh.face_group]
    check_mapped(mesh, face_code)
    face_code = _merge_unknown_groups(mesh, face_code, group_code, names, warnings)
    parts = _build_parts(mesh, mapping, names, face_code)
    _check_root(parts, mesh)
    return Figure(mesh=mesh, parts=parts, hanim_version=version, warnings=warnings)


class UnmappedError(ConversionError):
    """The groups do not name the figure's parts: inspect lists them instead of failing."""


def check_mapped(mesh: Mesh, face_code: np.ndarray) -> None:
    """Fail when the mesh is one group, names no known part, or leaves most faces in no known part."""
    used = np.unique(mesh.face_group)
    if len(used) == 1 and mesh.group_names[used[0]] == NO_GROUP and face_code[0] < 0:
        raise UnmappedError("the mesh is a single group (no g or o lines name its parts): poser2hanim needs one "
                              "group per body part (hip, abdomen, chest, neck, head, lThigh, ...), as Poser exports "
                              "a figure", mesh.source)
    unmapped = int(np.count_nonzero(face_code < 0))
    if unmapped == mesh.face_count:
        groups = [shorten(" ".join(mesh.group_names[g])) for g in used]
        raise UnmappedError(f"no known body part among the {len(groups)} groups: {listing(groups, SHOWN_GROUPS)}; "
                              f"name them as Poser's parts (hip, abdomen, chest, ...) or {HINT}", mesh.source)
    if unmapped > MOST_UNMAPPED * mesh.face_count:
        raise UnmappedError(f"{unmapped} of {mesh.face_count} faces ({unmapped / mesh.face_count:.0%}) belong to no "
                              f"known body part: name their groups as Poser's parts or {HINT}", mesh.source)


def listing(names: list[str], limit: int) -> str:
    """The names, comma-separated: all of them, or the first limit and how many more."""
    shown = ", ".join(names[:limit])
    return shown if len(names) <= limit else f"{shown} and {len(names) - limit} more"


def _hierarchy_order(mapping: PartMap) -> list[str]:
    """Part names with every parent before its children."""
    order: list[str] = []
    def visit(name: str) -> None:
        parent = mapping.parts[name].parent
        if parent is not None and parent not in order:
            visit(parent)
        if name not in order:
            order.append(name)
    for name in mapping.parts:
        visit(name)
    return order


def _name_groups(mesh: Mesh, mapping: PartMap, names: list[str], warnings: list[str]) -> np.ndarray:
    """The part code of each group (an index into names), or -1; only the first figure of a file."""
    code = {name: i for i, name in enumerate(names)}
    named = [group_part(tokens, mapping) for tokens in mesh.group_names]
    figures = sorted({figure for _, figure in named if figure is not None})
    if len(figures) > 1:
        warnings.append(f"the file holds figures {', '.join(map(str, figures))}; converting figure {figures[0]} only")
    keep = figures[0] if figures else None
    return np.array(
        [code[part] if part is not None and figure in (keep, None) else -1 for part, figure in named], dtype=np.int64
    )


def group_part(tokens: tuple[str, ...], mapping: PartMap) -> tuple[str | None, int | None]:
    """The part a group's names map to, and its figure number (the `:N` suffix), or (None, None)."""
    for token in tokens:
        match = _FIGURE_SUFFIX.match(token)
        name, figure = (match.group(1), int(match.group(2))) if match else (token, None)
        part = mapping.canonical(name)
        if part is not None:
            return part, figure
    return None, None


def _merge_unknown_groups(mesh, face_code, group_code, names, warnings) -> np.ndarray:
    """Give each unknown group's faces to the known part nearest to most of its vertices."""
    unknown_groups = [g for g in np.unique(mesh.face_group).tolist() if group_code[g] < 0]
    if not unknown_groups:
        return face_code
    known_faces = np.flatnonzero(face_code >= 0)
    known_vertices, owner_face = _face_vertices(mesh, known_faces, with_owner=True)
    tree = NearestTree(mesh.vertices[known_vertices])
    owner_code = face_code[known_faces][owner_face]
    face_code = face_code.copy()
    for group in unknown_groups:
        faces = np.flatnonzero(mesh.face_group == group)
        _, nearest = tree.query(mesh.vertices[_face_vertices(mesh, faces)])
        target = int(np.bincount(owner_code[nearest]).argmax())
        face_code[faces] = target
        name = shorten(" ".join(mesh.group_names[group]))
        line = mesh.group_lines[group]
        where = f" (line {line})" if line is not None else ""  # a glTF input's groups have no lines
        faces_text = "its 1 face joins" if len(faces) == 1 else f"its {len(faces)} faces join"
        warnings.append(f"unknown group '{name}'{where}: {faces_text} {names[target]}")
    return face_code


def _face_vertices(mesh: Mesh, faces: np.ndarray, with_owner: bool = False):
    """The distinct vertices of the given faces, sorted (and, for each, the position in faces of
    one that uses it)."""
    corners, _ = mesh.corners(faces)
    if not with_owner:
        used = np.zeros(len(mesh.vertices), dtype=bool)  # marking beats sorting for big parts
        used[mesh.corner_vertex[corners]] = True
        return np.flatnonzero(used)
    vertices, first = np.unique(mesh.corner_vertex[corners], return_index=True)
    face_of_corner = np.repeat(np.arange(len(faces)), mesh.face_sizes()[faces])
    return vertices, face_of_corner[first]


def _build_parts(mesh: Mesh, mapping: PartMap, names: list[str], face_code: np.ndarray) -> dict[str, Part]:
    order = np.argsort(face_code.astype(np.int16), kind="stable")  # a radix sort for 16-bit keys
    bounds = np.searchsorted(face_code[order], np.arange(len(names) + 1))
    present = [name for i, name in enumerate(names) if bounds[i + 1] > bounds[i]]
    groups = max(len(mesh.group_names), 1)
    pairs = np.flatnonzero(np.bincount(face_code * groups + mesh.face_group, minlength=len(names) * groups))
    groups_of = {code: (pairs[pairs // groups == code] % groups).tolist() for code in range(len(names))}
    spine_joint = next((mapping.parts[n].joint for n in names if mapping.parts[n].spine), None)
    lowest_spine = next((n for n in present if mapping.parts[n].spine), None)
    parts = {}
    for name in present:
        i = names.index(name)
        faces = order[bounds[i]:bounds[i + 1]]
        definition = mapping.parts[name]
        parts[name] = Part(
            name=name,
            parent=_present_ancestor(mapping, definition.parent, set(present)),
            joint=spine_joint if name == lowest_spine else definition.joint,
            faces=faces,
            vertices=_face_vertices(mesh, faces),
            groups=sorted({" ".join(mesh.group_names[g]) for g in groups_of[i]}),
            spine=definition.spine,
            centre_from=definition.centre_from,
            line=min(mesh.group_lines[g] for g in groups_of[i]),
        )
    # a part ends its limb unless the limb goes on: some part below it has an end site of its own
    continued = set()
    for part in parts.values():
        if mapping.parts[part.name].end_site:
            ancestor = part.parent
            while ancestor is not None:
                continued.add(ancestor)
                ancestor = parts[ancestor].parent
    for part in parts.values():
        part.end_site = None if part.name in continued else mapping.parts[part.name].end_site
    return parts


def _present_ancestor(mapping: PartMap, parent: str | None, present: set[str]) -> str | None:
    while parent is not None and parent not in present:
        parent = mapping.parts[parent].parent
    return parent


def _check_root(parts: dict[str, Part], mesh: Mesh) -> None:
    roots = [p for p in parts.values() if p.parent is None]
    if len(roots) > 1:
        raise ConversionError(
            f"the parts {', '.join(p.name for p in roots)} have no common ancestor; the figure needs a hip",
            mesh.source, roots[1].line,
        )


def shorten(text: str, width: int = NAME_WIDTH) -> str:
    """A name fit for a one-line message: printable, and cut when long."""
    text = text.encode("unicode_escape").decode("ascii") if not text.isprintable() else text
    return text if len(text) <= width else text[: width - 1] + "…"
