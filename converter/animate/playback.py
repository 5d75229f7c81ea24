"""Playing a motion back as an X3D browser would: each joint turned along the great arc between keys."""

from __future__ import annotations

import numpy as np

from ..kinematics import Body, axis_angle, rotation_of, rotations_of
from ..model import Humanoid, Interpolator, Motion


def great_arc(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """The rotation the fraction s of the way from rotation a to rotation b, along the shortest arc."""
    row = axis_angle(b @ a.T)
    return rotation_of(np.r_[row[:3], row[3] * s]) @ a


def great_arcs(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """great_arc for each pair of rotations in the stacks a and b (k x 3 x 3)."""
    rows = axis_angle(b @ np.swapaxes(a, -1, -2))
    return rotations_of(rows[:, :3], rows[:, 3] * s) @ a


def angles_at(humanoid: Humanoid, motion: Motion, fraction: float) -> dict[str, np.ndarray]:
    """Each animated joint's (alpha, beta, gamma) in degrees relative to rest, at a fraction of the cycle."""
    body = Body.from_humanoid(humanoid)
    angles = body.angles_from_rotations(rotations_at(body, motion, fraction))
    return {i.joint: np.degrees(angles[body.index[i.joint]]) for i in motion.interpolators}


def rotations_at(body: Body, motion: Motion, fraction: float) -> np.ndarray:
    """Every joint's rotation (body.size x 3 x 3) at a fraction of the cycle; unanimated joints at rest."""
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    for interpolator in motion.interpolators:
        rotations[body.index[interpolator.joint]] = _interpolate(interpolator, fraction)
    return rotations


def _interpolate(interpolator: Interpolator, fraction: float) -> np.ndarray:
    key, values = interpolator.key, interpolator.key_value
    k = int(np.clip(np.searchsorted(key, fraction, side="right") - 1, 0, len(key) - 2))
    span = key[k + 1] - key[k]
    s = 0.0 if span <= 0 else float(np.clip((fraction - key[k]) / span, 0, 1))
    return great_arc(rotation_of(values[k]), rotation_of(values[k + 1]), s)
