"""X3D 4.0 with HAnim 2.0, and skinned humanoids with rigid and smooth weights."""

from __future__ import annotations

import numpy as np
import pytest
from lxml import etree
from scipy.spatial import cKDTree

from cli_run import invoke
from conftest import SAMPLES, require_shared
from converter import tables
from converter.animate import rotations_at
from converter.build_humanoid import level_of_articulation
from converter.kinematics import Body
from converter.pipeline import Options, convert
from converter.skin import MAX_INFLUENCES, seams
from converter.validate import check_hanim, parse_document, validate_file


@pytest.fixture(scope="module")
def xsd40():
    path = require_shared("schemas", "x3d", "x3d-4.0.xsd")
    return etree.XMLSchema(etree.parse(str(path)))


def numbers(text: str) -> np.ndarray:
    return np.array(text.split(), float)


# X3D 4.0, HAnim 2.0

@pytest.fixture(scope="module")
def edition_2(tmp_path_factory):
    target = tmp_path_factory.mktemp("v4") / "makehuman.x3d"
    result = convert(require_shared("models", "makehuman", "makehuman.obj"), target, Options(x3d_version="4.0"))
    return result, parse_document(target)


@pytest.mark.slow  # the edition_2 fixture: MakeHuman converted to X3D 4.0
def test_x3d_4_output_is_valid_against_the_4_0_schema(edition_2, xsd40):
    _, tree = edition_2
    assert xsd40.validate(tree), xsd40.error_log
    assert check_hanim(tree) == []


@pytest.mark.slow  # the edition_2 fixture: MakeHuman converted to X3D 4.0
def test_x3d_4_output_speaks_hanim_2(edition_2):
    result, tree = edition_2
    root = tree.getroot()
    assert root.get("version") == "4.0" and root.find("head/component").get("name") == "HAnim"
    humanoid = root.find(".//HAnimHumanoid")
    assert humanoid.get("version") == "2.0" and humanoid.get("skeletalConfiguration") == "BASIC"
    names = {j.get("name") for j in root.iter("HAnimJoint") if j.get("DEF")}
    assert {"l_radiocarpal", "r_radiocarpal", "l_talocrural", "r_talocrural"} <= names
    assert not names & {"l_wrist", "r_wrist", "l_ankle", "r_ankle"}
    standard = tables.standard("2.0")
    assert names <= set(standard.joints)
    assert int(humanoid.get("loa")) == level_of_articulation(names, standard) == result.humanoid.loa


@pytest.mark.slow  # the edition_2 fixture: MakeHuman converted to X3D 4.0
def test_the_salute_moves_the_hanim_2_wrist(edition_2):
    result, tree = edition_2
    moved = {i.joint for i in result.motion.interpolators}
    assert "r_radiocarpal" in moved and "r_wrist" not in moved
    routed = {r.get("toNode") for r in tree.getroot().iter("ROUTE") if r.get("toField") == "set_rotation"}
    assert "makehuman_r_radiocarpal" in routed, "X3D 4.0 DEFs start with the humanoid's name"


def test_level_of_articulation_counts_whole_levels():
    standard = tables.standard("2.0")
    by_level = lambda top: {j.name for j in standard.joints.values() if j.loa <= top}  # noqa: E731
    assert level_of_articulation(by_level(4), standard) == 4
    assert level_of_articulation(by_level(2), standard) == 2
    assert level_of_articulation(by_level(2) - {"l_elbow"}, standard) == 0
    assert level_of_articulation(by_level(3) - {"humanoid_root"}, standard) == -1
    one = tables.standard("1.0")
    assert level_of_articulation({j.name for j in one.joints.values() if j.loa <= 1}, one) == 1


# Skinned humanoids

@pytest.fixture(scope="module")
def skinned(tmp_path_factory):
    """(result, tree) for the welded sample with rigid and with smooth weights, in 3.3 and 4.0."""
    folder = tmp_path_factory.mktemp("skin")
    made = {}
    for label, options in {
        "rigid": Options(skin="skinned"),
        "smooth": Options(skin="skinned", smooth_weights=True),
        "smooth-4.0": Options(skin="skinned", smooth_weights=True, x3d_version="4.0"),
    }.items():
        target = folder / f"{label}.x3d"
        made[label] = (convert(SAMPLES / "welded.obj", target, options), parse_document(target))
    return made


