"""Feet on the ground: where the clip's feet are planted, the root's height that puts the figure's
planted feet on its ground, the legs bent by two-bone IK so that a planted foot stays put, and no
point of the figure below the ground (bench/MOTION.md, "Motion capture").

The figure's own posed surface decides the ground: its origin stands on it (y = 0) at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..kinematics import Body, FORWARD
from .frames import heights, joint_positions
from .retarget import least_turns


@dataclass(frozen=True)
class FootTuning:
    """When a clip's foot counts as planted, and how a planting is held (bench/MOTION.md)."""

    speed: float = 0.3  # leg lengths per second: a planted heel or toe moves slower (a swinging one, 1-5)
    height: float = 0.15  # leg lengths above the point's own lowest: a planted point is no higher
    lowest: float = 2.0  # percentile of a point's heights taken as its height on the ground
    smoothing: float = 0.05  # seconds: positions are averaged over this before speeds are taken
    shortest: float = 0.1  # seconds: a contact or a gap between two contacts shorter than this is noise
    ramp: float = 0.15  # seconds over which a planting's correction fades in before and out after it
    reach: float = 0.999  # of the leg's length: the farthest a bent leg is stretched to reach a target


FEET = FootTuning()


@dataclass
class Foot:
    """One leg: the figure's hip, knee, ankle and toe joints (toe: None without one), the clip's
    heel (ankle) and toe points, and the figure's foot surface (the ankle's segment and below)."""

    hip: int
    knee: int
    ankle: int
    toe: int | None
    clip_heel: int
    clip_toe: int | None
    surface: list[tuple[int, np.ndarray]]


def contact(points: np.ndarray, frame_time: float, leg: float, tuning: FootTuning = FEET) -> np.ndarray:
    """Frames (F,) at which a clip point (F x 3, up +Y) is planted: slow, and near its own lowest."""
    window = max(1, int(round(tuning.smoothing / frame_time)))
    smooth = _moving_mean(points, window)
    speed = np.linalg.norm(np.gradient(smooth, frame_time, axis=0), axis=1) if len(points) > 1 else np.zeros(1)
    low = points[:, 1] - np.percentile(points[:, 1], tuning.lowest)
    planted = (speed < tuning.speed * leg) & (low < tuning.height * leg)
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


def held(mask: np.ndarray, offsets: np.ndarray, ramp: int) -> tuple[np.ndarray, np.ndarray]:
    """The correction (F x k) that holds a point during each run of mask at its mean place there
    (offsets: the point's places), faded out over ramp frames either side; and its weight (F,)."""
    correction = np.zeros_like(offsets)
    if not mask.any():
        return correction, np.zeros(len(mask))
    starts, ends = _runs(mask)
    for start, end in zip(starts, ends):
        span = slice(start, end + 1)
        correction[span] = offsets[span].mean(axis=0) - offsets[span]
    nearest, distance = _nearest(mask)
    weight = np.clip(1.0 - distance / (ramp + 1), 0.0, 1.0)
    return correction[nearest] * weight[:, None], weight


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
    ramp = int(round(tuning.ramp / frame_time))
    positions = joint_positions(body, world, translation)
    lowest, weights, corrections, plantings = {}, {}, {}, []
    for k, foot in enumerate(feet):
        heel = contact(clip_points[:, foot.clip_heel], frame_time, clip_leg, tuning)
        toe = contact(clip_points[:, foot.clip_toe], frame_time, clip_leg, tuning) if foot.clip_toe is not None else heel & False
        plantings.append(len(_runs(heel | toe)[0]))
        figure_toe = foot.toe if foot.toe is not None else foot.ankle
        heel_fix, heel_weight = held(heel, positions[:, foot.ankle][:, [0, 2]], ramp)
        toe_fix, toe_weight = held(toe, positions[:, figure_toe][:, [0, 2]], ramp)
        total = heel_weight + toe_weight
        corrections[k] = (heel_fix + toe_fix) / np.maximum(total, tol.zero)[:, None] * np.minimum(total, 1.0)[:, None]
        weights[k] = np.maximum(heel_weight, toe_weight)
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
