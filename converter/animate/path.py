"""The salute's motion: waypoints of the arm from rest to the brow, and of the schedules that
join them the one that keeps the hand clearest of the head and the body, as keys."""

from __future__ import annotations

import numpy as np

from ..constants import tol
from ..errors import ConversionError
from ..geometry import unit
from ..kinematics import RIGHT, Body, Target, axis_angle, rotation_of, solve_ik
from ..model import Humanoid, Interpolator, Motion
from .collision import NEAR_SURFACE, Obstacles
from .names import SALUTE_JOINTS, can_salute, in_hanim_1_names, in_names_of
from .parts import HAND_SAMPLE, arm_chain, descendants, sample, segment_points
from .plan import IK, READY_OFFSET, SalutePlan, arm_limits, plan_salute, salute_pose
from .playback import great_arc, great_arcs

SALUTE_SECONDS = 4.0  # the cycle
# The salute's timeline, as fractions of the cycle: the arm swings out, comes up beside the head
# ("near", then "ready": the hand drawn straight off the brow), touches, holds, and goes back.
OUT_AT, NEAR_AT, READY_AT = 0.05, 0.22, 0.26
SALUTE_AT, HOLD_UNTIL = 0.3, 0.7  # the touch, held until the way back mirrors the way up
OUT_KEYS, APPROACH_STEPS, NEAR_KEYS, TOUCH_KEYS = 2, 12, 3, 3  # keys from rest, out, near and ready on
# How the arm comes up from out to ready: (when the upper arm has finished rising, when the elbow
# starts to fold), as fractions of that stretch.  The first that keeps the hand clear is taken.
SCHEDULES = ((0.75, 0.35), (1.0, 0.0), (0.6, 0.5), (1.0, 0.5), (0.5, 0.0), (0.85, 0.15))
OUT_ANGLE = np.radians(25)  # how far the arm swings out to the side first
NEAR_OFFSET = 2.5 * READY_OFFSET  # how far, as a fraction of the height, the tip comes up off the brow
TOUCH = 0.03  # the hand is at the touch when its tip is this fraction of the height from the brow
CHECKED_BETWEEN = (0.0, 0.5)  # where between two keys the hand is checked, as fractions of the way
BETTER_BY = 1e-5  # a schedule must reach this much (metres) less deep to beat an earlier one
FOLDING = ("r_elbow", "r_wrist")  # the joints that fold on the elbow's schedule, not the upper arm's


def salute(humanoid: Humanoid) -> Motion:
    """The salute fitted to the humanoid, on its edition's joint names; a ConversionError when it
    lacks the joints the salute needs."""
    if not can_salute(humanoid):
        raise ConversionError(f"the salute needs the joints {', '.join(SALUTE_JOINTS)}; use --animation none")
    edition = humanoid
    humanoid = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(humanoid)
    obstacles = Obstacles(humanoid, body)
    plan = plan_salute(humanoid, body, obstacles)
    chain = arm_chain(body)
    path = _clearest_path(humanoid, body, plan, obstacles, chain, _waypoints(body, plan, obstacles, chain))
    keys = np.array([k for k, _ in path])
    rotations = np.array([r for _, r in path])
    interpolators = [Interpolator(body.names[i], keys.copy(), axis_angle(rotations[:, n])) for n, i in enumerate(chain)]
    return in_names_of(edition, Motion("salute", SALUTE_SECONDS, True, interpolators))


def _waypoints(body: Body, plan: SalutePlan, obstacles: Obstacles, chain: list[int]) -> dict[str, np.ndarray]:
    """The chain's rotations at rest, swung out, near, ready and at the salute."""
    final_angles = salute_pose(body, plan)
    near = _ready_pose(body, plan, final_angles, obstacles, NEAR_OFFSET)
    ready = _ready_pose(body, plan, final_angles, obstacles, READY_OFFSET)
    return {
        "rest": np.tile(np.eye(3), (len(chain), 1, 1)),
        "out": _arm_out(body, chain),
        "near": body.joint_rotations(near)[chain],
        "ready": body.joint_rotations(ready)[chain],
        "salute": body.joint_rotations(final_angles)[chain],
    }


