"""Stage 6: motion as keyframed joint rotations: the fitted salute, or keys from a JSON file.

The salute is solved for each figure by inverse kinematics: the tip of the
right index finger (the hand's end point if there are no fingers) goes to
the right brow, just above the outer end of the eyebrow, with the upper arm
out to the side and the hand flat, back up.  The hand approaches along a
curve out to the side of the head, solved as a sequence of IK poses, so
that the great-arc interpolation between consecutive keys never passes
through the head or the body.  Keys: rest, approach, salute, hold, return,
rest.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from . import tables
from .errors import ConversionError
from .kinematics import Body, Target, axis_angle, euler_zyx, rotation_of, rotations_of, solve_ik
from .model import Humanoid, Interpolator, Motion

SALUTE_SECONDS = 4.0
APPROACH_STEPS = 12
SALUTE_AT, HOLD_UNTIL = 0.3, 0.7
# H-Anim's default position: facing +Z, +Y up, +X to the humanoid's left
FORWARD, UP, RIGHT = np.array([0.0, 0, 1]), np.array([0.0, 1, 0]), np.array([-1.0, 0, 0])
ANIMATIONS = ("salute", "none")


def animate(humanoid: Humanoid, animation: str | Path | None = "salute") -> Motion | None:
    """The motion named by ``animation``: 'salute', 'none', or a JSON keyframe file."""
    if animation in (None, "none"):
        return None
    if animation == "salute":
        return salute(humanoid)
    return motion_from_file(humanoid, Path(animation))


# The salute


@dataclass
class SalutePlan:
    """What the salute aims at, in the humanoid's frame (metres).

    collar, upper_arm, forearm and hand are the segments' rotations at the
    salute, each from rest; a joint turns by its parent's rotation^T its own.
    """

    tip_joint: str
    tip_rest: np.ndarray
    brow: np.ndarray
    elbow_goal: np.ndarray
    collar: np.ndarray
    upper_arm: np.ndarray
    forearm: np.ndarray
    hand: np.ndarray


SALUTE_JOINTS = ("r_shoulder", "r_elbow", "r_wrist", "skullbase")


def can_salute(humanoid: Humanoid) -> bool:
    names = {j.name for j in in_hanim_1_names(humanoid).joints}
    return all(n in names for n in SALUTE_JOINTS)


def in_hanim_1_names(humanoid: Humanoid) -> Humanoid:
    """The humanoid with HAnim 2.0 joint names turned into their H-Anim 1.0 equivalents
    (r_radiocarpal is r_wrist), which is what the salute's code speaks; 1.0 ones unchanged."""
    if humanoid.version == "1.0":
        return humanoid
    rename = lambda name: tables.hanim_1_equivalents().get(name, name)  # noqa: E731
    joints = [dataclasses.replace(j, name=rename(j.name), parent=j.parent and rename(j.parent),
                                  children=[rename(c) for c in j.children]) for j in humanoid.joints]
    return dataclasses.replace(humanoid, joints=joints)


def in_names_of(humanoid: Humanoid, motion: Motion) -> Motion:
    """A motion on H-Anim 1.0 names, with the joints named as in the humanoid's edition."""
    if humanoid.version == "1.0":
        return motion
    return _renamed(motion, {one: two for two, one in tables.hanim_1_equivalents().items()})


def in_hanim_1_names_of(humanoid: Humanoid, motion: Motion) -> Motion:
    """A motion on the humanoid's joint names, with the joints named as in H-Anim 1.0."""
    if humanoid.version == "1.0":
        return motion
    return _renamed(motion, tables.hanim_1_equivalents())


def _renamed(motion: Motion, names: dict[str, str]) -> Motion:
    return dataclasses.replace(motion, interpolators=[
        dataclasses.replace(i, joint=names.get(i.joint, i.joint)) for i in motion.interpolators])


def salute(humanoid: Humanoid) -> Motion:
    if not can_salute(humanoid):
        raise ConversionError(f"the salute needs the joints {', '.join(SALUTE_JOINTS)}; use --animation none")
    edition = humanoid
    humanoid = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(humanoid)
    obstacles = Obstacles(humanoid, body)
    plan = plan_salute(humanoid, body, obstacles)
    chain = arm_chain(body)
    final_angles = salute_pose(body, plan)
    waypoints = {
        "rest": np.tile(np.eye(3), (len(chain), 1, 1)),
        "out": _arm_out(body, chain),
        "near": body.joint_rotations(_ready_pose(body, plan, final_angles, obstacles, 2.5 * READY_OFFSET))[chain],
        "ready": body.joint_rotations(_ready_pose(body, plan, final_angles, obstacles, READY_OFFSET))[chain],
        "salute": body.joint_rotations(final_angles)[chain],
    }
    path = _clearest_path(humanoid, body, plan, obstacles, chain, waypoints)
    keys = np.array([k for k, _ in path])
    rotations = np.array([r for _, r in path])
    interpolators = [Interpolator(body.names[i], keys.copy(), axis_angle(rotations[:, n])) for n, i in enumerate(chain)]
    return in_names_of(edition, Motion("salute", SALUTE_SECONDS, True, interpolators))


