"""Aiming the salute: the brow point, the hand's tip and frame, the places the elbow can take, and
the arm pose, scored by how clear it keeps of the head and the body, that reaches the brow."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..geometry import unit, units
from ..kinematics import FORWARD, RIGHT, UP, Body, Target, rotation_of, rotations_of, solve_ik
from ..model import Humanoid
from .collision import Obstacles
from .parts import ARM_SAMPLE, HAND_SAMPLE, arm_chain, hand_points, sample

# How far off the head's surface the tip touches, as fractions of the height: the nearest that keeps
# the arm clear is taken.
BROW_OFFSETS = (0.004, 0.01, 0.018)
READY_OFFSET = 0.08  # how far, as a fraction of the height, the tip waits off the brow
COLLAR_LIFT = np.radians(10)  # how far the collar lifts the shoulder at the salute
TIP_SITES = ("r_index_distal_tip", "r_dactylion_pt", "r_middle_distal_tip")  # the tip, by preference
UPPER_ARM_JUDGED = 0.4  # only the upper arm's points beyond this fraction of its length can hit the body
ELBOW_PLACES = 32  # places tried on the circle the elbow can lie on
EXACT_CANDIDATES = 8  # salute candidates given the exact inside test
LATERAL = 0.25  # the elbow is out to the side when its direction from the shoulder has this much of RIGHT
ELBOW_LEAN = 0.45  # the elbow furthest out toward RIGHT + this much FORWARD is best
BACK_OF_HAND_LEAN = 0.3  # the back of the hand faces UP less this much FORWARD: up and a little back
CLEAR = 0.002  # an arm reaching less than this fraction of the height into the body counts as clear
DEPTH_STEP = 0.005  # depths at the touch are compared in steps of this fraction of the height
GOOD_STEPS = 1  # a touch at most this many steps deep is good enough to stop looking
STEP_SLACK = tol.parallel  # a depth this close below a step's end is in that step
SCORE_DECIMALS = 3  # depths while waiting are compared to this many decimals of the height
NEAR_ALONG = 0.9  # a unit axis with this much of FORWARD lies too near it to cross
NEAR_UP = 0.99  # a unit direction with this much of UP lies too near it to cross
# Wrist bends tried, in degrees: flexion about the hand's side axis, deviation about its back normal.
WRIST_FLEXION = (0, -12, 12, -25, 25, -40, 40)
WRIST_DEVIATION = (0, -15, 15)
# How far each arm joint may turn from rest, in radians.
ARM_LIMITS = {"r_sternoclavicular": 0.35, "r_shoulder": 2.9, "r_elbow": 2.6, "r_wrist": 0.7}


@dataclass(frozen=True)
class ArmIK:
    """The salute's IK settings: damping and orientation weight in the arm's lengths (shoulder to wrist)."""

    damping: float = 0.01  # of the arm's length
    orientation_weight: float = 0.2  # of the arm's length: how much the hand's turn counts
    tip_weight: float = 1.0  # how much the tip's place counts
    elbow_weight: float = 0.3  # how much the elbow's place counts at the salute
    wrist_weight: float = 0.0  # the wrist's place does not count, only the hand's turn
    salute_iterations: int = 100
    ready_iterations: int = 60


@dataclass(frozen=True)
class BrowTuning:
    """Where on the head the brow point lies, as fractions of the height or of the head's vertices."""

    level: float = 0.05  # the eyebrows lie this fraction of the height below the top of the head
    band: float = 0.012  # head vertices this fraction of the height about that level make its ring
    outer: float = 0.6  # the brow's outer end is this fraction of the ring's half width to the right
    fewest: int = 3  # fewest vertices a ring or its outer end is made of
    ring_share: int = 20  # without a band, the ring is the head's 1/ring_share vertices nearest the level
    outer_share: int = 6  # the outer end is the ring's 1/outer_share vertices nearest it


IK = ArmIK()
BROW = BrowTuning()


@dataclass
class SalutePlan:
    """What the salute aims at, in the humanoid's frame (metres); collar, upper_arm, forearm and
    hand are the segments' rotations at the salute, each from rest."""

    tip_joint: str
    tip_rest: np.ndarray
    brow: np.ndarray
    elbow_goal: np.ndarray
    collar: np.ndarray
    upper_arm: np.ndarray
    forearm: np.ndarray
    hand: np.ndarray


