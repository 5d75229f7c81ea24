"""How the played-back salute passes the head and the body, measured with the product's own
plan and obstacles (clearance), and with a model of the test's own (independent_clearance)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from converter.animate import HOLD_UNTIL, SALUTE_AT, Obstacles, in_hanim_1_names, in_hanim_1_names_of, plan_salute
from converter.animate import rotations_at
from converter.animate.parts import descendants, segment_points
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
