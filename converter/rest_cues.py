"""Directions fixed in a segment, read from its own shape, which turn with it in any posture: the
axis its mirror image is taken across, the normal of its sole, its flattest direction; from the
vertices only its part's faces use, which move rigidly with it. bench/ACCURACY.md gives the reasons.
"""

from __future__ import annotations

import numpy as np

from .geometry import NearestTree, unit
from .model import Figure

MIRROR_FIT = 0.05  # a part is mirror-symmetric when its mirrored points lie this fraction of its size from it
SOLE_CONE = np.radians(20)  # faces whose normals lie this near one another are one flat side
ELONGATED = 1.3  # a foot's sole is long when its widest spread is this many times the next
FLAT_RATIO = 0.6  # a part is flat when its thinnest spread is under this fraction of the next
MOST_FACES = 2000  # the sole's search compares up to this many faces, evenly spread, with one another


def parts_using(figure: Figure) -> np.ndarray:
    """How many parts use each vertex of the figure's mesh."""
    return np.bincount(np.concatenate([p.vertices for p in figure.parts.values()]), minlength=len(figure.mesh.vertices))


def own_vertices(figure: Figure, part: str, using: np.ndarray | None = None) -> np.ndarray:
    """The vertices that only this part's faces use (using: parts_using(figure), if known): they
    move rigidly with its segment."""
    using = parts_using(figure) if using is None else using
    vertices = figure.parts[part].vertices
    return vertices[using[vertices] == 1]


def own_triangles(figure: Figure, part: str, using: np.ndarray | None = None) -> np.ndarray:
    """The part's triangles (T x 3 vertex indices) whose corners are all its own vertices."""
    triangles = figure.mesh.triangles(figure.parts[part].faces)
    own = np.zeros(len(figure.mesh.vertices), bool)
    own[own_vertices(figure, part, using)] = True
    return triangles[own[triangles].all(axis=1)]


def principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The points' principal axes (columns, widest spread first) and their spreads (standard deviations)."""
    centred = points - points.mean(axis=0)
    _, spread, axes = np.linalg.svd(centred, full_matrices=False)
    return axes.T, spread / np.sqrt(max(len(points), 1))


def mirror_axis(points: np.ndarray, near: np.ndarray) -> np.ndarray | None:
    """The principal axis nearest ``near`` (turned toward it) across which the points are their
    own mirror image, to within MIRROR_FIT of their size; None when they are not."""
    if len(points) < 4:
        return None
    axes, spread = principal_axes(points)
    best = int(np.argmax(np.abs(axes.T @ near)))
    axis = axes[:, best] * np.sign(axes[:, best] @ near)
    middle = points.mean(axis=0)
    mirrored = points - 2 * np.outer((points - middle) @ axis, axis)
    gap = np.median(NearestTree(points).query(mirrored)[0])
    return axis if gap <= MIRROR_FIT * float(np.linalg.norm(spread)) else None


def sole_normal(vertices: np.ndarray, triangles: np.ndarray, above: np.ndarray) -> np.ndarray | None:
    """The outward normal of the part's largest flat side on the far side of its middle from
    ``above`` (the ankle over a foot, the toe's joint over a toe): its sole; None without one."""
    if not len(triangles):
        return None
    triangles = triangles[::max(1, len(triangles) // MOST_FACES)]
    corners = vertices[triangles]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area = np.linalg.norm(cross, axis=1)
    keep = area > 0
    normal, area, middle = cross[keep] / area[keep, None], area[keep], corners[keep].mean(axis=1)
    centre = (middle * area[:, None]).sum(axis=0) / area.sum()
    # outward, whichever way the faces wind: away from the part's middle
    normal *= np.where(np.einsum("ij,ij->i", normal, middle - centre) < 0, -1.0, 1.0)[:, None]
    below = np.flatnonzero(normal @ (centre - above) > 0)
    if not len(below):
        return None
    score = (normal[below] @ normal[below].T > np.cos(SOLE_CONE)) @ area[below]
    best = normal[below[int(np.argmax(score))]]
    side = normal @ best > np.cos(SOLE_CONE)
    return unit((normal[side] * area[side, None]).sum(axis=0))


def flat_normal(points: np.ndarray) -> np.ndarray | None:
    """The direction in which the points are thinnest, when they are flat (FLAT_RATIO); else None."""
    if len(points) < 4:
        return None
    axes, spread = principal_axes(points)
    return axes[:, 2] if spread[2] < FLAT_RATIO * spread[1] else None


def long_axis(points: np.ndarray, normal: np.ndarray, toward: np.ndarray) -> np.ndarray | None:
    """The direction square to normal in which the points spread widest (turned toward toward),
    when they are long in it (ELONGATED); else None."""
    if len(points) < 4:
        return None
    flat = points - np.outer(points @ normal, normal)
    axes, spread = principal_axes(flat)
    if not spread[0] > ELONGATED * spread[1]:
        return None
    return axes[:, 0] * (1.0 if axes[:, 0] @ toward >= 0 else -1.0)
