"""Stage 2: Poser and DAZ part names to H-Anim joints, missing parts, unknown groups, --map."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import require_shared
from converter import tables
from converter.errors import ConversionError
from converter.formats import obj
from converter.map_parts import map_parts, part_map
from converter.model import Mesh


def regroup(mesh: Mesh, rename: dict[str, list[str]]) -> Mesh:
    """The mesh with some groups renamed, or split into consecutive pieces under several names."""
    names, face_group = [], np.empty_like(mesh.face_group)
    for g, tokens in enumerate(mesh.group_names):
        faces = np.flatnonzero(mesh.face_group == g)
        pieces = rename.get(tokens[0], [tokens[0]])
        for i, chunk in enumerate(np.array_split(faces, len(pieces))):
            face_group[chunk] = len(names)
            names.append((pieces[i],))
    return Mesh(mesh.source, mesh.vertices, mesh.face_start, mesh.corner_vertex, face_group, names,
                [1] * len(names), mesh.texcoords, mesh.normals, mesh.corner_texcoord, mesh.corner_normal)


@pytest.fixture(scope="module")
def makehuman():
    return obj.read(require_shared("models", "makehuman", "makehuman.obj"))


@pytest.fixture(scope="module")
def jin():
    return obj.read(require_shared("models", "KoreanCharacter01Jin", "KoreanCharacter01Jin.obj"))


def test_full_poser_figure_maps_every_part(makehuman):
    figure = map_parts(makehuman)
    assert len(figure.parts) == 52 and not figure.warnings
    assert figure.parts["lShldr"].joint == "l_shoulder" and figure.parts["lShldr"].parent == "lCollar"
    assert figure.parts["waist"].joint == "vl5"
    assert figure.parts["lIndex3"].end_site == "l_index_distal_tip"
    assert figure.parts["head"].end_site == "skull_tip"
    assert figure.parts["lHand"].end_site is None  # it has fingers
    covered = sum(len(p.faces) for p in figure.parts.values())
    assert covered == makehuman.face_count


def test_missing_parts_attach_to_the_nearest_present_ancestor(jin):
    figure = map_parts(jin)
    # no waist, abdomen, neck or collars: chest is the lowest spine part, shoulders hang on it
    assert figure.parts["chest"].parent == "hip" and figure.parts["chest"].joint == "vl5"
    assert figure.parts["lShldr"].parent == "chest"
    assert figure.parts["head"].parent == "chest"
    assert figure.parts["lHand"].end_site == "l_dactylion_pt"  # no fingers: the hand ends the arm


@pytest.mark.parametrize("version, detached", [("1.0", {"waist"}), ("2.0", set())])
def test_table_joints_are_standard_and_nest_like_their_parts(version, detached):
    """Every part's joint is in the standard, and so is every end site; a part's Poser parent's
    joint is its H-Anim ancestor, except where the standard hangs the spine on the root."""
    standard = tables.standard(version)
    parts = tables.poser_parts(version)
    for part in parts.values():
        assert part.joint in standard.joints, (version, part.part)
        if part.end_site:
            assert standard.is_site_name(part.end_site), (version, part.end_site)
    off_chain = {p.part for p in parts.values()
                 if p.parent and parts[p.parent].joint not in standard.ancestors(p.joint)}
    assert off_chain == detached


def test_daz_bend_and_twist_halves_merge(makehuman):
    daz = regroup(makehuman, {
        "lShldr": ["lShldrBend", "lShldrTwist"], "lForeArm": ["lForearmBend", "lForearmTwist"],
        "lThigh": ["lThighBend", "lThighTwist"], "hip": ["hip", "pelvis"],
        "waist": ["abdomenLower"], "abdomen": ["abdomenUpper"], "chest": ["chestLower", "chestUpper"],
        "neck": ["neckLower", "neckUpper"], "lToe": ["lMetatarsals", "lToe"],
    })
    figure = map_parts(daz)
    assert not figure.warnings
    for merged, pieces in (("lShldr", 2), ("lForeArm", 2), ("lThigh", 2), ("hip", 2)):
        assert figure.parts[merged].groups == sorted(figure.parts[merged].groups) and len(figure.parts[merged].groups) == pieces
    assert figure.parts["chestUpper"].joint == "vt6" and figure.parts["chestUpper"].parent == "chest"
    assert figure.parts["neckUpper"].parent == "neck"
    assert figure.parts["lCollar"].parent == "chestUpper"
    assert figure.parts["lMetatarsals"].joint == "l_subtalar" and figure.parts["lToe"].parent == "lMetatarsals"
    assert figure.parts["waist"].joint == "vl5" and figure.parts["abdomen"].joint == "vl1"


def test_unknown_groups_warn_and_join_the_part_they_touch(makehuman):
    renamed = regroup(makehuman, {"lEar": ["lEar"], "head": ["head", "hair_prop"]})
    figure = map_parts(renamed)
    assert any("hair_prop" in w and "join head" in w for w in figure.warnings)
    assert sum(len(p.faces) for p in figure.parts.values()) == makehuman.face_count


def test_figure_suffixes_and_extra_names(makehuman):
    renamed = regroup(makehuman, {n[0]: [f"{n[0]}:1"] for n in makehuman.group_names})
    renamed.group_names = [("Figure_1", n[0]) for n in renamed.group_names]
    assert len(map_parts(renamed).parts) == 52


def test_no_known_part_is_an_error(makehuman):
    renamed = regroup(makehuman, {n[0]: [f"thing{i}"] for i, n in enumerate(makehuman.group_names)})
    with pytest.raises(ConversionError, match="no known body part"):
        map_parts(renamed)


def test_map_file_adds_aliases_and_overrides_joints(makehuman, tmp_path):
    renamed = regroup(makehuman, {"chest": ["Torso_Upper"]})
    toml = tmp_path / "map.toml"
    toml.write_text('[aliases]\n"Torso_Upper" = "chest"\n\n[parts.chest]\njoint = "vt6"\n')
    figure = map_parts(renamed, mapping=part_map("1.0", toml))
    assert figure.parts["chest"].joint == "vt6" and not figure.warnings
    assert figure.parts["lThigh"].centre_from == "axis" and figure.parts["lShldr"].centre_from == "socket"
    toml.write_text('[parts.lThigh]\ncentre_from = "seam"\n')
    assert map_parts(makehuman, mapping=part_map("1.0", toml)).parts["lThigh"].centre_from == "seam"
    as_json = tmp_path / "map.json"
    as_json.write_text(json.dumps({"aliases": {"Torso_Upper": "chest"}}))
    assert "chest" in map_parts(renamed, mapping=part_map("1.0", as_json)).parts


@pytest.mark.parametrize("text, words", [
    ('[aliases]\n"x" = "nopart"\n', "no part"),
    ('[parts.chest]\njoint = "l_tail"\n', "no H-Anim"),
    ('[other]\n', "unknown table"),
    ('[aliases\n', "not a valid part map"),
    ('[parts.lThigh]\ncentre_from = "cup"\n', "centre_from must be one of seam, sphere, socket, axis, ends, section, dorsal"),
    # a misspelt name is offered the known one closest to it, a name of the other edition its name in this one
    ('[parts.chest]\njoint = "vt66"\n', r"did you mean vt6\?"),
    ('[parts.lHand]\njoint = "l_radiocarpal"\n', "the H-Anim 1.0 name is l_wrist"),
    ('[aliases]\n"x" = "lForeArmm"\n', r"did you mean lForeArm\?"),
    ('[parts.tail]\njoint = "l_wrist"\nparent = "hipp"\n', r"did you mean hip\?"),
])
def test_bad_map_files(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConversionError, match=words):
        part_map("1.0", path)
