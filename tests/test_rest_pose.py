"""Facing, ground and rest poses: any posture in, a standard humanoid out."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from conftest import SAMPLES, korean_models, require_shared
from converter.extract_joints import extract_joints
from converter.formats import obj
from converter.kinematics import Body
from converter.map_parts import map_parts, part_map
from converter.pipeline import Options, build, convert
from converter.rest_pose import facing_cues, place, settled
from converter.units import to_metres
from converter.validate import parse_document
from support.variants import POSTURES, authored_pivots, posed_by, posed_figure, range_rows, ranged_posture


def figure_of(path):
    return to_metres(map_parts(obj.read(path), "1.0", part_map("1.0", None)))


def rest_skeleton(figure, rest_pose="hanim") -> dict[str, np.ndarray]:
    """Joint centres (by part) of the recovered rest pose, relative to the root joint."""
    placed, skeleton = place(figure, extract_joints(figure), rest_pose)
    root = skeleton.joints[next(iter(placed.parts))].centre
    return {part: joint.centre - root for part, joint in skeleton.joints.items()}


def worst_gap(a: dict, b: dict, height: float) -> float:
    return max(np.linalg.norm(a[k] - b[k]) for k in a) / height


def turned(figure, degrees: float):
    angle = np.radians(degrees)
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    mesh = figure.mesh
    return dataclasses.replace(figure, mesh=dataclasses.replace(mesh, vertices=mesh.vertices @ rotation.T))


# The rest skeleton does not depend on the posture

WELDED_FIGURES = [SAMPLES / "welded.obj", SAMPLES / "posed.obj"]


@pytest.mark.parametrize("posture", sorted(POSTURES))
@pytest.mark.parametrize("path", WELDED_FIGURES + ["makehuman"], ids=lambda p: getattr(p, "stem", p))
def test_the_rest_skeleton_of_a_posed_figure_is_the_unposed_one(path, posture):
    """Posed rigidly by the project's own poser, then re-posed into H-Anim's default position:
    every joint within 1 % of the height of where the unposed figure's rest pose has it."""
    if path == "makehuman":
        path = require_shared("models", "makehuman", "makehuman.obj")
    figure = figure_of(path)
    posed, _ = posed_figure(figure, extract_joints(figure), POSTURES[posture])
    assert worst_gap(rest_skeleton(posed), rest_skeleton(figure), figure.height) < 0.01


@pytest.mark.parametrize("posture", sorted(POSTURES))
@pytest.mark.parametrize("name", korean_models())
def test_unwelded_figures_come_back_to_the_same_rest(name, posture):
    """The joints of the coarse, unwelded figures move with the limbs (shoulders and hips in the
    limbs' own ends, knees and elbows from the bones' tips) or are found again in the un-posed
    geometry (the seams): posed and re-posed, every joint lands within 1 % of the height of
    where the unposed figure has it."""
    figure = figure_of(require_shared("models", name, f"{name}.obj"))
    posed, _ = posed_figure(figure, extract_joints(figure), POSTURES[posture])
    assert worst_gap(rest_skeleton(posed), rest_skeleton(figure), figure.height) < 0.01


@pytest.mark.parametrize("name", korean_models())
def test_a_folded_elbow_leaves_the_shoulder_where_the_straight_arm_has_it(name):
    """The upper arm's near end is away from where the forearm meets it, not from the forearm's
    middle, which a fully bent elbow folds back past the upper arm's own (Ru's and Mi's shoulders
    went 11.6 % of the height down to the elbow): the upper arm does not move, nor may its joint."""
    path = require_shared("models", name, f"{name}.obj")
    figure = map_parts(obj.read(path))  # in the units the authored joints are in
    truth = json.loads((path.parent / "truth.json").read_text())
    about = authored_pivots(figure, truth)
    rows = range_rows(figure)
    folded = [row.least if row.joint.endswith("_elbow") and row.axis == "x" else 0.0 for row in rows]
    posed, _ = posed_by(figure, about, ranged_posture(figure, about, folded))
    straight, bent = extract_joints(figure).joints, extract_joints(posed).joints
    for shoulder in ("lShldr", "rShldr"):
        gap = np.linalg.norm(bent[shoulder].centre - straight[shoulder].centre) / truth["height"]
        assert gap < 1e-4, f"{name} {shoulder}: {gap:.2%} of the height"


