"""How the played-back salute passes the head and the body, measured with the product's own
plan and obstacles (clearance), and with a model of the test's own (independent_clearance)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from converter.animate import HOLD_UNTIL, SALUTE_AT, Obstacles, in_hanim_1_names, in_hanim_1_names_of, plan_salute
from converter.animate import rotations_at
from converter.animate.parts import descendants, segment_points
from converter.geometry import fan_corners
from converter.kinematics import Body
from converter.model import Humanoid, Motion

SAMPLES = 241  # fractions of the cycle sampled


@dataclass
class Clearance:
    """How the moving hand passes the head and the body, sampled over the cycle."""

    fractions: np.ndarray
    tip_to_brow: np.ndarray
    penetration: np.ndarray
    touch_gap: float


def clearance(humanoid: Humanoid, motion: Motion, samples: int = SAMPLES) -> Clearance:
    """Sample the played-back salute: tip-to-brow distance, and how deep the hand enters head or torso."""
    motion = in_hanim_1_names_of(humanoid, motion)
    humanoid = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(humanoid)
    obstacles = Obstacles(humanoid, body)
    plan = plan_salute(humanoid, body, obstacles)
    moving = segment_points(humanoid, body, descendants(body, "r_wrist"))
    fractions = np.linspace(0, 1, samples)
    distance, depth = np.zeros(samples), np.zeros(samples)
    for n, f in enumerate(fractions):
        motions = body.transforms_from_rotations(rotations_at(body, motion, f))
        tip = motions[body.index[plan.tip_joint]] @ np.r_[plan.tip_rest, 1]
        distance[n] = np.linalg.norm(tip[:3] - plan.brow)
        posed = np.concatenate([points @ motions[i][:3, :3].T + motions[i][:3, 3] for i, points in moving])
        depth[n] = obstacles.penetration(posed, exact=True)
    at_salute = body.transforms_from_rotations(rotations_at(body, motion, (SALUTE_AT + HOLD_UNTIL) / 2))
    tip = (at_salute[body.index[plan.tip_joint]] @ np.r_[plan.tip_rest, 1])[:3]
    head = obstacles.parts[0]
    return Clearance(fractions, distance, depth, float(head.tree.query(tip)[0]))


# An independent model: the full-resolution head and torso, the test's own triangles, winding
# number and point-to-triangle distance, and the hand's own tip.

HEAD_JOINT, HAND_JOINT = "skullbase", "r_wrist"
NOT_OBSTACLES = ("humanoid_root", "sacroiliac")  # the pelvis: the hand hangs beside it at rest
HAND_POINTS = 300  # the hand's points followed, at most
WINDING_BATCH = 32  # points whose winding numbers, or distances, are found at once
INSIDE = 0.5  # a surface winding around a point more than this many times holds it inside


@dataclass
class Played:
    """The salute as the test sees it: at each sampled fraction, the hand's tip and how deep the
    hand goes into the head or torso (metres); the head's rest vertices; the figure's height."""

    fractions: np.ndarray
    tips: np.ndarray
    depths: np.ndarray
    head: np.ndarray
    height: float


def independent_clearance(humanoid: Humanoid, motion: Motion, samples: int) -> Played:
    """Play the motion with rotations_at and the Body's transforms, and measure it with the test's
    own model of the head, the torso and the hand."""
    motion = in_hanim_1_names_of(humanoid, motion)
    humanoid = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(humanoid)
    head_joints = descendants(body, HEAD_JOINT)
    spine = [i for i in body.chain(None, HEAD_JOINT) if body.names[i] not in NOT_OBSTACLES]
    torso = [i for i in spine if i not in head_joints]
    parts = [_triangles(humanoid, body, i) for i in head_joints + torso]
    triangles = np.concatenate(parts)
    boxes = np.array([(t.reshape(-1, 3).min(axis=0), t.reshape(-1, 3).max(axis=0)) for t in parts if len(t)])
    hand = [(i, humanoid.joint(body.names[i]).segment.geometry.points) for i in descendants(body, HAND_JOINT)
            if _geometry(humanoid, body, i) is not None]
    tip_joint, tip_rest = _hand_tip(body, hand)
    every = max(1, sum(len(p) for _, p in hand) // HAND_POINTS)
    fractions = np.linspace(0, 1, samples)
    tips, depths = np.zeros((samples, 3)), np.zeros(samples)
    for n, f in enumerate(fractions):
        motions = body.transforms_from_rotations(rotations_at(body, motion, f))
        tips[n] = motions[tip_joint][:3, :3] @ tip_rest + motions[tip_joint][:3, 3]
        posed = np.concatenate([p[::every] @ motions[i][:3, :3].T + motions[i][:3, 3] for i, p in hand])
        boxed = np.all((posed[:, None] >= boxes[None, :, 0]) & (posed[:, None] <= boxes[None, :, 1]), axis=2)
        posed = posed[boxed.any(axis=1)]  # outside every part's box is outside the union
        inside = posed[winding_numbers(triangles, posed) > INSIDE]
        depths[n] = distances_to_triangles(triangles, inside).max() if len(inside) else 0.0
    head = np.concatenate([_geometry(humanoid, body, i).points for i in head_joints
                           if _geometry(humanoid, body, i) is not None])
    return Played(fractions, tips, depths, head, float(humanoid.bounds[1, 1] - humanoid.bounds[0, 1]))


def _geometry(humanoid: Humanoid, body: Body, i: int):
    segment = humanoid.joint(body.names[i]).segment
    return None if segment is None else segment.geometry


def _triangles(humanoid: Humanoid, body: Body, i: int) -> np.ndarray:
    """The corners (T x 3 x 3) of a segment's polygons, each cut into a fan about its first corner."""
    geometry = _geometry(humanoid, body, i)
    if geometry is None:
        return np.zeros((0, 3, 3))
    ends = np.flatnonzero(geometry.coord_index < 0)
    starts = np.r_[0, ends[:-1] + 1]
    return geometry.points[geometry.coord_index[fan_corners(starts, ends - starts)]]


