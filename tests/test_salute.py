"""The salute fitted to each figure, keyframes from files, and rigid posing."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import SAMPLES, require_shared, sample_names, shared_models
from converter.animate import READY_AT, TOUCH, plan_salute, rotations_at
from converter.errors import ConversionError
from converter.formats import obj
from converter.kinematics import Body, axis_angle
from converter.pipeline import Options, build, convert
from converter.pose import joint_rotations, pose_mesh
from converter.validate import parse_document
from support.clearance import clearance, independent_clearance

CASES = [("shared", n) for n in shared_models()] + [("sample", n) for n in sample_names()]
PLAYED = 41  # fractions of the cycle at which the independent model looks at the hand
HOLD = 0.5  # a fraction of the cycle in the middle of the hold at the brow


def source(kind, name):
    return require_shared("models", name, f"{name}.obj") if kind == "shared" else SAMPLES / f"{name}.obj"


@pytest.fixture(scope="module")
def built():
    cache = {}

    def get(kind, name):
        if (kind, name) not in cache:
            cache[kind, name] = build(source(kind, name), Options())
        return cache[kind, name]

    return get


@pytest.mark.parametrize("kind, name", CASES)
def test_salute_reaches_the_brow_with_the_hand_above_the_shoulder(built, kind, name):
    result = built(kind, name)
    humanoid, motion = result.humanoid, result.motion
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    body = Body.from_humanoid(humanoid)
    plan = plan_salute(humanoid, body)
    at_salute = body.transforms_from_rotations(rotations_at(body, motion, 0.5))
    tip = at_salute[body.index[plan.tip_joint]] @ np.r_[plan.tip_rest, 1]
    head = humanoid.joint("skullbase").segment.geometry.points
    assert np.linalg.norm(head - tip[:3], axis=1).min() <= 0.03 * height
    hand = humanoid.joint("r_wrist").segment.geometry.points
    wrist_motion = at_salute[body.index["r_wrist"]]
    hand_now = hand @ wrist_motion[:3, :3].T + wrist_motion[:3, 3]
    shoulder_now = (at_salute[body.index["r_shoulder"]] @ np.r_[body.centre[body.index["r_shoulder"]], 1])[:3]
    assert hand_now[:, 1].mean() > shoulder_now[1]
    elbow_now = (at_salute[body.index["r_shoulder"]] @ np.r_[body.centre[body.index["r_elbow"]], 1])[:3]
    assert elbow_now[0] < shoulder_now[0], "the elbow is out to the right side"


@pytest.mark.parametrize("kind, name", CASES)
def test_first_and_last_keys_are_the_rest_pose_and_every_joint_moves(built, kind, name):
    motion = built(kind, name).motion
    joints = [i.joint for i in motion.interpolators]
    expected = ["r_sternoclavicular"] if "r_sternoclavicular" in {j.name for j in built(kind, name).humanoid.joints} else []
    assert joints == expected + ["r_shoulder", "r_elbow", "r_wrist"]
    for interpolator in motion.interpolators:
        assert interpolator.key[0] == 0 and interpolator.key[-1] == 1 and np.all(np.diff(interpolator.key) >= 0)
        assert interpolator.key_value[0, 3] == 0 and interpolator.key_value[-1, 3] == 0
        assert interpolator.key_value[:, 3].max() > np.radians(3), f"{interpolator.joint} hardly moves"


@pytest.mark.parametrize("kind, name", CASES)
def test_the_hand_stays_clear_except_at_the_touch(built, kind, name):
    result = built(kind, name)
    height = result.humanoid.bounds[1, 1] - result.humanoid.bounds[0, 1]
    played = clearance(result.humanoid, result.motion)
    # the touch: from the hand waiting drawn off the brow, through the hold, and back
    away = (played.fractions < READY_AT) | (played.fractions > 1 - READY_AT)
    assert played.penetration[away].max() <= 1e-9 * height
    assert played.tip_to_brow[away].min() > TOUCH * height
    assert played.touch_gap <= 0.03 * height


@pytest.fixture(scope="module")
def played(built):
    cache = {}

    def get(kind, name):
        if (kind, name) not in cache:
            result = built(kind, name)
            cache[kind, name] = independent_clearance(result.humanoid, result.motion, PLAYED)
        return cache[kind, name]

    return get


@pytest.mark.parametrize("kind, name", CASES)
def test_the_tip_touches_the_right_brow_of_the_head_itself(played, kind, name):
    """Against the head segment's own vertices, not the plan's brow point."""
    seen = played(kind, name)
    tip = seen.tips[np.argmin(np.abs(seen.fractions - HOLD))]
    low, high = seen.head.min(axis=0), seen.head.max(axis=0)
    middle, half = (low + high) / 2, (high - low) / 2
    assert cKDTree(seen.head).query(tip)[0] <= 0.04 * seen.height, "on the head's surface"
    assert middle[1] < tip[1] < high[1], "above the eyes' level, half way up the head, and below its top"
    assert tip[2] > middle[2], "in front"
    assert middle[0] - tip[0] > 0.2 * half[0], "on the head's right side (-X)"


@pytest.mark.parametrize("kind, name", CASES)
def test_the_hand_stays_out_of_the_head_and_torso_as_the_test_measures_it(played, kind, name):
    """The full-resolution head and torso, with the test's own winding number and distances."""
    seen = played(kind, name)
    away = (seen.fractions < READY_AT) | (seen.fractions > 1 - READY_AT)
    assert seen.depths[away].max() <= 0.002 * seen.height
    assert seen.depths.max() <= 0.03 * seen.height, "at the touch the hand presses into the brow, no deeper"