def _clearest_path(humanoid, body, plan, obstacles, chain, waypoints) -> list[tuple[float, np.ndarray]]:
    best = None
    for schedule in SCHEDULES:
        path = _salute_path(body, chain, waypoints, schedule)
        deepest = _deepest_pass(humanoid, body, plan, obstacles, path)
        if best is None or deepest < best[0] - BETTER_BY:
            best = (deepest, path)
        if deepest <= 0:
            break
    return best[1]


def _salute_path(body: Body, chain: list[int], waypoints: dict, schedule) -> list[tuple[float, np.ndarray]]:
    """(key, rotations of the chain) pairs, up to the salute and mirrored back down; within each
    stretch every joint turns along the great arc between waypoints, as a browser interpolates."""
    rest, out, near, ready, final = (waypoints[n] for n in ("rest", "out", "near", "ready", "salute"))
    lift_end, fold_start = schedule
    folding = np.array([body.names[i] in FOLDING for i in chain])

    def between(a, b, s):
        lift = _ease(min(1.0, s / lift_end))
        fold = _ease(max(0.0, (s - fold_start) / (1 - fold_start)))
        return np.array([great_arc(a[n], b[n], fold if folding[n] else lift) for n in range(len(chain))])

    def stretch(start, end, a, b, keys, turn=great_arcs):
        return [(start + (end - start) * s, turn(a, b, s)) for s in np.linspace(0, 1, keys + 1)[:-1]]

    up = stretch(0, OUT_AT, rest, out, OUT_KEYS, between)
    up += stretch(OUT_AT, NEAR_AT, out, near, APPROACH_STEPS, between)
    up += stretch(NEAR_AT, READY_AT, near, ready, NEAR_KEYS)
    up += stretch(READY_AT, SALUTE_AT, ready, final, TOUCH_KEYS) + [(SALUTE_AT, final)]
    down = [(1 - key, rotations) for key, rotations in reversed(up)]
    return up + down


def _deepest_pass(humanoid, body, plan, obstacles, path) -> float:
    """How deep the hand reaches into head or torso on the way up, away from the touch."""
    height = humanoid.bounds[1, 1] - humanoid.bounds[0, 1]
    segments = segment_points(humanoid, body, descendants(body, "r_wrist"))
    hand = [(i, sample(p, HAND_SAMPLE // len(segments))) for i, p in segments]
    chain = arm_chain(body)
    tip = body.index[plan.tip_joint]
    deepest = 0.0
    for (_, a), (_, b) in zip(path[: len(path) // 2], path[1: len(path) // 2 + 1]):
        for s in CHECKED_BETWEEN:
            rotations = np.tile(np.eye(3), (body.size, 1, 1))
            rotations[chain] = great_arcs(a, b, s)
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
    arm = unit(wrist - shoulder)
    angle = min(OUT_ANGLE, np.arccos(np.clip(arm @ RIGHT, -1, 1)))
    rotations = np.tile(np.eye(3), (len(chain), 1, 1))
    axis = np.cross(arm, RIGHT)
    if np.linalg.norm(axis) > tol.direction:
        rotations[chain.index(body.index["r_shoulder"])] = rotation_of(np.r_[unit(axis), angle])
    return rotations


def _ready_pose(body: Body, plan: SalutePlan, final: np.ndarray, obstacles: Obstacles, offset: float) -> np.ndarray:
    """The salute with the tip drawn straight off the head by offset (of the height), along the
    head's normal at the brow."""
    height = obstacles.reach / NEAR_SURFACE
    away = obstacles.head_normal(plan.brow)
    wrist = body.centre[body.index["r_wrist"]]
    scale = np.linalg.norm(wrist - body.centre[body.index["r_shoulder"]])
    targets = [
        Target(plan.tip_joint, plan.tip_rest, plan.brow + offset * height * away, weight=IK.tip_weight),
        Target("r_wrist", wrist, wrist, weight=IK.wrist_weight, orientation=plan.hand,
               orientation_weight=IK.orientation_weight * scale),
    ]
    return solve_ik(body, arm_chain(body), targets, final, arm_limits(body), damping=IK.damping * scale,
                    iterations=IK.ready_iterations)


def _ease(s: float) -> float:
    """Smoothstep: 0 to 1 with no speed at either end."""
    return s * s * (3 - 2 * s)