@pytest.mark.parametrize("name", ["KoreanCharacter01Jin", "KoreanCharacter04Young"])
def test_a_joint_found_by_another_rule_in_a_round_does_not_stop_the_settling(name):
    """Jin's and Young's ankles are found on their seams in the posture, and by the shin's section
    in every other round of the rest geometry: those rounds say nothing of where the seam puts
    them, so they are passed over, and the joints settle (they did not, and all stayed where the
    posture has them)."""
    figure = figure_of(require_shared("models", name, f"{name}.obj"))
    skeleton = extract_joints(figure)
    again = settled(figure, skeleton, "hanim")
    assert not [w for w in again.warnings if "did not settle" in w], again.warnings
    moved = [part for part, joint in skeleton.joints.items()
             if not np.array_equal(again.joints[part].centre, joint.centre)]
    assert {"lFoot", "rFoot"} <= set(moved), moved


def test_joints_on_welded_seams_are_not_found_again():
    """MakeHuman's joints are its welded seams, or (shoulders and hips cut beside the joint) in the
    limbs' own ends. A welded seam is the same in any posture, and so is the thigh's axis fit,
    so settling leaves them exactly where they are; a shoulder's socket is found again with the
    arm in its rest pose, which the socket's side, turning with the arm, depends on."""
    figure = figure_of(require_shared("models", "makehuman", "makehuman.obj"))
    posed, _ = posed_figure(figure, extract_joints(figure), POSTURES["arms_raised"])
    skeleton = extract_joints(posed)
    assert {joint.method for joint in skeleton.joints.values()} == {"welded", "welded with waist", "socket", "axis"}
    again = settled(posed, skeleton, "hanim")
    for name, joint in skeleton.joints.items():
        if joint.method.startswith("welded"):
            assert np.array_equal(again.joints[name].centre, joint.centre), name
    moved = [name for name, joint in skeleton.joints.items()
             if not np.array_equal(again.joints[name].centre, joint.centre)]
    assert {skeleton.joints[name].method for name in moved} <= {"socket"} and moved


@pytest.mark.parametrize("rest_pose, upper_arm", [("hanim", (0, -1, 0)), ("tpose", (1, 0, 0))])
def test_rest_poses_point_the_bones_as_defined(rest_pose, upper_arm):
    figure = figure_of(SAMPLES / "posed.obj")
    placed, skeleton = place(figure, extract_joints(figure), rest_pose)
    joint = {placed.parts[p].joint: j.centre for p, j in skeleton.joints.items()}
    direction = lambda a, b: (joint[b] - joint[a]) / np.linalg.norm(joint[b] - joint[a])  # noqa: E731
    assert direction("l_shoulder", "l_elbow") @ np.array(upper_arm) > np.cos(np.radians(2))
    assert direction("l_elbow", "l_wrist") @ np.array(upper_arm) > np.cos(np.radians(2))
    assert direction("r_shoulder", "r_elbow") @ (np.array(upper_arm) * [-1, 1, 1]) > np.cos(np.radians(2))
    for side in "lr":
        assert direction(f"{side}_hip", f"{side}_knee") @ [0, -1, 0] > np.cos(np.radians(2))
        assert direction(f"{side}_knee", f"{side}_ankle") @ [0, -1, 0] > np.cos(np.radians(2))