def test_salute_survives_the_x3d_encoding(tmp_path, xsd33):
    out = tmp_path / "w.x3d"
    result = convert(SAMPLES / "welded.obj", out)
    root = parse_document(out).getroot()
    assert xsd33.validate(parse_document(out))
    assert root.find(".//TimeSensor").attrib == {"DEF": "saluteClock", "cycleInterval": "4", "loop": "true"}
    interpolators = root.findall(".//OrientationInterpolator")
    assert len(interpolators) == len(result.motion.interpolators) == 4
    routes = {(r.get("fromNode"), r.get("toNode"), r.get("toField")) for r in root.iter("ROUTE")}
    for node in interpolators:
        joint = node.get("DEF").removesuffix("_salute")
        assert ("saluteClock", node.get("DEF"), "set_fraction") in routes
        assert (node.get("DEF"), f"hanim_{joint}", "set_rotation") in routes
        values = np.fromstring(node.get("keyValue"), sep=" ").reshape(-1, 4)
        assert len(values) == len(np.fromstring(node.get("key"), sep=" "))


def test_animation_none_and_from_a_file(tmp_path):
    none = build(SAMPLES / "simple.obj", Options(animation="none"))
    assert none.motion is None and none.tree.getroot().find(".//TimeSensor") is None
    keys = tmp_path / "wave.json"
    keys.write_text(json.dumps({"name": "wave", "cycleInterval": 2, "joints": {
        "r_shoulder": [[0, {"euler": [0, 0, 0]}], [1, {"euler": [0, 0, -80]}], [2, [0, 0, 0]]],
        "r_elbow": [[0, {"axis_angle": [0, 0, 1, 0]}], [2, {"axis_angle": [1, 0, 0, 1.2]}]],
    }}))
    wave = build(SAMPLES / "simple.obj", Options(animation=str(keys)))
    shoulder, elbow = wave.motion.interpolators
    assert wave.motion.cycle_interval == 2 and shoulder.key.tolist() == [0, 0.5, 1]
    assert np.isclose(shoulder.key_value[1, 3], np.radians(80)) and np.allclose(elbow.key_value[1], [1, 0, 0, 1.2])


