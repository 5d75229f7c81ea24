"""Mesh geometry that several stages share: fans of polygons, unit vectors.

Plain functions on numpy arrays (points N x 3, triangles T x 3 vertex indices); no stage's
data model.
"""

from __future__ import annotations

import numpy as np


def fan_corners(starts: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """The corners (T x 3) of polygons, given each one's first corner and size, split into fans:
    the k-th triangle of a polygon takes its corners 0, k + 1 and k + 2.

    By hand: trimesh.geometry.triangulate_quads takes triangles and quads, not n-gons.
    """
    fans = np.maximum(sizes - 2, 0)
    first = np.repeat(starts, fans)
    k = np.arange(int(fans.sum())) - np.repeat(np.cumsum(fans) - fans, fans)
    return np.stack([first, first + k + 1, first + k + 2], axis=1)


def unit(v: np.ndarray) -> np.ndarray:
    """v scaled to length 1."""
    return v / np.linalg.norm(v)


def units(rows: np.ndarray) -> np.ndarray:
    """Each row scaled to length 1."""
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)