def weights_of(tree) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """The skin points and each joint's (indices, weights), read back from the document."""
    root = tree.getroot()
    coordinate = root.find(".//HAnimHumanoid/Coordinate[@containerField='skinCoord']")
    points = numbers(coordinate.get("point")).reshape(-1, 3)
    weights = {j.get("name"): (numbers(j.get("skinCoordIndex")).astype(int), numbers(j.get("skinCoordWeight")))
               for j in root.iter("HAnimJoint") if j.get("skinCoordIndex")}
    return points, weights


def per_vertex(count: int, weights: dict) -> tuple[np.ndarray, np.ndarray]:
    totals, influences = np.zeros(count), np.zeros(count, int)
    for indices, values in weights.values():
        np.add.at(totals, indices, values)
        np.add.at(influences, indices, 1)
    return totals, influences


@pytest.mark.slow  # the skinned fixture: three skinned conversions
@pytest.mark.parametrize("label", ["rigid", "smooth", "smooth-4.0"])
def test_skinned_output_is_valid(skinned, label, xsd33, xsd40):
    _, tree = skinned[label]
    schema = xsd40 if label.endswith("4.0") else xsd33
    assert schema.validate(tree), schema.error_log
    assert check_hanim(tree) == []


@pytest.mark.slow  # the skinned fixture: three skinned conversions
@pytest.mark.parametrize("label", ["rigid", "smooth", "smooth-4.0"])
def test_one_coordinate_serves_skin_coord_and_the_skin(skinned, label):
    _, tree = skinned[label]
    humanoid = tree.getroot().find(".//HAnimHumanoid")
    coordinate = humanoid.find("Coordinate[@containerField='skinCoord']")
    shape = humanoid.find("Shape[@containerField='skin']")
    assert coordinate.get("DEF") and shape.find("IndexedFaceSet/Coordinate").get("USE") == coordinate.get("DEF")
    assert len(tree.getroot().findall(".//Coordinate[@point]")) == 1, "the skin's points, once"
    assert all(s.find(".//Shape") is None for s in humanoid.iter("HAnimSegment")), "segments carry no geometry"
    assert len([s for s in humanoid.iter("HAnimSegment") if s.get("DEF")]) == 54


@pytest.mark.slow  # the skinned fixture: three skinned conversions
@pytest.mark.parametrize("label", ["rigid", "smooth", "smooth-4.0"])
def test_weights_sum_to_one_with_at_most_four_joints(skinned, label):
    result, tree = skinned[label]
    points, weights = weights_of(tree)
    totals, influences = per_vertex(len(points), weights)
    assert np.abs(totals - 1).max() < 1e-4
    assert influences.min() == 1 and influences.max() <= MAX_INFLUENCES
    assert len(points) == len(result.figure.mesh.vertices), "the welded sample uses every vertex once"
    if label == "rigid":
        assert influences.max() == 1
    else:
        assert 0.05 < (influences > 1).mean() < 0.9, "blending happens at the seams, not everywhere"


def largest_weight_step(tree) -> float:
    """The largest change of any joint's weight along an edge of the skin mesh."""
    points, weights = weights_of(tree)
    faces = numbers(tree.getroot().find(".//Shape[@containerField='skin']/IndexedFaceSet").get("coordIndex"))
    edges = edge_pairs(faces.astype(int))
    worst = 0.0
    for indices, values in weights.values():
        full = np.zeros(len(points))
        full[indices] = values
        worst = max(worst, float(np.abs(full[edges[:, 0]] - full[edges[:, 1]]).max()))
    return worst


@pytest.mark.slow  # the skinned fixture: three skinned conversions
def test_smooth_weights_change_gently_across_edges(skinned):
    """1 for rigid skins, where a seam's two sides jump from one joint to the other; far less when smooth."""
    assert largest_weight_step(skinned["rigid"][1]) == pytest.approx(1.0)
    assert largest_weight_step(skinned["smooth"][1]) <= 0.5


