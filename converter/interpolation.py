"""Rotations between keys as X3D's OrientationInterpolator plays them: unit quaternions, the great
arc between two of them (slerp), and a track of axis-angle keys sampled at any fractions."""

from __future__ import annotations

import numpy as np

from .constants import tol
from .kinematics import rotations_of

QUATERNION = 4  # numbers in a quaternion (w, x, y, z)


def quaternions(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (F, 4) of rotation matrices (F, 3, 3), each on the side of the one before,
    so that neighbours are near (Shepperd's method: from the largest of the four squares)."""
    r = np.asarray(rotations, float)
    trace = np.trace(r, axis1=-2, axis2=-1)
    squares = np.stack([1 + trace, 1 + 2 * r[:, 0, 0] - trace, 1 + 2 * r[:, 1, 1] - trace, 1 + 2 * r[:, 2, 2] - trace], 1)
    pick = np.argmax(squares, axis=1)
    root = np.sqrt(np.maximum(squares[np.arange(len(r)), pick], tol.zero))
    pairs = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1],
                      r[:, 0, 1] + r[:, 1, 0], r[:, 0, 2] + r[:, 2, 0], r[:, 1, 2] + r[:, 2, 1]], 1)
    # q's components times 4 q_pick, for each choice of the largest component
    rows = {0: (None, 0, 1, 2), 1: (0, None, 3, 4), 2: (1, 3, None, 5), 3: (2, 4, 5, None)}
    q = np.empty((len(r), QUATERNION))
    for choice, columns in rows.items():
        chosen = pick == choice
        for k, column in enumerate(columns):
            q[chosen, k] = root[chosen] / 2 if column is None else pairs[chosen, column] / (2 * root[chosen])
    return same_hemisphere(q / np.linalg.norm(q, axis=1, keepdims=True))


def same_hemisphere(q: np.ndarray) -> np.ndarray:
    """Quaternions (rows, in any component order) with their signs chosen so that each lies within
    90 degrees of the one before: interpolating them componentwise takes the shorter arc."""
    if len(q) < 2:
        return q
    flips = np.cumsum(np.r_[0, np.einsum("fa,fa->f", q[1:], q[:-1]) < 0]) % 2
    return np.where(flips[:, None] == 1, -q, q)


def slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Unit quaternions the fractions s (k,) of the way from a to b (k x 4) along the shorter great arc."""
    dot = np.einsum("ka,ka->k", a, b)
    b = np.where(dot[:, None] < 0, -b, b)
    angle = np.arccos(np.clip(np.abs(dot), 0.0, 1.0))[:, None]
    sine = np.sin(angle)
    near = sine < tol.direction
    s = np.asarray(s, float)[:, None]
    wa = np.where(near, 1 - s, np.sin((1 - s) * angle) / np.where(near, 1.0, sine))
    wb = np.where(near, s, np.sin(s * angle) / np.where(near, 1.0, sine))
    out = wa * a + wb * b
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def matrices(q: np.ndarray) -> np.ndarray:
    """The rotation matrices (k, 3, 3) of unit quaternions (k, 4) (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float).T
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def sampled_rotations(key: np.ndarray, key_value: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """An OrientationInterpolator's rotations (k, 3, 3) at the given fractions: axis-angle key
    values, the great arc between the keys around each fraction, the end keys held beyond them."""
    q = quaternions(rotations_of(key_value[:, :3], key_value[:, 3]))
    if len(key) == 1:
        return matrices(np.repeat(q, len(fractions), 0))
    span = np.clip(np.searchsorted(key, fractions, side="right") - 1, 0, len(key) - 2)
    width = key[span + 1] - key[span]
    s = np.clip((fractions - key[span]) / np.where(width > 0, width, 1.0), 0.0, 1.0)
    return matrices(slerp(q[span], q[span + 1], s))
