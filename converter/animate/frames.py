"""The figure frame by frame, from each joint's world rotation and the root's translation: where its
joints and its surface are, and each joint's rotation field (X3D's, relative to its parent).

The surface is the rigid segments' points, or a skinned figure's skin points each moved by the
joint that weighs it most: what stands on the ground.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Body
from ..model import Humanoid
from .parts import sample

SURFACE_SAMPLE = 400  # surface points of a segment that the ground is judged by
FOOT_SAMPLE = 1500  # and of a foot's segments (the ankle and below), which stand on it


def joint_positions(body: Body, world: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Each joint's centre per frame (F, N, 3): the root moved by translation, each joint carried
    by its parent's rotation."""
    positions = np.empty(world.shape[:2] + (3,))
    for j in range(body.size):
        parent = body.parent[j]
        if parent < 0:
            positions[:, j] = body.centre[j] + translation
        else:
            positions[:, j] = positions[:, parent] + world[:, parent] @ (body.centre[j] - body.centre[parent])
    return positions


def local_rotations(body: Body, world: np.ndarray) -> np.ndarray:
    """Each joint's rotation field per frame: its world rotation seen from its parent's."""
    parents = np.where(body.parent >= 0, body.parent, 0)
    local = np.swapaxes(world[:, parents], -1, -2) @ world
    local[:, body.parent < 0] = world[:, body.parent < 0]
    return local


def surface(humanoid: Humanoid, body: Body, joints: set[int] | None = None,
            at_most: int = SURFACE_SAMPLE) -> list[tuple[int, np.ndarray]]:
    """(joint, rest points) of the segments that move with each joint (of the given ones), at most
    ``at_most`` points each."""
    chosen = range(body.size) if joints is None else sorted(joints)
    if humanoid.skin is not None:
        owner = _skin_owners(humanoid, body)
        points = humanoid.skin.geometry.points
        return [(j, sample(points[owner == j], at_most)) for j in chosen if (owner == j).any()]
    out = []
    for j in chosen:
        segment = humanoid.joints[j].segment
        if segment is not None and segment.geometry is not None and len(segment.geometry.points):
            out.append((j, sample(segment.geometry.points, at_most)))
    return out


def _skin_owners(humanoid: Humanoid, body: Body) -> np.ndarray:
    """For each skin point, the joint that weighs it most."""
    count = len(humanoid.skin.geometry.points)
    best, owner = np.zeros(count), np.full(count, -1)
    for name, (indices, weights) in humanoid.skin.weights.items():
        heavier = weights > best[indices]
        best[indices[heavier]], owner[indices[heavier]] = weights[heavier], body.index[name]
    return owner


def heights(points: list[tuple[int, np.ndarray]], body: Body, world: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """The lowest of the points per frame (F,): each point carried by its joint."""
    lowest = np.full(len(world), np.inf)
    for j, rest in points:
        offsets = rest - body.centre[j]
        y = positions[:, j, 1][:, None] + world[:, j, 1, :] @ offsets.T
        lowest = np.minimum(lowest, y.min(axis=1))
    return lowest