def test_smooth_weights_blend_parts_that_touch_without_being_parent_and_child(tmp_path):
    """MakeHuman's upper arms meet the chest beside the collars: those seams blend too."""
    target = tmp_path / "makehuman.x3d"
    result = convert(require_shared("models", "makehuman", "makehuman.obj"), target,
                     Options(skin="skinned", smooth_weights=True, animation="none"))
    parts = list(result.figure.parts)
    touching = {(parts[s.part], parts[s.other]) for s in seams(result.figure, result.skeleton)}
    assert {("rShldr", "chest"), ("lShldr", "chest")} <= touching
    assert largest_weight_step(parse_document(target)) <= 0.5


def edge_pairs(coord_index: np.ndarray) -> np.ndarray:
    ends = np.flatnonzero(coord_index < 0)
    starts = np.r_[0, ends[:-1] + 1]
    pairs = []
    for start, end in zip(starts, ends):  # a test helper over a few thousand faces
        face = coord_index[start:end]
        pairs.append(np.c_[face, np.roll(face, -1)])
    return np.concatenate(pairs)


@pytest.mark.slow  # the skinned fixture: three skinned conversions
def test_blending_stays_within_the_band_of_a_seam(skinned):
    result, tree = skinned["smooth"]
    points, weights = weights_of(tree)
    _, influences = per_vertex(len(points), weights)
    blended = points[influences > 1]
    found = seams(result.figure, result.skeleton)
    assert len(found) >= len(result.figure.parts) - 1, "every part's seam with its parent at least"
    nearest = np.full(len(blended), np.inf)
    for seam in found:
        gaps = cKDTree(seam.points).query(blended)[0]
        nearest = np.minimum(nearest, gaps / seam.band)
    assert nearest.max() <= 1 + 1e-9


@pytest.mark.slow  # the skinned fixture: three skinned conversions
def test_rigid_skin_at_the_salute_is_where_the_rigid_segments_are(skinned):
    """Linear blend skinning with the rigid weights puts every vertex where its part's segment takes it."""
    result, tree = skinned["rigid"]
    humanoid, motion = result.humanoid, result.motion
    body = Body.from_humanoid(humanoid)
    motions = body.transforms_from_rotations(rotations_at(body, motion, 0.5))
    points, weights = weights_of(tree)
    posed = np.zeros_like(points)
    for joint, (indices, values) in weights.items():
        transform = motions[body.index[joint]]
        posed[indices] += values[:, None] * (points[indices] @ transform[:3, :3].T + transform[:3, 3])
    moved = np.linalg.norm(posed - points, axis=1)
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    assert moved.max() > 0.3 * height, "the salute lifts the hand"
    hand = humanoid.joint("r_wrist").segment.geometry.points
    transform = motions[body.index["r_wrist"]]
    expected = hand @ transform[:3, :3].T + transform[:3, 3]
    # every posed hand vertex of the skin is one of the rigid hand's posed vertices
    gaps = np.linalg.norm(posed[weights["r_wrist"][0]][:, None] - expected[None], axis=2).min(axis=1)
    assert gaps.max() < 1e-5


@pytest.mark.slow  # the skinned fixture: three skinned conversions
def test_validate_catches_broken_skin_weights(skinned, tmp_path):
    _, tree = skinned["smooth"]
    root = etree.fromstring(etree.tostring(tree))
    joint = root.find(".//HAnimJoint[@name='l_knee']")
    joint.set("skinCoordIndex", joint.get("skinCoordIndex") + " 999999")
    path = tmp_path / "broken.x3d"
    etree.ElementTree(root).write(str(path))
    problems = [p.message for p in validate_file(path).problems]
    assert any("l_knee" in p and "equal length" in p for p in problems), problems
    joint.set("skinCoordWeight", joint.get("skinCoordWeight") + " 0.5")
    etree.ElementTree(root).write(str(path))
    problems = [p.message for p in validate_file(path).problems]
    assert any("l_knee" in p and "outside the" in p for p in problems), problems


@pytest.mark.parametrize("args, words", [
    (["--smooth-weights"], "--smooth-weights needs --skin skinned"),
    (["--x3d-version", "4.0"], ".wrl carries H-Anim 1.1"),
])
def test_option_conflicts_are_usage_errors(tmp_path, args, words):
    target = tmp_path / ("a.wrl" if "4.0" in args else "a.x3d")
    done = invoke(SAMPLES / "simple.obj", target, *args)
    assert done.returncode == 2 and words in done.stderr and not target.exists()