def plan_salute(humanoid: Humanoid, body: Body, obstacles: Obstacles | None = None) -> SalutePlan:
    """Aim the salute: the elbow as far out to the side, and the wrist as straight, as lets the
    tip reach the brow with the arm clear of the head and the body (bench/MOTION.md)."""
    arm = _ArmPoints(humanoid, body)
    obstacles = obstacles or Obstacles(humanoid, body)
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    best = None
    for offset in BROW_OFFSETS:
        brow = brow_point(humanoid, offset)
        away = READY_OFFSET * height * obstacles.head_normal(brow)
        candidates = []
        for _, bends in itertools.groupby(_wrist_bends(arm.rest), key=lambda b: b[0]):
            candidates += _salute_candidates(arm, list(bends), brow, obstacles, away, height)
            if any(_good(c[0]) for c in candidates):
                break  # a wrist this straight already does
        candidates.sort(key=lambda c: c[0])
        for quick, plan, points in candidates[:EXACT_CANDIDATES]:
            ready = _depth(obstacles, points + away, height, exact=True)
            touch = _depth(obstacles, points, height, exact=True)
            score = (round(ready, SCORE_DECIMALS), quick[1], _depth_steps(touch)) + quick[3:]
            if best is None or score < best[0]:
                best = (score, plan)
        if _good(best[0]):
            break  # touching this close keeps the arm clear
    return best[1]


def salute_pose(body: Body, plan: SalutePlan) -> np.ndarray:
    """Joint angles of the salute: the plan's segment rotations as joint rotations, refined by IK."""
    chain = arm_chain(body)
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    parent = np.eye(3)
    for name, segment in (("r_sternoclavicular", plan.collar), ("r_shoulder", plan.upper_arm),
                          ("r_elbow", plan.forearm), ("r_wrist", plan.hand)):
        if name in body.index:
            rotations[body.index[name]] = parent.T @ segment
            parent = segment
    angles = body.angles_from_rotations(rotations)
    shoulder, elbow, wrist = (body.centre[body.index[n]] for n in ("r_shoulder", "r_elbow", "r_wrist"))
    scale = np.linalg.norm(wrist - shoulder)
    targets = [
        Target(plan.tip_joint, plan.tip_rest, plan.brow, weight=IK.tip_weight),
        Target("r_shoulder", elbow, plan.elbow_goal, weight=IK.elbow_weight),
        Target("r_wrist", wrist, wrist, weight=IK.wrist_weight, orientation=plan.hand,
               orientation_weight=IK.orientation_weight * scale),
    ]
    return solve_ik(body, chain, targets, angles, arm_limits(body), damping=IK.damping * scale,
                    iterations=IK.salute_iterations)


def arm_limits(body: Body) -> np.ndarray:
    """How far each joint may turn from rest, in radians: ARM_LIMITS on the arm, a half turn elsewhere."""
    limits = np.full(body.size, np.pi)
    for name, bound in ARM_LIMITS.items():
        if name in body.index:
            limits[body.index[name]] = bound
    return limits


class _ArmPoints:
    """The right arm with its collar lifted: joint centres, the tip, the hand's frame, and
    sampled surface points."""

    def __init__(self, humanoid: Humanoid, body: Body):
        self.tip_joint, self.tip_rest = _hand_tip(humanoid, body)
        self.lift, pivot = _collar_lift(body)
        lifted = lambda p: pivot + (p - pivot) @ self.lift.T  # noqa: E731
        self.tip = lifted(self.tip_rest)
        hand = hand_points(humanoid, body)
        self.rest = self.lift @ _hand_frame(body, self.tip_rest, hand)
        self.shoulder, self.elbow, self.wrist = (lifted(body.centre[body.index[n]]) for n in ("r_shoulder", "r_elbow", "r_wrist"))
        upper = lifted(humanoid.joint("r_shoulder").segment.geometry.points)
        # the upper arm's root sits in the shoulder seam, against the torso: judge only its far part
        reach = np.linalg.norm(upper - self.shoulder, axis=1)
        self.upper = sample(upper[reach > UPPER_ARM_JUDGED * np.linalg.norm(self.elbow - self.shoulder)], ARM_SAMPLE)
        self.forearm = sample(lifted(humanoid.joint("r_elbow").segment.geometry.points), ARM_SAMPLE)
        self.hand = sample(lifted(hand), HAND_SAMPLE)

    def posed(self, elbow_goals: np.ndarray, upper_arms: np.ndarray, forearms: np.ndarray,
              hands: np.ndarray) -> np.ndarray:
        """The sampled points of k arm poses, (k, points, 3)."""
        wrist_goals = elbow_goals + forearms @ (self.wrist - self.elbow)
        moved = lambda points, pivot, rotations, goals: (  # noqa: E731
            np.einsum("mj,kij->kmi", points - pivot, rotations) + goals[:, None])
        return np.concatenate([
            moved(self.upper, self.shoulder, upper_arms, np.broadcast_to(self.shoulder, elbow_goals.shape)),
            moved(self.forearm, self.elbow, forearms, elbow_goals),
            moved(self.hand, self.wrist, hands, wrist_goals),
        ], axis=1)

    def plan(self, brow: np.ndarray, elbow_goal: np.ndarray, upper_arm: np.ndarray, forearm: np.ndarray,
             hand: np.ndarray) -> SalutePlan:
        """Rotations found for the lifted arm, made rotations from rest."""
        lift = self.lift
        return SalutePlan(self.tip_joint, self.tip_rest, brow, elbow_goal, lift, upper_arm @ lift, forearm @ lift,
                          hand @ lift)


