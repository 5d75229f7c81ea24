"""Kinematics: frames, forward kinematics against X3D Transform semantics, the Jacobian, IK."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import require_shared
from converter.animate.playback import great_arc
from converter.kinematics import (Body, Target, angles_of, axis_angle, euler_zyx, least_turn, rot_x, rot_y, rot_z,
                                  rotation_of, rotation_vector, solve_ik)
from converter.pipeline import Options, build


@pytest.fixture(scope="module")
def humanoid():
    return build(require_shared("models", "makehuman", "makehuman.obj"), Options()).humanoid


@pytest.fixture(scope="module")
def body(humanoid):
    return Body.from_humanoid(humanoid)


def random_pose(body, seed, scale=0.6):
    return np.random.default_rng(seed).uniform(-scale, scale, (body.size, 3))


def test_euler_order_is_z_then_y_then_x():
    a, b, g = 0.3, -0.7, 1.1
    expected = rot_z(np.array(g)) @ rot_y(np.array(b)) @ rot_x(np.array(a))
    assert np.allclose(euler_zyx(np.array([a, b, g])), expected)
    assert np.allclose(rot_z(np.array(np.pi / 2)) @ [1, 0, 0], [0, 1, 0])
    for seed in range(20):
        angles = np.random.default_rng(seed).uniform([-3, -1.5, -3], [3, 1.5, 3])
        assert np.allclose(angles_of(euler_zyx(angles)), angles)


def test_axis_angle_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(50):
        rotation = euler_zyx(rng.uniform(-3, 3, 3))
        assert np.allclose(rotation_of(axis_angle(rotation)), rotation, atol=1e-9)
    half_turn = euler_zyx(np.array([np.pi, 0, 0]))
    assert np.allclose(rotation_of(axis_angle(half_turn)), half_turn)


@pytest.mark.parametrize("b", [(1, 0, 0), (-1, 0, 0), (0, 0, 1), (0.6, 0.8, 0), (1, 1e-10, 0)])
def test_the_least_turn_carries_one_direction_onto_the_other(b):
    a = np.array([1.0, 0, 0])
    b = np.asarray(b, float) / np.linalg.norm(b)
    turn = least_turn(a, b)
    assert np.allclose(turn @ a, b, atol=1e-12) and np.allclose(turn.T @ turn, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(turn), 1.0)
    # the least turn moves nothing square to both directions, so it turns by their angle alone
    angle = np.arccos(np.clip(np.trace(turn) / 2 - 0.5, -1, 1))
    assert np.isclose(angle, np.arccos(np.clip(a @ b, -1, 1)), atol=1e-6)


def test_frames_follow_the_paper(body):
    for i in range(body.size):
        frame = body.frame[i]
        assert np.allclose(frame.T @ frame, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(frame), 1)
        p = body.parent[i]
        if p >= 0:
            bone = body.centre[i] - body.centre[p]
            if np.linalg.norm(bone) > 1e-9:
                assert np.allclose(frame[:, 0], bone / np.linalg.norm(bone)), body.names[i]
    assert np.allclose(body.frame[0], np.eye(3))


def x3d_world_transforms(body, angles):
    """X3D semantics: nested joints, each T(c) Q T(-c), Q written as an SFRotation and read back."""
    rotations = body.joint_rotations(angles)
    world = np.empty((body.size, 4, 4))
    for i in range(body.size):
        q = rotation_of(axis_angle(rotations[i]))
        c = body.centre[i]
        t_c, t_minus_c, rot = np.eye(4), np.eye(4), np.eye(4)
        t_c[:3, 3], t_minus_c[:3, 3], rot[:3, :3] = c, -c, q
        local = t_c @ rot @ t_minus_c
        world[i] = (world[body.parent[i]] if body.parent[i] >= 0 else np.eye(4)) @ local
    return world


@pytest.mark.parametrize("seed", range(5))
def test_forward_kinematics_matches_x3d_transform_semantics(body, seed):
    angles = random_pose(body, seed)
    ours = body.segment_transforms(angles)
    theirs = x3d_world_transforms(body, angles)
    assert np.abs(ours - theirs).max() < 1e-9
    assert np.abs(body.transforms_from_rotations(body.joint_rotations(angles)) - theirs).max() < 1e-9
    moved = np.abs(ours - np.eye(4)).max()
    assert moved > 0.1, "the pose really moves the joints"


def test_world_poses_are_chain_products(body):
    angles = random_pose(body, 11)
    local, world = body.local_transforms(angles), body.world_poses(angles)
    chain = body.chain(None, "r_index3")
    product = np.eye(4)
    for i in chain:
        product = product @ local[i]
    assert np.allclose(product, world[chain[-1]])
    assert np.allclose(body.world_poses(body.zero()), body.rest_poses())


def finite_difference_jacobian(body, angles, chain, joint, point, h=1e-6):
    columns = []
    for i in chain:
        for k in range(3):
            plus, minus = angles.copy(), angles.copy()
            plus[i, k] += h
            minus[i, k] -= h
            linear = (body.point(plus, joint, point) - body.point(minus, joint, point)) / (2 * h)
            r_plus = body.segment_transforms(plus)[body.index[joint]][:3, :3]
            r_minus = body.segment_transforms(minus)[body.index[joint]][:3, :3]
            angular = rotation_vector(r_plus @ r_minus.T) / (2 * h)
            columns.append(np.r_[linear, angular])
    return np.array(columns).T


@pytest.mark.parametrize("start, end", [(None, "r_index3"), ("r_shoulder", "r_wrist"), (None, "l_midtarsal"),
                                        ("vl5", "skullbase")])
def test_jacobian_matches_finite_differences(body, start, end):
    angles = random_pose(body, 5)
    chain = body.chain(start, end)
    point = body.centre[body.index[end]] + np.array([0.01, -0.02, 0.03])
    analytic = body.jacobian(angles, chain, end, point)
    numeric = finite_difference_jacobian(body, angles, chain, end, point)
    assert analytic.shape == (6, 3 * len(chain))
    scale = np.abs(numeric).max()
    assert np.abs(analytic - numeric).max() <= 1e-6 * scale


def test_ik_respects_joint_limits(body):
    chain = body.chain("r_shoulder", "r_wrist")
    tip = body.centre[body.index["r_wrist"]]
    far = body.centre[body.index["r_shoulder"]] + np.array([0.0, 0.8, 0.0])
    limit = np.full(body.size, 0.3)
    angles = solve_ik(body, chain, [Target("r_wrist", tip, far)], max_angle=limit)
    assert np.allclose(axis_angle(euler_zyx(angles))[chain[:2], 3], 0.3, atol=1e-6)  # the wrist cannot help


def test_ik_reaches_a_target_within_limits(body):
    chain = body.chain("r_shoulder", "r_wrist")
    tip = body.centre[body.index["r_wrist"]]
    goal = body.centre[body.index["r_shoulder"]] + np.array([-0.15, 0.2, 0.25])
    limit = np.full(body.size, 1.6)
    angles = solve_ik(body, chain, [Target("r_wrist", tip, goal)], max_angle=limit)
    assert np.linalg.norm(body.point(angles, "r_wrist", tip) - goal) < 1e-4
    turned = axis_angle(euler_zyx(angles))[:, 3]
    assert turned.max() <= 1.6 + 1e-9 and turned[chain].max() > 0.3
    untouched = [i for i in range(body.size) if i not in chain]
    assert np.all(angles[untouched] == 0)


def _quaternion_slerp(a_row, b_row, s):
    """The rotation a browser's OrientationInterpolator plays: slerp of unit quaternions, shortest way."""
    def quaternion(row):
        return np.r_[np.cos(row[3] / 2), np.sin(row[3] / 2) * row[:3] / np.linalg.norm(row[:3])]
    a, b = quaternion(a_row), quaternion(b_row)
    b = -b if a @ b < 0 else b
    theta = np.arccos(np.clip(a @ b, -1, 1))
    w, x, y, z = (np.sin((1 - s) * theta) * a + np.sin(s * theta) * b) / np.sin(theta)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_the_great_arc_is_the_quaternion_slerp_a_browser_plays():
    rng = np.random.default_rng(11)
    for _ in range(50):
        a_row, b_row = (np.r_[rng.normal(size=3), rng.uniform(0, np.pi)] for _ in range(2))
        s = rng.uniform()
        turned = great_arc(rotation_of(a_row), rotation_of(b_row), s)
        assert np.abs(turned - _quaternion_slerp(a_row, b_row, s)).max() < 1e-9
