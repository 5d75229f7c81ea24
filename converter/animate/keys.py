"""Key reduction: of a track sampled frame by frame, the fewest keys whose interpolation (the great
arc between rotations, the straight line between positions, as X3D's interpolators play them)
reproduces every frame within a tolerance (Douglas-Peucker: split where the error is largest)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..interpolation import slerp


def rotation_keys(q: np.ndarray, tolerance: float) -> np.ndarray:
    """The frames to keep of a rotation track (F x 4 quaternions): every other frame lies within
    tolerance (radians) of the great arc between the kept frames around it."""
    def error(i: int, j: int) -> np.ndarray:
        s = np.arange(1, j - i) / (j - i)
        dot = np.abs(np.einsum("fa,fa->f", slerp(q[i], q[j], s), q[i + 1:j]))
        return 2 * np.arccos(np.clip(dot, 0.0, 1.0))
    return _douglas_peucker(len(q), error, tolerance)


def position_keys(p: np.ndarray, tolerance: float) -> np.ndarray:
    """The frames to keep of a position track (F x 3): every other frame lies within tolerance of
    the straight line between the kept frames around it."""
    def error(i: int, j: int) -> np.ndarray:
        s = (np.arange(1, j - i) / (j - i))[:, None]
        return np.linalg.norm(p[i] + s * (p[j] - p[i]) - p[i + 1:j], axis=1)
    return _douglas_peucker(len(p), error, tolerance)


def _douglas_peucker(count: int, error: Callable[[int, int], np.ndarray], tolerance: float) -> np.ndarray:
    if count <= 2 or tolerance <= 0:
        return np.arange(count)
    kept = {0, count - 1}
    spans = [(0, count - 1)]
    while spans:
        i, j = spans.pop()
        if j - i < 2:
            continue
        errors = error(i, j)
        worst = int(np.argmax(errors))
        if errors[worst] > tolerance:
            split = i + 1 + worst
            kept.add(split)
            spans += [(i, split), (split, j)]
    return np.array(sorted(kept))