# The salute's timeline, as fractions of the cycle: the arm swings out, comes up beside the head
# ("near", then "ready": the hand drawn straight off the brow), touches, holds, and goes back.
OUT_AT, NEAR_AT, READY_AT = 0.05, 0.22, 0.26
# How the arm comes up from out to ready: (when the upper arm has finished rising, when the elbow
# starts to fold), as fractions of that stretch.  The first that keeps the hand clear is taken.
SCHEDULES = ((0.75, 0.35), (1.0, 0.0), (0.6, 0.5), (1.0, 0.5), (0.5, 0.0), (0.85, 0.15))
OUT_ANGLE = np.radians(25)  # how far the arm swings out to the side first
COLLAR_LIFT = np.radians(10)  # how far the collar lifts the shoulder at the salute
READY_OFFSET = 0.08  # how far, as a fraction of the height, the tip waits off the brow


def _clearest_path(humanoid, body, plan, obstacles, chain, waypoints) -> list[tuple[float, np.ndarray]]:
    best = None
    for schedule in SCHEDULES:
        path = _salute_path(body, chain, waypoints, schedule)
        deepest = _deepest_pass(humanoid, body, plan, obstacles, path)
        if best is None or deepest < best[0] - 1e-5:
            best = (deepest, path)
        if deepest <= 0:
            break
    return best[1]


def _salute_path(body: Body, chain: list[int], waypoints: dict, schedule) -> list[tuple[float, np.ndarray]]:
    """(key, rotations of the chain) pairs: each stretch turns every joint along the great arc
    between waypoints, as a browser interpolates, so dense keys describe the motion exactly."""
    rest, out, near, ready, final = (waypoints[n] for n in ("rest", "out", "near", "ready", "salute"))
    lift_end, fold_start = schedule
    folding = np.array([body.names[i] in ("r_elbow", "r_wrist") for i in chain])

    def between(a, b, s):
        lift = _ease(min(1.0, s / lift_end))
        fold = _ease(max(0.0, (s - fold_start) / (1 - fold_start)))
        return np.array([_slerp_matrix(a[n], b[n], fold if folding[n] else lift) for n in range(len(chain))])

    def stretch(start, end, a, b, keys, turn=_slerp_all):
        return [(start + (end - start) * s, turn(a, b, s)) for s in np.linspace(0, 1, keys + 1)[:-1]]

    up = stretch(0, OUT_AT, rest, out, 2, between)
    up += stretch(OUT_AT, NEAR_AT, out, near, APPROACH_STEPS, between)
    up += stretch(NEAR_AT, READY_AT, near, ready, 3)
    up += stretch(READY_AT, SALUTE_AT, ready, final, 3) + [(SALUTE_AT, final)]
    down = [(1 - key, rotations) for key, rotations in reversed(up)]
    return up + down


