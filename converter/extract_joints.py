"""Stage 4: joint centres by the centre method, and the end points of the limbs.

Joint J links child part C to parent part F.  Its boundary set is
S = {p in C : |p p'| < r for some p' in F} | {p in F : |p p'| < r for some p' in C};
r starts at r0 (a fraction of the figure's height) and doubles until S is not
empty.  The centre is the mean of S.  Nearest-neighbour queries use one
KD-tree per part.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .model import Figure, Joint, Site, Skeleton

R0_FRACTION = 0.01  # r0 as a fraction of the figure's height
MIN_POINTS = 6  # fewer boundary points than this cannot show a seam's shape
GOOD_POINTS = 12  # a boundary set this large is fully trusted
EDGES_PER_R0 = 2.0  # r0 is at most this many of the child's median edge lengths
MAX_CELL_REACH = 2  # beyond this many cells around, growing the filled cells costs more than it saves
FAR_APART_FRACTION = 0.08  # beyond this r the parts hardly touch: say so


@dataclass
class _PartCloud:
    """A part's vertex positions and KD-tree, and the grid cells (of side ``cell``) its points
    fill: a point more than a cell's reach from every filled cell is far from the part, and is
    turned away before the tree is asked."""

    points: np.ndarray
    tree: cKDTree
    low: np.ndarray
    high: np.ndarray
    keys: np.ndarray
    cell: float
    origin: np.ndarray

    @classmethod
    def of(cls, points: np.ndarray, cell: float, origin: np.ndarray) -> "_PartCloud":
        keys = np.unique(_cell_keys(points, cell, origin))
        return cls(points, cKDTree(points), points.min(axis=0), points.max(axis=0), keys, cell, origin)

    @functools.lru_cache(maxsize=4)
    def grown(self, reach: int) -> np.ndarray:
        """The keys of every cell within ``reach`` cells of a filled one, sorted."""
        steps = np.arange(-reach, reach + 1)
        offsets = (steps[:, None, None] * _KEY_SPAN + steps[None, :, None]) * _KEY_SPAN + steps[None, None, :]
        return np.unique((self.keys[:, None] + offsets.ravel()[None, :]).ravel())

    __hash__ = object.__hash__


_KEY_SPAN = 1 << 20  # cells per axis that a key can tell apart


def _cell_keys(points: np.ndarray, cell: float, origin: np.ndarray) -> np.ndarray:
    cells = np.floor((points - origin) / cell).astype(np.int64) + 1
    return (cells[:, 0] * _KEY_SPAN + cells[:, 1]) * _KEY_SPAN + cells[:, 2]


def extract_joints(figure: Figure, r0_fraction: float = R0_FRACTION) -> Skeleton:
    """Find each part's joint centre and each limb's end point."""
    height = figure.height
    clouds = _Clouds(figure, r0_fraction * height)
    warnings: list[str] = []
    joints: dict[str, Joint] = {}
    for part in figure.parts.values():
        if part.parent is None:
            continue
        # r0 is the smaller of a fraction of the height and two edges of the child's mesh: on a
        # dense mesh a fixed fraction would sweep whole rings of faces, and fingers, into S
        r0 = min(r0_fraction * height, EDGES_PER_R0 * median_edge(figure, part))
        joints[part.name] = _boundary_joint(clouds, part.name, part.parent, part.joint, r0)
        if joints[part.name].radius > FAR_APART_FRACTION * height:
            warnings.append(
                f"{part.name} and {part.parent} do not touch: no vertices within {FAR_APART_FRACTION:.0%} of the "
                f"height; the joint is the mean of the boundary set found with r = {joints[part.name].radius / height:.0%}"
            )
    root = _root_joint(figure, joints, clouds, warnings)
    joints = {root.part: root, **joints}
    sites = [
        Site(part.end_site, part.name, _farthest_point(clouds[part.name].points, joints[part.name].centre))
        for part in figure.parts.values()
        if part.end_site
    ]
    return Skeleton(root=root.centre, joints=joints, sites=sites, warnings=warnings)


class _Clouds(dict):
    """Each part's vertex positions and KD-tree, built when first asked for."""

    def __init__(self, figure: Figure, cell: float):
        super().__init__()
        self.figure = figure
        self.cell = cell
        self.origin = figure.mesh.vertices.min(axis=0) if len(figure.mesh.vertices) else np.zeros(3)

    def __missing__(self, name: str) -> _PartCloud:
        cloud = _PartCloud.of(self.figure.mesh.vertices[self.figure.parts[name].vertices], self.cell, self.origin)
        self[name] = cloud
        return cloud