@pytest.mark.parametrize("content, words", [
    ({"joints": {"r_nose": [[0, [0, 0, 0]]]}}, "is no joint or part of this figure"),
    ({"joints": {"r_elbow": [[0, {"spin": 3}]]}}, "euler"),
    ({"joints": {"r_elbow": [[1, [0, 0, 0]], [0, [0, 0, 0]]]}}, "rise"),
    ({}, "joints"),
])
def test_bad_animation_files(tmp_path, content, words):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(content))
    with pytest.raises(ConversionError, match=words):
        build(SAMPLES / "simple.obj", Options(animation=str(path)))


@pytest.mark.parametrize("name", ["makehuman", "KoreanCharacter06Ga"])
def test_posed_mesh_follows_forward_kinematics(name):
    result = build(require_shared("models", name, f"{name}.obj"), Options(animation="none"))
    figure, skeleton, humanoid = result.figure, result.skeleton, result.humanoid
    body = Body.from_humanoid(humanoid)
    angles = {"r_shoulder": [10, 20, -70], "lForeArm": [0, 0, 45], "head": {"axis_angle": [0, 1, 0, 0.4]}, "lThigh": [0, 30, 0]}
    rotations = joint_rotations(figure, body, angles)
    posed = pose_mesh(figure, skeleton, rotations)
    motions = body.transforms_from_rotations(rotations)
    mesh = figure.mesh
    joint_of_face = np.empty(mesh.face_count, int)
    for part in figure.parts.values():
        joint_of_face[part.faces] = body.index[part.joint]
    depth = {i: len(body.chain(None, body.names[i])) for i in range(body.size)}
    owner = {}
    for corner, joint in zip(mesh.corner_vertex.tolist(), np.repeat(joint_of_face, mesh.face_sizes()).tolist()):
        if corner not in owner or depth[joint] > depth[owner[corner]]:
            owner[corner] = joint  # a shared seam vertex goes with the part deepest in the hierarchy
    vertices = np.array(sorted(owner))
    joints = np.array([owner[v] for v in vertices])
    expected = np.einsum("nij,nj->ni", motions[joints, :3, :3], mesh.vertices[vertices]) + motions[joints, :3, 3]
    assert np.abs(posed.vertices[vertices] - expected).max() < 1e-9
    moved = {body.names[j] for j in set(joints.tolist())
             if not np.allclose(motions[j], np.eye(4))}
    turned_parts = {"r_shoulder", "l_elbow", "skullbase", "l_hip"}
    below = {body.names[i] for i in range(body.size) if turned_parts & set(body.names[k] for k in body.chain(None, body.names[i]))}
    assert moved == below & {figure.parts[p].joint for p in figure.parts}
    turned = axis_angle(rotations[body.index["r_shoulder"]])[3]
    assert turned > np.radians(60)


def test_pose_command_round_trip(tmp_path):
    angles = tmp_path / "a.json"
    angles.write_text(json.dumps({"r_shoulder": [0, 0, -90]}))
    from converter.pose import pose_file

    pose_file(SAMPLES / "posed.obj", tmp_path / "out.obj", angles)
    before, after = obj.read(SAMPLES / "posed.obj"), obj.read(tmp_path / "out.obj")
    assert after.group_names == before.group_names and np.array_equal(after.corner_vertex, before.corner_vertex)
    changed = np.linalg.norm(after.vertices - before.vertices, axis=1) > 1e-6
    assert 0.02 < changed.mean() < 0.3, "the right arm moved, the rest did not"


@pytest.mark.parametrize("name", ["welded", "simple"])
def test_x3d_4_salutes_as_x3d_3_3_does(name):
    """HAnim 2.0 names change nothing of the salute: the same tip (the index fingertip, whose site
    2.0 calls r_carpal_distal_phalanx_2_tip), the same keys and rotations on the same joints."""
    from converter import tables

    three, four = (convert(SAMPLES / f"{name}.obj", None, Options(x3d_version=v)).motion for v in ("3.3", "4.0"))
    older = tables.hanim_1_equivalents()
    assert [older.get(i.joint, i.joint) for i in four.interpolators] == [i.joint for i in three.interpolators]
    for a, b in zip(three.interpolators, four.interpolators):
        assert np.array_equal(a.key, b.key)
        assert np.abs(a.key_value - b.key_value).max() < 1e-9
