"""Feet on the ground: where the clip's feet are planted, the root's height that puts the figure's
planted feet on its ground, the legs bent by two-bone IK so that a planted foot stays put, and no
point of the figure below the ground (bench/MOTION.md, "Motion capture").

The figure's own posed surface decides the ground: its origin stands on it (y = 0) at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..kinematics import Body, FORWARD, least_turns
from ..interpolation import matrices, quaternions, slerp
from .frames import heights, joint_positions


@dataclass(frozen=True)
class FootTuning:
    """When a clip's foot counts as planted, and how a planting is held (bench/MOTION.md)."""

    speed: float = 0.3  # leg lengths per second: a planted heel or toe moves slower (a swinging one, 1-5)
    height: float = 0.06  # leg lengths above the point's own lowest: a planted point is no higher
    lowest: float = 25.0  # percentile of a point's heights taken as its height on the ground
    smoothing: float = 0.05  # seconds: positions are averaged over this before speeds are taken
    shortest: float = 0.1  # seconds: a contact or a gap between two contacts shorter than this is noise
    ramp: float = 0.15  # seconds over which a planting's correction fades in before and out after it
    reach: float = 0.999  # of the leg's length: the farthest a bent leg is stretched to reach a target


FEET = FootTuning()


@dataclass
class Foot:
    """One leg: the figure's hip, knee and ankle joints and its toe point (a rest point that moves
    with toe_joint), the clip's heel (ankle) and toe points, and the figure's foot surface (the
    ankle's segment and below)."""

    hip: int
    knee: int
    ankle: int
    toe_joint: int
    toe_point: np.ndarray
    clip_heel: int
    clip_toe: int | None
    surface: list[tuple[int, np.ndarray]]
    carried: list[tuple[int, int, np.ndarray]]  # (joint, parent, rotation from it): the foot's undriven joints
    clip_foot: list[int]  # the clip's points of the foot: its ankle and every point below


def contact(points: np.ndarray, floor: np.ndarray, frame_time: float, leg: float,
            tuning: FootTuning = FEET) -> np.ndarray:
    """Frames (F,) at which a clip point (F x 3, up +Y) is planted: slow, and as low as it stands when
    it is down, either above the floor (the lowest point of the clip's feet that frame, so that the
    floor's drift cancels) or above its own lowest heights (while the other foot is off the floor)."""
    window = max(1, int(round(tuning.smoothing / frame_time)))
    smooth = _moving_mean(points, window)
    speed = np.linalg.norm(np.gradient(smooth, frame_time, axis=0), axis=1) if len(points) > 1 else np.zeros(1)
    low = [height - np.percentile(height, tuning.lowest) < tuning.height * leg for height in (points[:, 1] - floor, points[:, 1])]
    planted = (speed < tuning.speed * leg) & (low[0] | low[1])
    shortest = max(1, int(round(tuning.shortest / frame_time)))
    return _without_short_runs(_without_short_runs(planted, shortest, False), shortest, True)