def test_the_posture_survives_as_initial_rotations():
    """The rest geometry turned by the joints' initial rotations, and moved by the root's initial
    translation, is the figure as modelled: exactly, but for the vertices of welded seams, which
    rest where the child segment takes them."""
    result = build(SAMPLES / "posed.obj", Options(rest_pose="hanim", animation="none"))
    modelled = build(SAMPLES / "posed.obj", Options(animation="none"))
    humanoid = result.humanoid
    body = Body.from_humanoid(humanoid)
    rotations = np.array([j.rotation if j.rotation is not None else np.eye(3) for j in humanoid.joints])
    assert sum(not np.allclose(r, np.eye(3)) for r in rotations) >= 6, "the posture is in the rotations"
    motions = body.transforms_from_rotations(rotations)
    motions[:, :3, 3] += humanoid.joints[0].translation
    figure = result.figure
    parts_per_vertex = np.zeros(len(figure.mesh.vertices), int)
    for part in figure.parts.values():
        parts_per_vertex[part.vertices] += 1
    matched = seam_misses = 0
    for joint, as_modelled in zip(humanoid.joints, modelled.humanoid.joints):
        if joint.segment is None or joint.segment.geometry is None:
            continue
        motion = motions[body.index[joint.name]]
        shown = joint.segment.geometry.points @ motion[:3, :3].T + motion[:3, 3]
        close = np.linalg.norm(shown - as_modelled.segment.geometry.points, axis=1) < 1e-6
        matched += close.sum()
        shared = parts_per_vertex[figure.parts[joint.segment.part].vertices] > 1
        seam_misses += (~close & ~shared).sum()
    assert seam_misses == 0 and matched > 0.9 * len(figure.mesh.vertices)
    rest_arm = humanoid.joint("l_elbow").centre - humanoid.joint("l_shoulder").centre
    modelled_arm = modelled.humanoid.joint("l_elbow").centre - modelled.humanoid.joint("l_shoulder").centre
    assert np.degrees(np.arccos(rest_arm @ modelled_arm / np.linalg.norm(rest_arm) / np.linalg.norm(modelled_arm))) > 20


def test_rotations_are_written_and_the_rest_pose_is_valid(tmp_path, schema_dir):
    target = tmp_path / "posed.x3d"
    result = convert(SAMPLES / "posed.obj", target, Options(rest_pose="tpose", schema=schema_dir))
    assert result.report.ok
    written = [j for j in parse_document(target).getroot().iter("HAnimJoint") if j.get("rotation")]
    assert len(written) >= 6
    angles = [float(j.get("rotation").split()[3]) for j in written]
    assert max(angles) > np.radians(30)


# Facing and ground

@pytest.mark.parametrize("degrees", [90, 180, -90, 37])
def test_a_turned_figure_is_turned_back_to_face_plus_z(degrees):
    figure = figure_of(SAMPLES / "welded.obj")
    facing = rest_skeleton(figure, "as-is")
    again = rest_skeleton(turned(figure, degrees), "as-is")
    assert worst_gap(again, facing, figure.height) < 0.002


def test_the_facing_cues_agree_on_every_shared_figure():
    for name in ("KoreanCharacter01Jin", "KoreanCharacter12Sun", "makehuman"):
        figure = figure_of(require_shared("models", name, f"{name}.obj"))
        cues = facing_cues(figure, extract_joints(figure))
        assert {"l foot", "r foot", "hips"} <= set(cues)
        for cue in cues.values():
            assert cue @ [0, 0, 1] > np.cos(np.radians(45)), (name, cues)


def test_the_eyes_tell_the_face():
    figure = figure_of(SAMPLES / "welded.obj")
    cues = facing_cues(figure, extract_joints(figure))
    assert cues["face"] @ [0, 0, 1] > np.cos(np.radians(10))


@pytest.mark.parametrize("rest_pose", ["as-is", "hanim"])
def test_the_origin_is_on_the_ground_between_the_feet(rest_pose):
    result = build(SAMPLES / "posed.obj", Options(rest_pose=rest_pose, animation="none"))
    vertices = result.figure.mesh.vertices
    assert abs(vertices[:, 1].min()) < 1e-9
    ankles = (result.humanoid.joint("l_ankle").centre + result.humanoid.joint("r_ankle").centre) / 2
    assert abs(ankles[0]) < 1e-9 and abs(ankles[2]) < 1e-9