def _slerp_all(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    return np.array([_slerp_matrix(x, y, s) for x, y in zip(a, b)])


def _deepest_pass(humanoid, body, plan, obstacles, path) -> float:
    """How deep the hand reaches into head or torso on the way up, away from the touch."""
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    segments = _segment_points(humanoid, body, _descendants(body, "r_wrist"))
    hand = [(i, _sample(p, HAND_SAMPLE // len(segments))) for i, p in segments]
    chain = arm_chain(body)
    tip = body.index[plan.tip_joint]
    deepest = 0.0
    for (k0, a), (k1, b) in zip(path[: len(path) // 2], path[1: len(path) // 2 + 1]):
        for s in (0.0, 0.5):
            rotations = np.tile(np.eye(3), (body.size, 1, 1))
            rotations[chain] = _slerp_all(a, b, s)
            motions = body.transforms_from_rotations(rotations)
            at = motions[tip][:3, :3] @ plan.tip_rest + motions[tip][:3, 3]
            if np.linalg.norm(at - plan.brow) < TOUCH * height:
                continue
            posed = np.concatenate([p @ motions[i][:3, :3].T + motions[i][:3, 3] for i, p in hand])
            deepest = max(deepest, obstacles.penetration(posed, exact=True))
    return deepest


def _arm_out(body: Body, chain: list[int]) -> np.ndarray:
    """The chain's rotations with the upper arm swung out to the side a little."""
    shoulder, wrist = body.centre[body.index["r_shoulder"]], body.centre[body.index["r_wrist"]]
    arm = _unit(wrist - shoulder)
    angle = min(OUT_ANGLE, np.arccos(np.clip(arm @ RIGHT, -1, 1)))
    rotations = np.tile(np.eye(3), (len(chain), 1, 1))
    axis = np.cross(arm, RIGHT)
    if np.linalg.norm(axis) > 1e-6:
        rotations[chain.index(body.index["r_shoulder"])] = rotation_of(np.r_[_unit(axis), angle])
    return rotations


def _ready_pose(body: Body, plan: SalutePlan, final: np.ndarray, obstacles: "Obstacles", offset: float) -> np.ndarray:
    """The salute with the hand drawn straight off the head, along the head's normal at the brow."""
    height = obstacles.reach / NEAR_SURFACE
    away = obstacles.head_normal(plan.brow)
    wrist = body.centre[body.index["r_wrist"]]
    scale = np.linalg.norm(wrist - body.centre[body.index["r_shoulder"]])
    targets = [
        Target(plan.tip_joint, plan.tip_rest, plan.brow + offset * height * away, weight=1.0),
        Target("r_wrist", wrist, wrist, weight=0.0, orientation=plan.hand, orientation_weight=0.2 * scale),
    ]
    return solve_ik(body, arm_chain(body), targets, final, _arm_limits(body), damping=0.01 * scale, iterations=60)


def _ease(s: float) -> float:
    return s * s * (3 - 2 * s)


def arm_chain(body: Body) -> list[int]:
    start = "r_sternoclavicular" if "r_sternoclavicular" in body.index else "r_shoulder"
    return body.chain(start, "r_wrist")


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
        Target(plan.tip_joint, plan.tip_rest, plan.brow, weight=1.0),
        Target("r_shoulder", elbow, plan.elbow_goal, weight=0.3),
        Target("r_wrist", wrist, wrist, weight=0.0, orientation=plan.hand, orientation_weight=0.2 * scale),
    ]
    return solve_ik(body, chain, targets, angles, _arm_limits(body), damping=0.01 * scale, iterations=100)


def _collar_lift(body: Body) -> tuple[np.ndarray, np.ndarray]:
    """The collar's turn at the salute, lifting the shoulder a little, and the point it turns about."""
    if "r_sternoclavicular" not in body.index:
        return np.eye(3), np.zeros(3)
    return rotation_of(np.r_[-FORWARD, COLLAR_LIFT]), body.centre[body.index["r_sternoclavicular"]]


def _upper_arms(shoulder: np.ndarray, elbow: np.ndarray, elbow_goals: np.ndarray, forearms: np.ndarray) -> np.ndarray:
    return _turns(forearms @ _unit(elbow - shoulder), _units(elbow_goals - shoulder)) @ forearms


def _turns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least rotations that carry the unit rows of a onto those of b."""
    axes = np.cross(a, b)
    sine, cosine = np.linalg.norm(axes, axis=1), np.einsum("ij,ij->i", a, b)
    opposite = (sine < 1e-12) & (cosine < 0)
    if opposite.any():  # any axis square to a will do
        other = np.eye(3)[np.argmin(np.abs(a[opposite]), axis=1)]
        axes[opposite] = np.cross(a[opposite], other)
    return rotations_of(axes, np.arctan2(sine, cosine))


# How far off the head's surface the tip touches, as fractions of the height: the nearest that keeps
# the arm clear is taken.
BROW_OFFSETS = (0.004, 0.01, 0.018)
TOUCH = 0.03  # the hand is at the touch when its tip is this fraction of the height from the brow
NEAR_SURFACE = 0.02  # a point is judged inside or out only this fraction of the height from a surface
ARM_SAMPLE, HAND_SAMPLE = 300, 600  # surface points of an arm segment, and of the whole hand, that are tested
SOLID_TRIANGLES = 10_000  # obstacles finer than this are clustered down first
EXACT_CANDIDATES = 8  # salute candidates given the exact inside test
EXACT_TESTS = 32  # suspects given the exact inside test; beyond them the quick test's answer stands
LATERAL = 0.25  # the elbow is out to the side when its direction from the shoulder has this much of RIGHT
CLEAR = 0.002  # an arm reaching less than this fraction of the height into the body counts as clear
# Wrist bends tried, in degrees: flexion about the hand's side axis, deviation about its back normal.
WRIST_FLEXION = (0, -12, 12, -25, 25, -40, 40)
WRIST_DEVIATION = (0, -15, 15)


def plan_salute(humanoid: Humanoid, body: Body, obstacles: "Obstacles | None" = None) -> SalutePlan:
    """Aim the salute: the elbow as far out to the side, and the wrist as straight, as lets the
    tip reach the brow with the arm clear of the head and the body.

    For each wrist bend the elbow can lie on a circle: where the upper arm's
    sphere about the shoulder meets the sphere about the brow whose radius is
    the elbow-to-tip distance.  Each place is scored by how deep the arm reaches
    into the head or torso at the salute and while it waits drawn straight off
    the head; clear enough, straighter and further out wins.  The quick
    inside test ranks all places, the exact one settles the best few.
    """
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
            score = (round(ready, 3), quick[1], _depth_steps(touch)) + quick[3:]
            if best is None or score < best[0]:
                best = (score, plan)
        if _good(best[0]):
            break  # touching this close keeps the arm clear
    return best[1]


class _ArmPoints:
    """The right arm with its collar lifted: joint centres, the tip, the hand's frame, and
    sampled surface points."""

    def __init__(self, humanoid: Humanoid, body: Body):
        self.tip_joint, self.tip_rest = _hand_tip(humanoid, body)
        self.lift, pivot = _collar_lift(body)
        lifted = lambda p: pivot + (p - pivot) @ self.lift.T  # noqa: E731
        self.tip = lifted(self.tip_rest)
        self.rest = self.lift @ _hand_frame(humanoid, body, self.tip_rest)
        self.shoulder, self.elbow, self.wrist = (lifted(body.centre[body.index[n]]) for n in ("r_shoulder", "r_elbow", "r_wrist"))
        upper = lifted(humanoid.joint("r_shoulder").segment.geometry.points)
        # the upper arm's root sits in the shoulder seam, against the torso: judge only its far part
        reach = np.linalg.norm(upper - self.shoulder, axis=1)
        self.upper = _sample(upper[reach > 0.4 * np.linalg.norm(self.elbow - self.shoulder)], ARM_SAMPLE)
        self.forearm = _sample(lifted(humanoid.joint("r_elbow").segment.geometry.points), ARM_SAMPLE)
        hand = np.concatenate([p for _, p in _segment_points(humanoid, body, _descendants(body, "r_wrist"))])
        self.hand = _sample(lifted(hand), HAND_SAMPLE)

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


def _salute_candidates(arm: _ArmPoints, bends: list, brow: np.ndarray, obstacles: "Obstacles", away: np.ndarray,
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
        directions = _units(elbow_goals - arm.shoulder)
        for k in range(len(elbow_goals)):
            quick = _score(ready[k], touch[k], straightness, directions[k])
            found.append((quick, arm.plan(brow, elbow_goals[k], upper_arms[k], forearms[k], hands[k]), points[k]))
    return found


def _score(ready: float, depth: float, straightness: float, elbow_direction: np.ndarray) -> tuple:
    """Lower is better: the hand clear while it waits off the brow; the elbow out to the side;
    shallow at the touch (in steps of half a percent of the height); the wrist straight; the
    elbow furthest out, level and a little forward."""
    lateral = float(elbow_direction @ RIGHT) >= LATERAL
    out = float(elbow_direction @ _unit(RIGHT + 0.45 * FORWARD))
    return (round(float(ready), 3), not lateral, _depth_steps(depth), straightness, -out)


def _depth_steps(depth: float) -> int:
    return int(np.ceil(depth / 0.005 - 1e-9))


def _good(score: tuple) -> bool:
    return score[0] <= CLEAR and not score[1] and score[2] <= 1


def _depth(obstacles: "Obstacles", points: np.ndarray, height: float, exact: bool = False) -> float:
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


def _forearm_goals(elbow: np.ndarray, elbow_goals: np.ndarray, tip: np.ndarray, brow: np.ndarray,
                   back_of_hand: np.ndarray) -> np.ndarray:
    """The forearm's rotations: the elbow-to-tip line onto the elbow-to-brow lines, turned about
    them so the back of the hand faces up and a little back (palm down, a little out)."""
    rest_frame = _frames(_unit(tip - elbow)[None], back_of_hand)[0]
    goal_frames = _frames(_units(brow - elbow_goals), UP - 0.3 * FORWARD)
    return goal_frames @ rest_frame.T


def _frames(axes: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """Right-handed frames whose first axes are the unit rows of axes and whose second ones lean
    toward toward."""
    second = toward - (axes @ toward)[:, None] * axes
    square = np.linalg.norm(second, axis=1) < 1e-9
    if square.any():  # toward lies along the axis: any side will do
        side = np.where((np.abs(axes[square] @ FORWARD) < 0.9)[:, None], FORWARD, UP)
        second[square] = np.cross(axes[square], side)
    second = _units(second)
    return np.stack([axes, second, np.cross(axes, second)], axis=2)


def _sample(points: np.ndarray, at_most: int) -> np.ndarray:
    return points[:: max(1, len(points) // at_most)]


def _elbow_places(shoulder: np.ndarray, elbow: np.ndarray, tip: np.ndarray, brow: np.ndarray,
                  count: int = 32) -> np.ndarray:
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
    e1 = _unit(np.cross(u, UP) if abs(u @ UP) < 0.99 else np.cross(u, FORWARD))
    e2 = np.cross(u, e1)
    turns = np.linspace(0, 2 * np.pi, count, endpoint=False)[:, None]
    return shoulder + along * u + across * (np.cos(turns) * e1 + np.sin(turns) * e2)


def brow_point(humanoid: Humanoid, offset: float = BROW_OFFSETS[0]) -> np.ndarray:
    """Just above the outer end of the right eyebrow, offset (a fraction of the height) off the head."""
    head = humanoid.joint("skullbase").segment.geometry.points
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    top = head[:, 1].max()
    level = top - 0.05 * height  # eyebrows lie about 5 % of the height below the top of the head
    band = np.abs(head[:, 1] - level) < 0.012 * height
    if band.sum() < 3:
        band = np.argsort(np.abs(head[:, 1] - level))[:max(3, len(head) // 20)]
    ring = head[band]
    middle = (ring[:, 0].max() + ring[:, 0].min()) / 2
    half_width = (ring[:, 0].max() - ring[:, 0].min()) / 2
    outer = middle + RIGHT[0] * 0.6 * half_width
    near = ring[np.argsort(np.abs(ring[:, 0] - outer))[:max(3, len(ring) // 6)]]
    front = near[np.argmax(near @ FORWARD)]
    centre = np.r_[middle, level, ring[:, 2].mean()]
    outward = _unit(front - centre)
    return front + offset * height * outward


def _hand_tip(humanoid: Humanoid, body: Body) -> tuple[str, np.ndarray]:
    for name in ("r_index_distal_tip", "r_dactylion_pt", "r_middle_distal_tip"):
        for joint in humanoid.joints:
            if joint.segment and any(s.name == name for s in joint.segment.sites):
                site = next(s for s in joint.segment.sites if s.name == name)
                return joint.name, site.position.copy()
    hand = humanoid.joint("r_wrist").segment.geometry.points
    wrist = body.centre[body.index["r_wrist"]]
    return "r_wrist", hand[np.argmax(np.linalg.norm(hand - wrist, axis=1))].copy()


def _hand_frame(humanoid: Humanoid, body: Body, tip: np.ndarray) -> np.ndarray:
    """The right forearm and hand at rest: elbow-to-tip direction, back-of-hand normal, their cross product."""
    wrist = body.centre[body.index["r_wrist"]]
    fingers = _unit(tip - body.centre[body.index["r_elbow"]])
    if "r_thumb1" in body.index:
        thumb = body.centre[body.index["r_thumb1"]] - wrist
        back = _unit(np.cross(fingers, thumb - thumb @ fingers * fingers))
    else:
        points = _hand_points(humanoid)
        centred = points - points.mean(axis=0)
        back = np.linalg.svd(centred, full_matrices=False)[2][2]
        back = _unit(back - back @ fingers * fingers)
        if back @ (UP + RIGHT) < 0:
            back = -back
    return np.stack([fingers, back, np.cross(fingers, back)], axis=1)


def _hand_points(humanoid: Humanoid) -> np.ndarray:
    joints = {j.name: j for j in humanoid.joints}
    stack, points = ["r_wrist"], []
    while stack:
        joint = joints[stack.pop()]
        if joint.segment is not None and joint.segment.geometry is not None:
            points.append(joint.segment.geometry.points)
        stack.extend(joint.children)
    return np.concatenate(points)


def _arm_limits(body: Body) -> np.ndarray:
    """How far each arm joint may turn from rest, in radians."""
    limits = np.full(body.size, np.pi)
    for name, bound in (("r_sternoclavicular", 0.35), ("r_shoulder", 2.9), ("r_elbow", 2.6), ("r_wrist", 0.7)):
        if name in body.index:
            limits[body.index[name]] = bound
    return limits


def _slerp_matrix(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    row = axis_angle(b @ a.T)
    return rotation_of(np.r_[row[:3], row[3] * s]) @ a


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _units(rows: np.ndarray) -> np.ndarray:
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


# Keyframes from a file


def motion_from_file(humanoid: Humanoid, path: Path) -> Motion:
    """Keys from JSON: {"joints": {JOINT: [[seconds, {"euler": [a, b, g]} | {"axis_angle": [x, y, z, rad]}], ...]}}.

    Euler angles are degrees about the joint's local x, y, z (R = Rz Ry Rx), relative to the rest pose;
    an axis-angle is an X3D SFRotation in the humanoid's frame.
    """
    data = load_json_object(path, "animation")
    body = Body.from_humanoid(humanoid)
    tracks = data.get("joints")
    if not isinstance(tracks, dict) or not tracks:
        raise ConversionError("an animation file needs a 'joints' table of keyframe lists", str(path))
    cycle = float(data.get("cycleInterval") or max(float(k[0]) for keys in tracks.values() for k in keys) or 1.0)
    interpolators = []
    for joint, keys in tracks.items():
        if joint not in body.index:
            raise ConversionError(f"joint {joint!r} is not in this humanoid", str(path))
        times = np.array([float(k[0]) for k in keys])
        if (np.diff(times) < 0).any() or times.min() < 0 or times.max() > cycle:
            raise ConversionError(f"joint {joint}: key times must rise from 0 to the cycle of {cycle:g} s", str(path))
        values = axis_angle(np.array([rotation_from_spec(body, joint, k[1], str(path)) for k in keys]))
        interpolators.append(Interpolator(joint, times / cycle, values))
    return Motion(str(data.get("name", "motion")), cycle, bool(data.get("loop", True)), interpolators)


def load_json_object(path: str | Path, what: str) -> dict:
    """A JSON file that holds one object, or a one-line error naming the file."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as e:
        raise ConversionError(f"cannot read the {what}: {e.strerror}", str(path)) from None
    except (ValueError, UnicodeDecodeError) as e:
        raise ConversionError(f"not valid JSON: {e}", str(path), getattr(e, "lineno", None)) from None
    if not isinstance(data, dict):
        raise ConversionError(f"the {what} file holds one JSON object", str(path))
    return data


def rotation_from_spec(body: Body, joint: str, value, source: str = "") -> np.ndarray:
    """A joint's X3D rotation from [a, b, g] or {"euler": [a, b, g]} degrees about the joint's own
    axes (R = Rot(z, g) Rot(y, b) Rot(x, a)), or {"axis_angle": [x, y, z, radians]} in the
    humanoid's frame."""
    if isinstance(value, dict) and "axis_angle" in value and len(value["axis_angle"]) == 4:
        return rotation_of(np.asarray(value["axis_angle"], float))
    euler = value.get("euler") if isinstance(value, dict) else value
    try:
        angles = np.radians(np.asarray(euler, float).reshape(3))
    except (TypeError, ValueError):
        raise ConversionError(
            f"joint {joint}: a rotation is [a, b, g] or {{\"euler\": [a, b, g]}} degrees, or {{\"axis_angle\": [x, y, z, angle]}}",
            source) from None
    frame = body.frame[body.index[joint]]
    return frame @ euler_zyx(angles) @ frame.T


# Playing a motion back as an X3D browser would


def angles_at(humanoid: Humanoid, motion: Motion, fraction: float) -> dict[str, np.ndarray]:
    """Each animated joint's (alpha, beta, gamma) in degrees relative to rest, at a fraction of the cycle."""
    body = Body.from_humanoid(humanoid)
    angles = body.angles_from_rotations(rotations_at(body, motion, fraction))
    return {i.joint: np.degrees(angles[body.index[i.joint]]) for i in motion.interpolators}


def rotations_at(body: Body, motion: Motion, fraction: float) -> np.ndarray:
    """Every joint's rotation at a fraction of the cycle: great-arc interpolation between keys."""
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    for interpolator in motion.interpolators:
        rotations[body.index[interpolator.joint]] = _interpolate(interpolator, fraction)
    return rotations


def _interpolate(interpolator: Interpolator, fraction: float) -> np.ndarray:
    key, values = interpolator.key, interpolator.key_value
    k = int(np.clip(np.searchsorted(key, fraction, side="right") - 1, 0, len(key) - 2))
    span = key[k + 1] - key[k]
    s = 0.0 if span <= 0 else float(np.clip((fraction - key[k]) / span, 0, 1))
    a, b = _quaternion(values[k]), _quaternion(values[k + 1])
    if a @ b < 0:
        b = -b
    theta = np.arccos(np.clip(a @ b, -1, 1))
    q = a if theta < 1e-9 else (np.sin((1 - s) * theta) * a + np.sin(s * theta) * b) / np.sin(theta)
    return _matrix(q)


def _quaternion(row: np.ndarray) -> np.ndarray:
    axis = np.asarray(row[:3], float)
    axis = axis / (np.linalg.norm(axis) or 1.0)
    return np.r_[np.cos(row[3] / 2), np.sin(row[3] / 2) * axis]


def _matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@dataclass
class Clearance:
    """How the moving hand passes the head and the body, sampled over the cycle."""

    fractions: np.ndarray
    tip_to_brow: np.ndarray
    penetration: np.ndarray
    touch_gap: float

    def worst_penetration_away_from_touch(self, touch_distance: float) -> float:
        away = self.tip_to_brow > touch_distance
        return float(self.penetration[away].max()) if away.any() else 0.0


def clearance(humanoid: Humanoid, motion: Motion, samples: int = 241) -> Clearance:
    """Sample the played-back salute: tip-to-brow distance, and how deep the hand enters head or torso."""
    motion = in_hanim_1_names_of(humanoid, motion)
    humanoid = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(humanoid)
    obstacles = Obstacles(humanoid, body)
    plan = plan_salute(humanoid, body, obstacles)
    moving = _segment_points(humanoid, body, _descendants(body, "r_wrist"))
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
    return Clearance(fractions, distance, depth, obstacles.distance_to_head(tip))


class Obstacles:
    """The head and the torso segments above the pelvis that the right arm does not move."""

    def __init__(self, humanoid: Humanoid, body: Body):
        arm = set(_descendants(body, body.names[arm_chain(body)[0]]))
        head = _descendants(body, "skullbase")
        spine = [i for i in body.chain(None, "skullbase") if body.names[i] not in ("humanoid_root", "sacroiliac")]
        torso = [i for i in spine if i not in head and i not in arm]
        geometries = [[humanoid.joint(body.names[i]).segment.geometry for i in head if _has_geometry(humanoid, body, i)]]
        geometries += [[humanoid.joint(body.names[i]).segment.geometry] for i in torso if _has_geometry(humanoid, body, i)]
        self.parts = [_Solid(group) for group in geometries]
        self.reach = NEAR_SURFACE * (humanoid.bounds[1, 1] - humanoid.bounds[0, 1])

    def distance_to_head(self, point: np.ndarray) -> float:
        return float(self.parts[0].tree.query(point)[0])

    def head_normal(self, point: np.ndarray) -> np.ndarray:
        return self.parts[0].normals[self.parts[0].tree.query(point)[1]]

    def penetration(self, points: np.ndarray, exact: bool = False) -> float:
        """How far the points reach inside any part.

        A point is inside when it lies behind its nearest vertex's normal and the
        part's surface winds around it (generalised winding number over 1/2), which
        also holds for parts that are not quite closed.  Only points near a surface
        are judged: a continuously moving hand cannot get deep inside without first
        crossing the surface close by.  Without ``exact`` the winding test is
        skipped: faster, and never less strict.
        """
        return max((part.depth(points, self.reach, exact) for part in self.parts), default=0.0)

    def quick_depths(self, poses: np.ndarray) -> np.ndarray:
        """penetration without ``exact`` for each of k poses of points, (k, points, 3)."""
        depths = [part.quick_depths(poses, self.reach) for part in self.parts]
        return np.max(depths, axis=0) if depths else np.zeros(len(poses))


class _Solid:
    def __init__(self, geometries: list):
        offsets = np.cumsum([0] + [len(g.points) for g in geometries[:-1]])
        points = np.concatenate([g.points for g in geometries])
        faces = np.concatenate([triangles(g.coord_index) + o for g, o in zip(geometries, offsets)])
        self.points, self.triangles = clustered(points, faces, SOLID_TRIANGLES)
        self.normals = vertex_normals(self.points, self.triangles)
        self.triangle_points = self.points[self.triangles]
        self.tree = cKDTree(self.points)

    def quick_depths(self, poses: np.ndarray, reach: float) -> np.ndarray:
        points = poses.reshape(-1, 3)
        distance, nearest = self.tree.query(points, distance_upper_bound=reach, workers=-1)
        close = np.flatnonzero(np.isfinite(distance))
        behind = np.zeros(len(points))
        behind[close] = -np.einsum("ij,ij->i", points[close] - self.points[nearest[close]], self.normals[nearest[close]])
        return np.maximum(behind, 0.0).reshape(poses.shape[:2]).max(axis=1)

    def depth(self, points: np.ndarray, reach: float, exact: bool) -> float:
        distance, nearest = self.tree.query(points, distance_upper_bound=reach)
        close = np.flatnonzero(np.isfinite(distance))
        behind = -np.einsum("ij,ij->i", points[close] - self.points[nearest[close]], self.normals[nearest[close]])
        order = np.argsort(-behind)
        order = order[behind[order] > 0]
        if not exact or not len(order):
            return float(behind[order[0]]) if len(order) else 0.0
        # the deepest suspects first: the first one really inside gives the depth
        for start in range(0, min(len(order), EXACT_TESTS), 8):
            batch = order[start:start + 8]
            inside = winding_number(self.triangle_points, points[close[batch]]) > 0.5
            if inside.any():
                return float(behind[batch[np.argmax(inside)]])
        return float(behind[order[EXACT_TESTS]]) if len(order) > EXACT_TESTS else 0.0


def triangles(coord_index: np.ndarray) -> np.ndarray:
    """The faces of a -1 terminated index list, fanned into triangles."""
    ends = np.flatnonzero(coord_index < 0)
    starts = np.r_[0, ends[:-1] + 1]
    sizes = ends - starts
    first = np.repeat(starts, sizes - 2)
    offset = np.arange(int((sizes - 2).sum())) - np.repeat(np.cumsum(sizes - 2) - (sizes - 2), sizes - 2)
    return np.stack([coord_index[first], coord_index[first + offset + 1], coord_index[first + offset + 2]], axis=1)


def winding_number(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """How many times the triangles wind around each point (Van Oosterom and Strackee's solid angle)."""
    total = np.zeros(len(points))
    for start in range(0, len(points), 64):
        p = points[start:start + 64]
        a, b, c = (triangles[None, :, k] - p[:, None] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        numerator = np.einsum("ptj,ptj->pt", a, np.cross(b, c))
        denominator = (la * lb * lc + np.einsum("ptj,ptj->pt", a, b) * lc + np.einsum("ptj,ptj->pt", b, c) * la
                       + np.einsum("ptj,ptj->pt", c, a) * lb)
        total[start:start + 64] = np.abs(np.arctan2(numerator, denominator).sum(axis=1)) / (2 * np.pi)
    return total


def _has_geometry(humanoid: Humanoid, body: Body, i: int) -> bool:
    segment = humanoid.joint(body.names[i]).segment
    return segment is not None and segment.geometry is not None


def vertex_normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of triangles, turned to point away from their centre."""
    a, b, c = faces.T
    face = np.cross(points[b] - points[a], points[c] - points[a])
    normals = np.zeros_like(points)
    for corner in (a, b, c):
        np.add.at(normals, corner, face)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    if np.einsum("ij,ij->", normals, points - points.mean(axis=0)) < 0:
        normals = -normals
    return normals


def clustered(points: np.ndarray, faces: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """Triangles cut to about ``most`` by clustering vertices on a grid (each cell's mean):
    the surface keeps its shape and stays closed where it was, at a coarser resolution."""
    if len(faces) <= most:
        return points, faces
    low, size = points.min(axis=0), np.ptp(points, axis=0).max()
    cells = np.sqrt(most / 2)  # a closed surface of n cells across has about 2 n^2 triangles
    cell = np.floor((points - low) / (size / cells)).astype(np.int64)
    key = (cell[:, 0] * 1_000_003 + cell[:, 1]) * 1_000_003 + cell[:, 2]
    _, cluster = np.unique(key, return_inverse=True)
    count = np.bincount(cluster)
    merged = np.stack([np.bincount(cluster, points[:, k]) for k in range(3)], axis=1) / count[:, None]
    faces = cluster[faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return merged, faces[keep]


def _descendants(body: Body, name: str) -> list[int]:
    found = [body.index[name]]
    for i in range(body.size):
        if body.parent[i] in found:
            found.append(i)
    return found


def _segment_points(humanoid: Humanoid, body: Body, joints: list[int]) -> list[tuple[int, np.ndarray]]:
    out = []
    for i in joints:
        segment = humanoid.joint(body.names[i]).segment
        if segment is not None and segment.geometry is not None:
            out.append((i, segment.geometry.points))
    return out
