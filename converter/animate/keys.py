"""Key reduction: of tracks sampled frame by frame, the fewest keys whose interpolation (the great
arc between rotations, the straight line between positions, as X3D's interpolators play them)
reproduces every frame within a tolerance. Douglas-Peucker, split where the error is largest,
done for every span of every track at once: one pass of array operations per level of splits."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..interpolation import slerp

Error = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def rotation_keys(q: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """The frames to keep of each rotation track (T x F x 4 quaternions): every other frame lies
    within tolerance (radians) of the great arc between the kept frames around it."""
    def error(track, first, last, frame):
        between = slerp(q[track, first], q[track, last], (frame - first) / (last - first))
        return 2 * np.arccos(np.clip(np.abs(np.einsum("ka,ka->k", between, q[track, frame])), 0.0, 1.0))
    return _douglas_peucker(q.shape[0], q.shape[1], error, tolerance)


def position_keys(p: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """The frames to keep of each position track (T x F x 3): every other frame lies within
    tolerance of the straight line between the kept frames around it."""
    def error(track, first, last, frame):
        s = ((frame - first) / (last - first))[:, None]
        return np.linalg.norm(p[track, first] + s * (p[track, last] - p[track, first]) - p[track, frame], axis=1)
    return _douglas_peucker(p.shape[0], p.shape[1], error, tolerance)


def _douglas_peucker(tracks: int, frames: int, error: Error, tolerance: float) -> list[np.ndarray]:
    """Each track's kept frames: its ends, and wherever a span's worst frame is off by more than tolerance."""
    if frames <= 2 or tolerance <= 0:
        return [np.arange(frames) for _ in range(tracks)]
    kept = np.zeros((tracks, frames), dtype=bool)
    kept[:, [0, -1]] = True
    track, first, last = np.arange(tracks), np.zeros(tracks, np.int64), np.full(tracks, frames - 1)
    while len(track):
        inner = last - first - 1
        starts = np.cumsum(inner) - inner
        span = np.repeat(np.arange(len(track)), inner)
        frame = np.arange(inner.sum()) - starts[span] + first[span] + 1
        errors = error(track[span], first[span], last[span], frame)
        worst = np.maximum.reduceat(errors, starts)
        at = np.minimum.reduceat(np.where(errors >= worst[span], frame, frames), starts)
        split = worst > tolerance
        kept[track[split], at[split]] = True
        track, first, last, at = track[split], first[split], last[split], at[split]
        track, first, last = np.r_[track, track], np.r_[first, at], np.r_[at, last]
        long = last - first > 1
        track, first, last = track[long], first[long], last[long]
    return [np.flatnonzero(row) for row in kept]