def _hand_tip(body: Body, hand: list[tuple[int, np.ndarray]]) -> tuple[int, np.ndarray]:
    """The hand's rest point furthest from the wrist, and the joint it moves with."""
    wrist = body.centre[body.index[HAND_JOINT]]
    joint, points = max(hand, key=lambda item: np.linalg.norm(item[1] - wrist, axis=1).max())
    return joint, points[np.argmax(np.linalg.norm(points - wrist, axis=1))]


def winding_numbers(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The number of times the triangles (T x 3 x 3) wind around each point: their summed solid
    angles over 4 pi, each angle as 2 atan2(triple product, the corner terms)."""
    result = np.zeros(len(points))
    for start in range(0, len(points), WINDING_BATCH):
        p = points[start:start + WINDING_BATCH, None]
        a, b, c = triangles[None, :, 0] - p, triangles[None, :, 1] - p, triangles[None, :, 2] - p  # P x T x 3
        la, lb, lc = np.sqrt(np.einsum("ptj,ptj->pt", a, a)), np.sqrt(np.einsum("ptj,ptj->pt", b, b)), \
            np.sqrt(np.einsum("ptj,ptj->pt", c, c))
        triple = np.einsum("ptj,ptj->pt", a, np.cross(b, c))
        below = (la * lb * lc + np.einsum("ptj,ptj->pt", a, b) * lc + np.einsum("ptj,ptj->pt", b, c) * la
                 + np.einsum("ptj,ptj->pt", c, a) * lb)
        result[start:start + WINDING_BATCH] = np.abs(2 * np.arctan2(triple, below).sum(axis=1)) / (4 * np.pi)
    return result


def distances_to_triangles(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest of the triangles (T x 3 x 3): to the plane where its foot
    falls inside a triangle, else to the nearest edge."""
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    area = np.linalg.norm(normal, axis=1)
    a, b, c = (triangles[area > 0, k] for k in range(3))  # a triangle of no area has no plane; its edges are others'
    normal = normal[area > 0] / area[area > 0, None]
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), WINDING_BATCH):
        p = points[start:start + WINDING_BATCH, None]  # P x 1 x 3, against T triangles
        height = np.einsum("ptj,tj->pt", p - a, normal)
        foot = p - height[..., None] * normal
        over = np.ones(height.shape, bool)
        for u, v in ((a, b), (b, c), (c, a)):
            over &= np.einsum("ptj,tj->pt", np.cross(v - u, foot - u), normal) >= 0
        edges = []
        for u, v in ((a, b), (b, c), (c, a)):
            along = np.clip(np.einsum("ptj,tj->pt", p - u, v - u) / np.einsum("tj,tj->t", v - u, v - u), 0, 1)
            edges.append(np.linalg.norm(p - (u + along[..., None] * (v - u)), axis=2))
        best[start:start + WINDING_BATCH] = np.where(over, np.abs(height), np.min(edges, axis=0)).min(axis=1)
    return best