def _salute_candidates(arm: _ArmPoints, bends: list, brow: np.ndarray, obstacles: Obstacles, away: np.ndarray,
                       height: float) -> list:
    """(quick score, plan, posed arm points) for the wrist bends and every elbow place."""
    found = []
    for straightness, bend in bends:
        bent_tip = arm.wrist + bend @ (arm.tip - arm.wrist)
        elbow_goals = _elbow_places(arm.shoulder, arm.elbow, bent_tip, brow)
        forearms = _forearm_goals(arm.elbow, elbow_goals, bent_tip, brow, bend @ arm.rest[:, 1])
        hands = forearms @ bend
        upper_arms = _upper_arms(arm.shoulder, arm.elbow, elbow_goals, forearms)
        points = arm.posed(elbow_goals, upper_arms, forearms, hands)
        ready = np.maximum(obstacles.quick_depths(points + away) / height, CLEAR)
        touch = np.maximum(obstacles.quick_depths(points) / height, CLEAR)
        directions = units(elbow_goals - arm.shoulder)
        for k in range(len(elbow_goals)):
            quick = _score(ready[k], touch[k], straightness, directions[k])
            found.append((quick, arm.plan(brow, elbow_goals[k], upper_arms[k], forearms[k], hands[k]), points[k]))
    return found


def _score(ready: float, depth: float, straightness: float, elbow_direction: np.ndarray) -> tuple:
    """Lower is better: clear while waiting off the brow; the elbow out to the side; shallow at the
    touch; the wrist straight; the elbow furthest out (bench/MOTION.md)."""
    lateral = float(elbow_direction @ RIGHT) >= LATERAL
    out = float(elbow_direction @ unit(RIGHT + ELBOW_LEAN * FORWARD))
    return (round(float(ready), SCORE_DECIMALS), not lateral, _depth_steps(depth), straightness, -out)


def _depth_steps(depth: float) -> int:
    return int(np.ceil(depth / DEPTH_STEP - STEP_SLACK))


def _good(score: tuple) -> bool:
    return score[0] <= CLEAR and not score[1] and score[2] <= GOOD_STEPS


def _depth(obstacles: Obstacles, points: np.ndarray, height: float, exact: bool = False) -> float:
    """Penetration as a fraction of the height, no less than CLEAR."""
    return max(obstacles.penetration(points, exact) / height, CLEAR)