def median_edge(figure: Figure, part, most: int = 4096) -> float:
    """The median edge length of a part's faces (of up to ``most`` of them, evenly spread)."""
    mesh = figure.mesh
    faces = part.faces[:: max(1, len(part.faces) // most)]
    corners, sizes = mesh.corners(faces)
    here = mesh.corner_vertex[corners]
    after = np.roll(corners, -1)
    after[np.cumsum(sizes) - 1] = corners[np.cumsum(sizes) - sizes]  # each face's last corner joins its first
    lengths = np.linalg.norm(mesh.vertices[here] - mesh.vertices[mesh.corner_vertex[after]], axis=1)
    return float(np.median(lengths)) if len(lengths) else np.inf


def boundary_set(child: _PartCloud, parent: _PartCloud, r0: float) -> tuple[np.ndarray, float]:
    """The points of S, for the smallest r = r0 * 2^k that makes S non-empty, and that r."""
    r = r0
    while True:
        points = np.r_[_near(child, parent, r), _near(parent, child, r)]
        if len(points):
            # a welded seam vertex is in both parts, and an unwelded one has a twin: count each place once
            return _distinct_rows(points), r
        r *= 2


def _near(cloud: _PartCloud, other: _PartCloud, r: float) -> np.ndarray:
    """The points of cloud within r of some point of other."""
    inside = np.all((cloud.points > other.low - r) & (cloud.points < other.high + r), axis=1)
    candidates = cloud.points[inside]
    reach = int(np.ceil(r / other.cell))
    if len(candidates) and reach <= MAX_CELL_REACH:
        grown = other.grown(reach)
        keys = _cell_keys(candidates, other.cell, other.origin)
        at = np.minimum(np.searchsorted(grown, keys), len(grown) - 1)
        candidates = candidates[grown[at] == keys]
    if not len(candidates):
        return candidates
    distance, _ = other.tree.query(candidates, distance_upper_bound=r, workers=-1)
    return candidates[distance < r]


def _distinct_rows(points: np.ndarray) -> np.ndarray:
    """The distinct rows, in the order np.unique gives them, sorted as raw bytes."""
    rows = np.ascontiguousarray(points).view(np.dtype((np.void, points.itemsize * points.shape[1]))).ravel()
    _, first = np.unique(rows, return_index=True)
    return points[np.sort(first)]


def _boundary_joint(clouds: _Clouds, child: str, parent: str, name: str, r0: float) -> Joint:
    points, r = boundary_set(clouds[child], clouds[parent], r0)
    shape, confidence = judge_boundary(points, r, r0)
    return Joint(part=child, name=name, centre=points.mean(axis=0), radius=r, boundary_size=len(points),
                 method="boundary", shape=shape, confidence=confidence)


def judge_boundary(points: np.ndarray, r: float, r0: float) -> tuple[str, float]:
    """How far to trust a boundary set: a seam is a thin ring of many points found at r0.

    A 'ring' is flat (its thinnest spread under a third of its widest), a 'patch' is not, and
    'few' has too few points to tell.  Confidence falls with few points, with every doubling of
    r, and for a patch.
    """
    if len(points) < MIN_POINTS:
        shape = "few"
    else:
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        shape = "ring" if spread[2] < spread[0] / 3 else "patch"
    confidence = min(1.0, len(points) / GOOD_POINTS) * (r0 / r) * {"ring": 1.0, "patch": 0.7, "few": 0.5}[shape]
    return shape, round(float(confidence), 3)


def _root_joint(figure: Figure, joints: dict[str, Joint], clouds: _Clouds, warnings: list[str]) -> Joint:
    """The sacroiliac: where the root part meets the lowest spine part, or the root part's centre."""
    root = next(p for p in figure.parts.values() if p.parent is None)
    spine = [p.name for p in figure.parts.values() if p.parent == root.name and p.spine]
    if spine:
        found = joints[spine[0]]
        return dataclasses.replace(found, part=root.name, name=root.joint, centre=found.centre.copy(),
                                   method=f"boundary with {spine[0]}")
    warnings.append(f"{root.name} has no spine part above it; the root is the centre of {root.name}'s vertices")
    points = clouds[root.name].points
    return Joint(part=root.name, name=root.joint, centre=points.mean(axis=0), radius=0.0,
                 boundary_size=len(points), method="centroid", shape="patch", confidence=0.3)


def _farthest_point(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    return points[np.argmax(np.einsum("ij,ij->i", points - origin, points - origin))].copy()