def _moving_mean(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(values) < window:
        return values
    padded = np.concatenate([np.repeat(values[:1], window // 2, 0), values, np.repeat(values[-1:], window - 1 - window // 2, 0)])
    sums = np.cumsum(np.concatenate([np.zeros((1,) + values.shape[1:]), padded]), axis=0)
    return (sums[window:] - sums[:-window]) / window


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first and the last frame of each run of True."""
    edges = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


def _without_short_runs(mask: np.ndarray, shortest: int, value: bool) -> np.ndarray:
    """The mask with runs of ``value`` shorter than ``shortest`` frames flipped (gaps: only inner ones)."""
    out = mask.copy()
    starts, ends = _runs(mask == value)
    for start, end in zip(starts, ends):
        inner = start > 0 and end < len(mask) - 1
        if end - start + 1 < shortest and (value or inner):
            out[start:end + 1] = not value
    return out


def _nearest(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each frame, the nearest frame where mask is True, and how many frames away it is."""
    frames = np.arange(len(mask))
    before = np.maximum.accumulate(np.where(mask, frames, -len(mask) * 4))
    after = np.minimum.accumulate(np.where(mask, frames, len(mask) * 5)[::-1])[::-1]
    nearest = np.where(frames - before <= after - frames, before, after)
    return np.clip(nearest, 0, len(mask) - 1), np.abs(nearest - frames)


def held(heel: np.ndarray, toe: np.ndarray, heel_places: np.ndarray, toe_places: np.ndarray,
         ramp: int) -> tuple[np.ndarray, np.ndarray]:
    """The correction (F x k) that keeps a foot put while it stands (heel or toe planted), faded out
    over ramp frames either side, and its weight (F,). The heel holds the foot while it is down, then
    the toe from where the heel left it: the first point at its mean place while it alone stands,
    each next one at the place it had when it took over (places: the points' positions per frame)."""
    standing = heel | toe
    correction = np.zeros_like(heel_places)
    if not standing.any():
        return correction, np.zeros(len(standing))
    pin = np.where(heel[:, None], heel_places, toe_places)
    starts, ends = _runs(standing)
    for start, end in zip(starts, ends):
        switches = start + 1 + np.flatnonzero(np.diff(heel[start:end + 1].astype(np.int8)))
        bounds = [start, *switches.tolist(), end + 1]
        correction[start:bounds[1]] = pin[start:bounds[1]].mean(axis=0) - pin[start:bounds[1]]
        for a, b in zip(bounds[1:-1], bounds[2:]):
            taking_over = (heel_places if heel[a] else toe_places)[a - 1] + correction[a - 1]
            correction[a:b] = taking_over - pin[a:b]
    nearest, distance = _nearest(standing)
    weight = np.clip(1.0 - distance / (ramp + 1), 0.0, 1.0)
    return correction[nearest] * weight[:, None], weight


def hold_flat(world: np.ndarray, ankle: int, flat: np.ndarray, ramp: int) -> None:
    """Hold the foot's world rotation (in place) while its heel and toe both stand, as it was when
    the second came down, faded over ramp frames either side: a flat foot does not turn."""
    if not flat.any():
        return
    held_at = np.zeros(len(flat), dtype=np.int64)
    starts, ends = _runs(flat)
    for start, end in zip(starts, ends):
        held_at[start:end + 1] = start
    nearest, distance = _nearest(flat)
    weight = np.clip(1.0 - distance / (ramp + 1), 0.0, 1.0)
    q = quaternions(world[:, ankle])
    world[:, ankle] = matrices(slerp(q, q[held_at[nearest]], weight))


def two_bone(body: Body, world: np.ndarray, positions: np.ndarray, foot: Foot, target: np.ndarray,
             tuning: FootTuning = FEET) -> None:
    """Turn the thigh and the shin (world rotations, in place) so that the ankle reaches the target
    per frame, the knee staying in the plane it bends in; the foot keeps its world rotation."""
    hip, knee, ankle = positions[:, foot.hip], positions[:, foot.knee], positions[:, foot.ankle]
    thigh = np.linalg.norm(body.centre[foot.knee] - body.centre[foot.hip])
    shin = np.linalg.norm(body.centre[foot.ankle] - body.centre[foot.knee])
    reach = target - hip
    distance = np.linalg.norm(reach, axis=1)
    along = reach / np.maximum(distance, tol.zero)[:, None]
    distance = np.clip(distance, abs(thigh - shin) + tol.rounding, (thigh + shin) * tuning.reach)
    bend = (knee - hip) - np.einsum("fa,fa->f", knee - hip, along)[:, None] * along
    pole = world[:, foot.hip] @ FORWARD
    pole = pole - np.einsum("fa,fa->f", pole, along)[:, None] * along
    bend = np.where(np.linalg.norm(bend, axis=1, keepdims=True) > tol.direction * thigh, bend, pole)
    bend /= np.maximum(np.linalg.norm(bend, axis=1, keepdims=True), tol.zero)
    cosine = np.clip((thigh ** 2 + distance ** 2 - shin ** 2) / (2 * thigh * distance), -1.0, 1.0)
    new_knee = hip + thigh * (cosine[:, None] * along + np.sqrt(1 - cosine ** 2)[:, None] * bend)
    new_ankle = hip + distance[:, None] * along
    turn_thigh = least_turns(_unit(knee - hip), _unit(new_knee - hip))
    turn_shin = least_turns(_unit(ankle - knee), _unit(new_ankle - new_knee))
    world[:, foot.hip] = turn_thigh @ world[:, foot.hip]
    world[:, foot.knee] = turn_shin @ world[:, foot.knee]
    for j in _between(body, foot.hip, foot.knee):
        world[:, j] = turn_thigh @ world[:, j]


def _between(body: Body, top: int, bottom: int) -> list[int]:
    """Joints strictly between two joints of one chain (none, on an H-Anim leg)."""
    return body.chain(body.names[top], body.names[bottom])[1:-1]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), tol.zero)


def ground_offset(lowest: dict[int, np.ndarray], weights: dict[int, np.ndarray]) -> np.ndarray:
    """The root's vertical shift per frame that puts the highest planted foot's lowest point on the
    ground (lowest, weights: per foot); between plantings it runs straight from one to the next."""
    feet = list(lowest)
    low = np.stack([lowest[f] for f in feet])
    planted = np.stack([weights[f] >= 1.0 for f in feet])
    any_planted = planted.any(axis=0)
    if not any_planted.any():
        return np.full(low.shape[1], -low.min())
    shift = -np.where(planted, low, -np.inf).max(axis=0)
    frames = np.arange(low.shape[1])
    return np.interp(frames, frames[any_planted], shift[any_planted])


def plant(body: Body, world: np.ndarray, translation: np.ndarray, feet: list[Foot], clip_points: np.ndarray,
          frame_time: float, clip_leg: float, tuning: FootTuning = FEET) -> list[int]:
    """Plant the figure's feet where the clip's are (world and translation changed in place); the
    number of plantings of each foot."""
    if not feet:
        return []
    ramp = int(round(tuning.ramp / frame_time))
    floor = clip_points[:, [p for foot in feet for p in foot.clip_foot], 1].min(axis=1)
    lowest, weights, corrections, plantings = {}, {}, {}, []
    for k, foot in enumerate(feet):
        heel = contact(clip_points[:, foot.clip_heel], floor, frame_time, clip_leg, tuning)
        toe = contact(clip_points[:, foot.clip_toe], floor, frame_time, clip_leg, tuning) if (
            foot.clip_toe is not None) else heel & False
        plantings.append(len(_runs(heel | toe)[0]))
        hold_flat(world, foot.ankle, heel & toe, ramp)
        for joint, parent, rotation in foot.carried:
            world[:, joint] = world[:, parent] @ rotation
        positions = joint_positions(body, world, translation)
        toe_places = positions[:, foot.toe_joint] + world[:, foot.toe_joint] @ (foot.toe_point - body.centre[foot.toe_joint])
        corrections[k], weights[k] = held(heel, toe, positions[:, foot.ankle][:, [0, 2]], toe_places[:, [0, 2]], ramp)
        lowest[k] = heights(foot.surface, body, world, positions)
    shift = ground_offset(lowest, weights)
    translation[:, 1] += shift
    positions[:, :, 1] += shift[:, None]
    for k, foot in enumerate(feet):
        lift = -(lowest[k] + shift) * weights[k]
        move = np.c_[corrections[k][:, 0], lift, corrections[k][:, 1]]
        two_bone(body, world, positions, foot, positions[:, foot.ankle] + move, tuning)
    return plantings


def keep_above_ground(body: Body, world: np.ndarray, translation: np.ndarray, surface) -> None:
    """Lift the root wherever a point of the figure's surface would be below the ground."""
    lowest = heights(surface, body, world, joint_positions(body, world, translation))
    translation[:, 1] += np.maximum(0.0, -lowest)