def _wrist_bends(rest: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """Wrist bends to try, straightest first: (degrees bent, rotation about the wrist)."""
    bends = []
    for flexion in WRIST_FLEXION:
        for deviation in WRIST_DEVIATION:
            rotation = rotation_of(np.r_[rest[:, 2], np.radians(flexion)]) @ rotation_of(np.r_[rest[:, 1], np.radians(deviation)])
            bends.append((abs(flexion) + abs(deviation), rotation))
    return sorted(bends, key=lambda b: b[0])


def _collar_lift(body: Body) -> tuple[np.ndarray, np.ndarray]:
    """The collar's turn at the salute, lifting the shoulder a little, and the point it turns about."""
    if "r_sternoclavicular" not in body.index:
        return np.eye(3), np.zeros(3)
    return rotation_of(np.r_[-FORWARD, COLLAR_LIFT]), body.centre[body.index["r_sternoclavicular"]]


def _upper_arms(shoulder: np.ndarray, elbow: np.ndarray, elbow_goals: np.ndarray, forearms: np.ndarray) -> np.ndarray:
    return _turns(forearms @ unit(elbow - shoulder), units(elbow_goals - shoulder)) @ forearms


def _turns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least rotations that carry the unit rows of a onto those of b."""
    axes = np.cross(a, b)
    sine, cosine = np.linalg.norm(axes, axis=1), np.einsum("ij,ij->i", a, b)
    opposite = (sine < tol.zero) & (cosine < 0)
    if opposite.any():  # any axis square to a will do
        other = np.eye(3)[np.argmin(np.abs(a[opposite]), axis=1)]
        axes[opposite] = np.cross(a[opposite], other)
    return rotations_of(axes, np.arctan2(sine, cosine))


def _forearm_goals(elbow: np.ndarray, elbow_goals: np.ndarray, tip: np.ndarray, brow: np.ndarray,
                   back_of_hand: np.ndarray) -> np.ndarray:
    """The forearm's rotations: the elbow-to-tip line onto the elbow-to-brow lines, turned about
    them so the back of the hand faces up and a little back (palm down, a little out)."""
    rest_frame = _frames(unit(tip - elbow)[None], back_of_hand)[0]
    goal_frames = _frames(units(brow - elbow_goals), UP - BACK_OF_HAND_LEAN * FORWARD)
    return goal_frames @ rest_frame.T


def _frames(axes: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """Right-handed frames whose first axes are the unit rows of axes and whose second ones lean
    toward toward."""
    second = toward - (axes @ toward)[:, None] * axes
    square = np.linalg.norm(second, axis=1) < tol.parallel
    if square.any():  # toward lies along the axis: any side will do
        side = np.where((np.abs(axes[square] @ FORWARD) < NEAR_ALONG)[:, None], FORWARD, UP)
        second[square] = np.cross(axes[square], side)
    second = units(second)
    return np.stack([axes, second, np.cross(axes, second)], axis=2)


def _elbow_places(shoulder: np.ndarray, elbow: np.ndarray, tip: np.ndarray, brow: np.ndarray,
                  count: int = ELBOW_PLACES) -> np.ndarray:
    """Where the elbow can be: the circle where the upper arm's sphere about the shoulder meets
    the sphere about the brow with the elbow-to-tip distance as radius."""
    upper, lower = np.linalg.norm(elbow - shoulder), np.linalg.norm(tip - elbow)
    reach = brow - shoulder
    d = np.linalg.norm(reach)
    u = reach / d
    if d >= upper + lower:
        return (shoulder + upper * u)[None]
    along = np.clip((d * d + upper * upper - lower * lower) / (2 * d), -upper, upper)
    across = np.sqrt(max(upper * upper - along * along, 0.0))
    e1 = unit(np.cross(u, UP) if abs(u @ UP) < NEAR_UP else np.cross(u, FORWARD))
    e2 = np.cross(u, e1)
    turns = np.linspace(0, 2 * np.pi, count, endpoint=False)[:, None]
    return shoulder + along * u + across * (np.cos(turns) * e1 + np.sin(turns) * e2)


def brow_point(humanoid: Humanoid, offset: float = BROW_OFFSETS[0]) -> np.ndarray:
    """Just above the outer end of the right eyebrow, offset (a fraction of the height) off the head."""
    head = humanoid.joint("skullbase").segment.geometry.points
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    top = head[:, 1].max()
    level = top - BROW.level * height
    band = np.abs(head[:, 1] - level) < BROW.band * height
    if band.sum() < BROW.fewest:
        band = np.argsort(np.abs(head[:, 1] - level))[:max(BROW.fewest, len(head) // BROW.ring_share)]
    ring = head[band]
    middle = (ring[:, 0].max() + ring[:, 0].min()) / 2
    half_width = (ring[:, 0].max() - ring[:, 0].min()) / 2
    outer = middle + RIGHT[0] * BROW.outer * half_width
    near = ring[np.argsort(np.abs(ring[:, 0] - outer))[:max(BROW.fewest, len(ring) // BROW.outer_share)]]
    front = near[np.argmax(near @ FORWARD)]
    centre = np.r_[middle, level, ring[:, 2].mean()]
    outward = unit(front - centre)
    return front + offset * height * outward


def _hand_tip(humanoid: Humanoid, body: Body) -> tuple[str, np.ndarray]:
    """The joint and rest point of the tip: the first of TIP_SITES, or the hand's point furthest from the wrist."""
    for name in TIP_SITES:
        for joint in humanoid.joints:
            if joint.segment and any(s.name == name for s in joint.segment.sites):
                site = next(s for s in joint.segment.sites if s.name == name)
                return joint.name, site.position.copy()
    hand = humanoid.joint("r_wrist").segment.geometry.points
    wrist = body.centre[body.index["r_wrist"]]
    return "r_wrist", hand[np.argmax(np.linalg.norm(hand - wrist, axis=1))].copy()


def _hand_frame(body: Body, tip: np.ndarray, hand: np.ndarray) -> np.ndarray:
    """The right forearm and hand at rest: elbow-to-tip direction, back-of-hand normal (from the
    thumb, or across the hand's points), their cross product."""
    wrist = body.centre[body.index["r_wrist"]]
    fingers = unit(tip - body.centre[body.index["r_elbow"]])
    if "r_thumb1" in body.index:
        thumb = body.centre[body.index["r_thumb1"]] - wrist
        back = unit(np.cross(fingers, thumb - thumb @ fingers * fingers))
    else:
        centred = hand - hand.mean(axis=0)
        back = np.linalg.svd(centred, full_matrices=False)[2][2]
        back = unit(back - back @ fingers * fingers)
        if back @ (UP + RIGHT) < 0:
            back = -back
    return np.stack([fingers, back, np.cross(fingers, back)], axis=1)
