"""Mesh geometry that several stages share: polygons' edges, plane sections, axes, spheres and
points near a cloud, on numpy arrays (points N x 3, triangles T x 3 vertex indices, polygons as
each corner's vertex and each polygon's size), not on any stage's data model.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .constants import tol

Line = tuple[np.ndarray, np.ndarray]  # a point on a line, and its unit direction

MEDIAN_EDGE_POLYGONS = 4096  # median_edge measures up to this many polygons, evenly spread
MAX_OPENINGS = 1  # a section's outline that the mesh's holes open more often than this is not closed
OPENING_SEGMENTS = 2  # an opening wider than this many of the outline's longest segments is no hole
MIN_SECTIONS = 3  # a centre line runs through at least this many closed sections, or is the principal axis
SPHERE_UNKNOWNS = 4  # a sphere's centre and radius: the fewest points that fix one, and their rank
_KEY_SPAN = 1 << 20  # grid cells per axis that a cell's key can tell apart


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


def degrees_between(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two directions, in degrees."""
    return float(np.degrees(np.arccos(np.clip(unit(a) @ unit(b), -1, 1))))


def units(rows: np.ndarray) -> np.ndarray:
    """Each row scaled to length 1."""
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


# Polygons and their edges

def polygon_edges(corner_vertices: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Each polygon's edges (E x 2 vertex indices, int64), in corner order, its last corner
    joined to its first."""
    here = corner_vertices.astype(np.int64)
    after = np.roll(here, -1)
    ends = np.cumsum(sizes)
    after[ends - 1] = here[ends - sizes]
    return np.c_[here, after]


def open_edges(corner_vertices: np.ndarray, sizes: np.ndarray, vertex_count: int) -> np.ndarray:
    """The polygons' open edges (E x 2 vertex indices, sorted): those exactly one polygon uses."""
    edges = np.sort(polygon_edges(corner_vertices, sizes), axis=1)
    keys, counts = np.unique(edges[:, 0] * vertex_count + edges[:, 1], return_counts=True)
    single = keys[counts == 1]
    return np.c_[single // vertex_count, single % vertex_count]


def edge_loops(edges: np.ndarray) -> list[np.ndarray]:
    """The edges (E x 2 vertex indices) joined into connected runs, each as its vertex indices
    (ascending), the runs in the order of their lowest vertex."""
    if not len(edges):
        return []
    vertices, ends = np.unique(edges, return_inverse=True)
    labels = component_labels(ends.reshape(-1, 2), len(vertices))
    firsts, labels = np.unique(labels, return_inverse=True)
    order = np.argsort(labels, kind="stable")
    return np.split(vertices[order], np.cumsum(np.bincount(labels, minlength=len(firsts)))[:-1])


def component_labels(ends: np.ndarray, count: int) -> np.ndarray:
    """Each of count nodes' connected component, named by its lowest node, for the undirected
    edges ``ends`` (E x 2). Each round, every tree's root hooks onto the lowest root that an edge
    joins it to, and every node then points straight at its root (bench/RUNTIME.md: why not
    scipy's csgraph)."""
    labels = np.arange(count)
    while True:
        first, second = labels[ends[:, 0]], labels[ends[:, 1]]
        apart = first != second
        if not apart.any():
            return labels
        np.minimum.at(labels, np.maximum(first, second)[apart], np.minimum(first, second)[apart])
        while True:
            roots = labels[labels]
            if np.array_equal(roots, labels):
                break
            labels = roots


def median_edge(vertices: np.ndarray, corner_vertices: np.ndarray, sizes: np.ndarray,
                most: int = MEDIAN_EDGE_POLYGONS) -> float:
    """The median edge length of the polygons (of up to ``most`` of them, evenly spread); inf
    when there are none."""
    step = max(1, len(sizes) // most)
    if step > 1:
        starts = np.cumsum(sizes) - sizes
        sizes = sizes[::step]
        offsets = np.cumsum(sizes) - sizes
        corner_vertices = corner_vertices[np.repeat(starts[::step] - offsets, sizes) + np.arange(int(sizes.sum()))]
    edges = polygon_edges(corner_vertices, sizes)
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    return float(np.median(lengths)) if len(lengths) else np.inf


def surface_area(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """The total area of the triangles."""
    a, b, c = vertices[triangles].transpose(1, 0, 2)
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()


# Plane sections

def plane_cut(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray,
              normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The segments (k x 2 x 3) where the plane through origin square to the unit normal cuts
    the triangles, and the mesh edge each segment's end lies on (k x 2 x 2 vertex indices, sorted)."""
    corners = (vertices[triangles] - origin) @ normal
    segments, edges, _ = _cuts(vertices, triangles, corners, np.zeros(len(triangles), dtype=np.int64))
    return segments, edges


def section_outline(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                    reach: float = np.inf) -> np.ndarray:
    """The segments (k x 2 x 3) where the plane through origin square to normal cuts the
    triangles, those whose middles lie within reach of origin; none when normal has no length."""
    return _reached_section(vertices, triangles, origin, normal, reach)[0]


def _reached_section(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                     reach: float) -> tuple[np.ndarray, np.ndarray]:
    """section_outline's segments and the mesh edge each of their ends lies on (k x 2 x 2)."""
    length = float(np.linalg.norm(normal))
    if not length > 0:
        return np.empty((0, 2, 3)), np.empty((0, 2, 2), dtype=np.int64)
    segments, edges = plane_cut(vertices, triangles, origin, normal / length)
    near = np.linalg.norm(segments.mean(axis=1) - origin, axis=1) <= reach
    return segments[near], edges[near]


def is_closed(edges: np.ndarray) -> bool:
    """Whether a section's outline closes: every mesh edge the plane crosses is crossed by both
    faces that share it (edges: k x 2 x 2, the edge each segment's ends lie on)."""
    if not len(edges):
        return False
    _, faces_crossing = np.unique(edges.reshape(-1, 2), axis=0, return_counts=True)
    return bool(np.all(faces_crossing == 2))


def checked_section(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                    reach: float = np.inf) -> tuple[np.ndarray | None, str]:
    """The area centre of the triangles' section by the plane through origin square to normal (its
    outline within reach of origin), and '' when the outline closes but for at most one opening (a
    mesh's small hole) no wider than OPENING_SEGMENTS of its longest segments; else None and why not."""
    segments, edges = _reached_section(vertices, triangles, origin, normal, reach)
    if not len(segments):
        return None, "the plane misses the parent"
    keys, faces_crossing = np.unique(edges.reshape(-1, 2), axis=0, return_counts=True)
    centre = outline_centre(segments)
    if np.sum(faces_crossing == 1) > 2 * MAX_OPENINGS or centre is None:
        return None, "outline not closed"
    if np.any(faces_crossing == 1):
        span = int(keys.max()) + 1
        crossed = edges.reshape(-1, 2).astype(np.int64) @ [span, 1]
        ends = segments.reshape(-1, 3)[np.isin(crossed, keys[faces_crossing == 1].astype(np.int64) @ [span, 1])]
        longest = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).max()
        if not np.linalg.norm(ends[0] - ends[-1]) <= OPENING_SEGMENTS * longest:
            return None, "outline not closed: its opening is wider than a hole"
    return centre, ""


def outline_centre(segments: np.ndarray) -> np.ndarray | None:
    """The centre of the area a star-shaped section's outline (k x 2 x 3 segments) bounds,
    fanned from the outline's middle; None when the outline has no length."""
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    if not lengths.sum() > 0:
        return None
    middle = lengths @ segments.mean(axis=1) / lengths.sum()
    areas = np.linalg.norm(np.cross(segments[:, 0] - middle, segments[:, 1] - middle), axis=1)
    if not areas.sum() > 0:
        return middle
    return areas @ ((middle + segments[:, 0] + segments[:, 1]) / 3) / areas.sum()


def fitted_centre_line(vertices: np.ndarray, triangles: np.ndarray, points: np.ndarray, cap_depth: float,
                       sections: int) -> tuple[Line, int]:
    """The line (middle, unit direction) through the area centres of ``sections`` closed sections
    of the surface square to the points' principal axis, ``cap_depth`` radii in from either end,
    and how many closed sections it runs through; the principal axis, and 0, when fewer than
    three sections close."""
    middle, axis, along, radius = limb_axis(points, points.mean(axis=0))
    cap = cap_depth * radius
    if not along.max() - along.min() > 2 * cap:
        return (middle, axis), 0
    # each plane looks only at the triangles that reach across its depth, or all but reach it
    depths = (vertices[triangles] - middle) @ axis
    slack = tol.rounding * float(along.max() - along.min())
    planes = np.linspace(along.min() + cap, along.max() - cap, sections)
    centres = closed_section_centres(vertices, triangles, depths.min(axis=1) - slack, depths.max(axis=1) + slack,
                                     middle, axis, planes)
    if len(centres) < MIN_SECTIONS:
        return (middle, axis), 0
    middle = centres.mean(axis=0)
    return (middle, np.linalg.svd(centres - middle, full_matrices=False)[2][0]), len(centres)


def closed_section_centres(vertices: np.ndarray, triangles: np.ndarray, low: np.ndarray, high: np.ndarray,
                           middle: np.ndarray, axis: np.ndarray, planes: np.ndarray) -> np.ndarray:
    """outline_centre of each closed section (is_closed) by the planes square to the unit axis at
    depths ``planes`` (ascending) from middle, in their order; each plane cuts the triangles whose
    depths span [low, high] reach it. All planes at once: plane_cut's arithmetic, plane by plane."""
    first, last = np.searchsorted(planes, low, side="left"), np.searchsorted(planes, high, side="right")
    counts = np.maximum(last - first, 0)
    pair_triangle = np.repeat(np.arange(len(triangles)), counts)
    pair_plane = np.repeat(first, counts) + np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    order = np.argsort(pair_plane, kind="stable")
    pair_triangle, pair_plane = pair_triangle[order], pair_plane[order]
    corners = (vertices[triangles[pair_triangle]] - (middle + planes[pair_plane, None] * axis)[:, None, :]) @ axis
    segments, edges, segment_plane = _cuts(vertices, triangles[pair_triangle], corners, pair_plane)
    closed = _closed_planes(edges, segment_plane, len(planes), len(vertices))
    keep = closed[segment_plane]
    return _outline_centres(segments[keep], segment_plane[keep])


def _cuts(vertices: np.ndarray, triangles: np.ndarray, corners: np.ndarray, plane: np.ndarray):
    """plane_cut's segments and edges for each triangle against its own plane (corners: its
    corners' heights above that plane), and each segment's plane."""
    above = corners > 0
    start, end = np.array([0, 1, 2]), np.array([1, 2, 0])
    crossing = above[:, start] != above[:, end]
    cut = crossing.sum(axis=1) == 2
    a, b = triangles[cut][:, start], triangles[cut][:, end]
    ha, hb = corners[cut][:, start], corners[cut][:, end]
    with np.errstate(divide="ignore", invalid="ignore"):  # edges the plane misses may lie in it
        points = vertices[a] + (vertices[b] - vertices[a]) * (ha / (ha - hb))[..., None]
    crossed = crossing[cut]
    edges = np.sort(np.stack([a, b], axis=-1), axis=-1)[crossed]
    return points[crossed].reshape(-1, 2, 3), edges.reshape(-1, 2, 2), plane[cut]


def _closed_planes(edges: np.ndarray, segment_plane: np.ndarray, planes: int, vertex_count: int) -> np.ndarray:
    """Per plane, whether its outline closes: segments, and every edge crossed by exactly two."""
    keys = (np.repeat(segment_plane, 2).astype(np.int64) * vertex_count + edges.reshape(-1, 2)[:, 0]) * vertex_count \
        + edges.reshape(-1, 2)[:, 1]
    keys, counts = np.unique(keys, return_counts=True)
    open_planes = np.unique(keys[counts != 2] // (vertex_count * vertex_count))
    closed = np.bincount(segment_plane, minlength=planes) > 0
    closed[open_planes] = False
    return closed


def _outline_centres(segments: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """outline_centre of each plane's segments (grouped, planes ascending), those that have one."""
    if not len(segments):
        return np.empty((0, 3))
    starts = np.flatnonzero(np.r_[True, plane[1:] != plane[:-1]])
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    total = np.add.reduceat(lengths, starts)
    group = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(plane)]))
    with np.errstate(divide="ignore", invalid="ignore"):
        middle = np.add.reduceat(lengths[:, None] * segments.mean(axis=1), starts) / total[:, None]
        here = middle[group]
        areas = np.linalg.norm(np.cross(segments[:, 0] - here, segments[:, 1] - here), axis=1)
        area = np.add.reduceat(areas, starts)
        centre = np.add.reduceat(areas[:, None] * ((here + segments[:, 0] + segments[:, 1]) / 3), starts) / area[:, None]
    centre = np.where((area > 0)[:, None], centre, middle)
    return centre[total > 0]


# Axes and spheres

def principal_axis(points: np.ndarray, toward: np.ndarray,
                   line: Line | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points' middle, their principal axis (unit, turned toward ``toward``) and how far
    along it each point lies from the middle; or the same for ``line`` where it is given."""
    if line is not None:
        middle, axis = line
    else:
        middle = points.mean(axis=0)
        axis = np.linalg.svd(points - middle, full_matrices=False)[2][0]
    if np.dot(toward - middle, axis) < 0:
        axis = -axis
    return middle, axis, (points - middle) @ axis


def limb_axis(points: np.ndarray, near: np.ndarray,
              line: Line | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """principal_axis, and the limb's radius: the median distance of its points from the axis."""
    middle, axis, along = principal_axis(points, near, line)
    return middle, axis, along, float(np.median(np.linalg.norm(points - middle - np.outer(along, axis), axis=1)))


def axis_tip(points: np.ndarray, toward: np.ndarray, line: Line | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Where the points' axis leaves them at the end nearer ``toward``, and the axis's unit
    direction toward that end."""
    middle, axis, along = principal_axis(points, toward, line)
    return middle + along.max() * axis, axis


def off_axis(points: np.ndarray, near: np.ndarray, point: np.ndarray, line: Line | None = None) -> float:
    """How far point lies from the limb's axis (``line``, else its principal axis), in the limb's radii."""
    middle, axis, _, radius = limb_axis(points, near, line)
    offset = point - middle
    return float(np.linalg.norm(offset - (offset @ axis) * axis)) / radius


def largest_gap(points: np.ndarray, centre: np.ndarray, normal: np.ndarray) -> float:
    """The widest angle (radians) around centre, in the plane square to the unit normal, that no
    point's direction falls in: 2 pi for no point, near 0 for a whole ring."""
    across = np.linalg.svd(np.eye(3) - np.outer(normal, normal))[0][:, :2]
    flat = (points - centre) @ across
    angles = np.sort(np.arctan2(flat[:, 1], flat[:, 0]))
    if not len(angles):
        return 2 * np.pi
    return float(np.diff(np.r_[angles, angles[0] + 2 * np.pi]).max())


def fitted_sphere(points: np.ndarray) -> np.ndarray | None:
    """The centre of the least-squares sphere through the points, or None when they fix none."""
    if len(points) < SPHERE_UNKNOWNS:
        return None
    offset = points.mean(axis=0)
    local = points - offset
    # |p - c|^2 = R^2 is linear in c and R^2 - |c|^2
    design = np.c_[2 * local, np.ones(len(local))]
    solution, _, rank, _ = np.linalg.lstsq(design, np.einsum("ij,ij->i", local, local), rcond=None)
    return solution[:3] + offset if rank == SPHERE_UNKNOWNS else None


# Points

def distinct_rows(points: np.ndarray) -> np.ndarray:
    """The distinct rows, in the order of their first bytes' sort."""
    rows = np.ascontiguousarray(points).view(np.dtype((np.void, points.itemsize * points.shape[1]))).ravel()
    _, first = np.unique(rows, return_index=True)
    return points[np.sort(first)]


def farthest_point(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """A copy of the point farthest from origin."""
    return points[np.argmax(np.einsum("ij,ij->i", points - origin, points - origin))].copy()


class NearestTree:
    """Each query point's nearest point of ``points``, by a KD-tree (pykdtree: bench/RUNTIME.md).

    ``query(queries, distance_upper_bound)`` gives the distances (inf where none lies within the
    bound) and the indices (``len(points)`` there), as float64 and int64; for one point (3,),
    a float and an int. The tree keeps ``points`` (float64, C order) uncopied: they must not change
    while it is in use. Its queries run on one OpenMP thread unless $OMP_NUM_THREADS says otherwise."""

    def __init__(self, points: np.ndarray):
        os.environ.setdefault("OMP_NUM_THREADS", "1")  # read as OpenMP starts: forking after more hangs (bench/RUNTIME.md)
        from pykdtree.kdtree import KDTree  # imported on use

        self.count = len(points)
        self._tree = KDTree(np.ascontiguousarray(points, dtype=np.float64)) if self.count else None

    def query(self, queries: np.ndarray, distance_upper_bound: float = np.inf):
        single = np.ndim(queries) == 1
        queries = np.ascontiguousarray(np.reshape(queries, (-1, 3)), dtype=np.float64)
        if self._tree is None or not len(queries):
            distance, index = np.full(len(queries), np.inf), np.full(len(queries), self.count, dtype=np.int64)
        else:
            bound = None if np.isinf(distance_upper_bound) else float(distance_upper_bound)
            distance, index = self._tree.query(queries, distance_upper_bound=bound)
            index = np.where(np.isfinite(distance), index, self.count).astype(np.int64)
        return (float(distance[0]), int(index[0])) if single else (distance, index)


@dataclass(eq=False)
class PointCloud:
    """Points with their KD-tree, bounds and the grid cells (of side ``cell`` from ``origin``)
    they fill, to tell quickly which other points lie near them."""

    points: np.ndarray
    tree: NearestTree
    low: np.ndarray
    high: np.ndarray
    keys: np.ndarray
    cell: float
    origin: np.ndarray
    _grown: dict[int, np.ndarray] = field(default_factory=dict, repr=False)  # reach -> grown(reach)

    @classmethod
    def of(cls, points: np.ndarray, cell: float, origin: np.ndarray) -> PointCloud:
        keys = np.unique(cell_keys(points, cell, origin))
        return cls(points, NearestTree(points), points.min(axis=0), points.max(axis=0), keys, cell, origin)

    def grown(self, reach: int) -> np.ndarray:
        """The keys of every cell within ``reach`` cells of a filled one, sorted."""
        if reach not in self._grown:
            steps = np.arange(-reach, reach + 1)
            offsets = (steps[:, None, None] * _KEY_SPAN + steps[None, :, None]) * _KEY_SPAN + steps[None, None, :]
            self._grown[reach] = np.unique((self.keys[:, None] + offsets.ravel()[None, :]).ravel())
        return self._grown[reach]

    def near(self, points: np.ndarray, r: float, max_reach: int) -> np.ndarray:
        """The points within r of some point of the cloud; those more than a cell's ``max_reach``
        (at most) from every filled cell are turned away before the tree is asked."""
        candidates = points[np.all((points > self.low - r) & (points < self.high + r), axis=1)]
        reach = int(np.ceil(r / self.cell))
        if len(candidates) and reach <= max_reach:
            grown = self.grown(reach)
            keys = cell_keys(candidates, self.cell, self.origin)
            at = np.minimum(np.searchsorted(grown, keys), len(grown) - 1)
            candidates = candidates[grown[at] == keys]
        if not len(candidates):
            return candidates
        distance, _ = self.tree.query(candidates, distance_upper_bound=r)
        return candidates[distance < r]


def cell_keys(points: np.ndarray, cell: float, origin: np.ndarray) -> np.ndarray:
    """Each point's grid cell (of side ``cell``, from origin), as one int64 key."""
    cells = np.floor((points - origin) / cell).astype(np.int64) + 1
    return (cells[:, 0] * _KEY_SPAN + cells[:, 1]) * _KEY_SPAN + cells[:, 2]
