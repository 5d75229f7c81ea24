"""The body's parts that the salute moves and avoids: the right arm's chain, a joint's
descendants, and the points of their segments."""

from __future__ import annotations

import numpy as np

from ..kinematics import Body, subtree
from ..model import Humanoid

ARM_SAMPLE, HAND_SAMPLE = 300, 600  # surface points of an arm segment, and of the whole hand, that are tested


def arm_chain(body: Body) -> list[int]:
    """The right arm's joints, from the collar (or the shoulder, without one) to the wrist."""
    start = "r_sternoclavicular" if "r_sternoclavicular" in body.index else "r_shoulder"
    return body.chain(start, "r_wrist")


def descendants(body: Body, name: str) -> list[int]:
    """The joint and every joint below it, parents first."""
    return subtree(body.parent, body.index[name])


def has_geometry(humanoid: Humanoid, body: Body, i: int) -> bool:
    segment = humanoid.joint(body.names[i]).segment
    return segment is not None and segment.geometry is not None


def segment_points(humanoid: Humanoid, body: Body, joints: list[int]) -> list[tuple[int, np.ndarray]]:
    """(joint, its segment's rest points) for those of the joints whose segment has geometry."""
    return [(i, humanoid.joint(body.names[i]).segment.geometry.points) for i in joints
            if has_geometry(humanoid, body, i)]


def hand_points(humanoid: Humanoid, body: Body) -> np.ndarray:
    """The rest points of the right hand: the wrist's segment and every one below it."""
    return np.concatenate([p for _, p in segment_points(humanoid, body, descendants(body, "r_wrist"))])


def sample(points: np.ndarray, at_most: int) -> np.ndarray:
    """Every n-th point with n = len(points) // at_most (all of them when fewer): at_most to twice as many."""
    return points[:: max(1, len(points) // at_most)]
