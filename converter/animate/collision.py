"""What the arm must not pass through: the head and the torso as solids, and how deep points reach
inside them (nearest vertex's normal, then the generalised winding number)."""

from __future__ import annotations

import numpy as np

from ..constants import tol
from ..geometry import NearestTree, fan_corners
from ..kinematics import Body
from ..model import Humanoid
from .parts import arm_chain, descendants, has_geometry

NEAR_SURFACE = 0.02  # a point is judged inside or out only this fraction of the height from a surface
SOLID_TRIANGLES = 10_000  # obstacles finer than this are clustered down first
EXACT_TESTS = 32  # suspects given the exact inside test; beyond them the quick test's answer stands
EXACT_BATCH = 8  # suspects given the exact inside test at once, deepest first
WINDING_BATCH = 64  # points whose winding numbers are summed at once (points x triangles in memory)
INSIDE = 0.5  # a surface that winds around a point more than this many times holds it inside
CELL_KEY = 1_000_003  # a prime above any grid index, to make one key of a cell's three
TRIANGLES_PER_CELL = 2  # a closed surface n cells across has about 2 n^2 triangles
NOT_TORSO = ("humanoid_root", "sacroiliac")  # spine joints whose segments (the pelvis) are no obstacle


class Obstacles:
    """The head and the torso segments above the pelvis that the right arm does not move."""

    def __init__(self, humanoid: Humanoid, body: Body):
        arm = set(descendants(body, body.names[arm_chain(body)[0]]))
        head = descendants(body, "skullbase")
        spine = [i for i in body.chain(None, "skullbase") if body.names[i] not in NOT_TORSO]
        torso = [i for i in spine if i not in head and i not in arm]
        geometries = [[humanoid.joint(body.names[i]).segment.geometry for i in head if has_geometry(humanoid, body, i)]]
        geometries += [[humanoid.joint(body.names[i]).segment.geometry] for i in torso if has_geometry(humanoid, body, i)]
        self.parts = [_Solid(group) for group in geometries]
        self.reach = NEAR_SURFACE * (humanoid.bounds[1, 1] - humanoid.bounds[0, 1])

    def head_normal(self, point: np.ndarray) -> np.ndarray:
        """The outward normal of the head's vertex nearest the point."""
        return self.parts[0].normals[self.parts[0].tree.query(point)[1]]

    def penetration(self, points: np.ndarray, exact: bool = False) -> float:
        """How far the points reach inside any part, judging only points within reach of a surface;
        without ``exact`` the winding test is skipped: faster, and never less strict."""
        return max((part.depth(points, self.reach, exact) for part in self.parts), default=0.0)

    def quick_depths(self, poses: np.ndarray) -> np.ndarray:
        """penetration without ``exact`` for each of k poses of points, (k, points, 3)."""
        depths = [part.quick_depths(poses, self.reach) for part in self.parts]
        return np.max(depths, axis=0) if depths else np.zeros(len(poses))


class _Solid:
    def __init__(self, geometries: list):
        offsets = np.cumsum([0] + [len(g.points) for g in geometries[:-1]])
        points = np.concatenate([g.points for g in geometries])
        faces = np.concatenate([polygon_triangles(g.coord_index) + o for g, o in zip(geometries, offsets)])
        self.points, self.triangles = clustered(points, faces, SOLID_TRIANGLES)
        self.normals = vertex_normals(self.points, self.triangles)
        self.triangle_points = self.points[self.triangles]
        self.tree = NearestTree(self.points)

    def quick_depths(self, poses: np.ndarray, reach: float) -> np.ndarray:
        points = poses.reshape(-1, 3)
        distance, nearest = self.tree.query(points, distance_upper_bound=reach)
        close = np.flatnonzero(np.isfinite(distance))
        behind = np.zeros(len(points))
        behind[close] = -np.einsum("ij,ij->i", points[close] - self.points[nearest[close]], self.normals[nearest[close]])
        return np.maximum(behind, 0.0).reshape(poses.shape[:2]).max(axis=1)

    def depth(self, points: np.ndarray, reach: float, exact: bool) -> float:
        distance, nearest = self.tree.query(points, distance_upper_bound=reach)
        close = np.flatnonzero(np.isfinite(distance))
        behind = -np.einsum("ij,ij->i", points[close] - self.points[nearest[close]], self.normals[nearest[close]])
        order = np.argsort(-behind)
        order = order[behind[order] > 0]
        if not exact or not len(order):
            return float(behind[order[0]]) if len(order) else 0.0
        # the deepest suspects first: the first one really inside gives the depth
        for start in range(0, min(len(order), EXACT_TESTS), EXACT_BATCH):
            batch = order[start:start + EXACT_BATCH]
            inside = winding_number(self.triangle_points, points[close[batch]]) > INSIDE
            if inside.any():
                return float(behind[batch[np.argmax(inside)]])
        return float(behind[order[EXACT_TESTS]]) if len(order) > EXACT_TESTS else 0.0


def polygon_triangles(coord_index: np.ndarray) -> np.ndarray:
    """The vertex indices (T x 3) of an IndexedFaceSet's -1 terminated polygons, fanned into triangles."""
    ends = np.flatnonzero(coord_index < 0)
    starts = np.r_[0, ends[:-1] + 1]
    return coord_index[fan_corners(starts, ends - starts)]


def winding_number(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """How many times the triangles (T x 3 x 3) wind around each point (the sum of their solid angles).

    By hand: trimesh has no winding number; its contains casts rays, needs rtree, and wants a closed mesh.
    """
    total = np.zeros(len(points))
    for start in range(0, len(points), WINDING_BATCH):
        p = points[start:start + WINDING_BATCH]
        a, b, c = (triangles[None, :, k] - p[:, None] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        numerator = np.einsum("ptj,ptj->pt", a, np.cross(b, c))
        denominator = (la * lb * lc + np.einsum("ptj,ptj->pt", a, b) * lc + np.einsum("ptj,ptj->pt", b, c) * la
                       + np.einsum("ptj,ptj->pt", c, a) * lb)
        total[start:start + WINDING_BATCH] = np.abs(np.arctan2(numerator, denominator).sum(axis=1)) / (2 * np.pi)
    return total


def vertex_normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of triangles, turned to point away from their centre.

    By hand: trimesh.geometry.mean_vertex_normals gives the same, but importing trimesh costs 0.5 s.
    """
    a, b, c = faces.T
    face = np.cross(points[b] - points[a], points[c] - points[a])
    normals = np.zeros_like(points)
    for corner in (a, b, c):
        np.add.at(normals, corner, face)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), tol.zero)
    if np.einsum("ij,ij->", normals, points - points.mean(axis=0)) < 0:
        normals = -normals
    return normals


def clustered(points: np.ndarray, faces: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """Triangles cut to about ``most`` by merging the vertices in each cell of a grid into their
    mean; the surface stays closed where it was.  Fewer triangles than most come back unchanged."""
    if len(faces) <= most:
        return points, faces
    low, size = points.min(axis=0), np.ptp(points, axis=0).max()
    cells = np.sqrt(most / TRIANGLES_PER_CELL)
    cell = np.floor((points - low) / (size / cells)).astype(np.int64)
    key = (cell[:, 0] * CELL_KEY + cell[:, 1]) * CELL_KEY + cell[:, 2]
    _, cluster = np.unique(key, return_inverse=True)
    count = np.bincount(cluster)
    merged = np.stack([np.bincount(cluster, points[:, k]) for k in range(3)], axis=1) / count[:, None]
    faces = cluster[faces]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    return merged, faces[keep]
