"""Stage 4: joint centres by the centre method, and the end points of the limbs.

Joint J links child part C to parent part F.  Its boundary set is
S = {p in C : |p p'| < r for some p' in F} | {p in F : |p p'| < r for some p' in C};
r starts at r0 (a fraction of the figure's height) and doubles until S is not
empty.  The centre is the mean of S.  Nearest-neighbour queries use one
KD-tree per part.

Where the paper leaves room, the choices aim at joints that stay put when the figure is
posed (boundary_set): welded seams give S exactly, a loop of open edges where one part was cut
from the other gives it whole, r0 comes from the surface area rather than the height the posture
gives, and r grows until S has a few points.  Where parts are not joined, a part marked with a
centre_from in poser-parts.tsv takes its centre from the parts' shapes instead (_centre_from), as
does a shoulder or hip whose welded seam was cut beside the joint (_cut_beside_ball):
the upper arm and the thigh from their own near ends (limb_end_centre), the knee and the elbow
from the tips of the two bones (hinge_centre), all of which move with the parts however the
figure is posed; the wrist, the ankle, the chest and the head from the centroid of the parent's
cross-section at the seam (section_centre), which the density of S's vertices does not pull;
the toes from the top of their seams (dorsal_centre).
A limb's axis, for all of these, is its centre line (centre_line): the line through the middles of
its own cross-sections, which neither where its vertices crowd nor how they are spaced can tilt.
A bone that comes out longer than a human's (limb-proportions.tsv) is cut back, its top joint
moved down it (within_proportions).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from . import tables
from .kinematics import UP, least_turn
from .model import Figure, Joint, Site, Skeleton

R0_FRACTION = 0.01  # r0 as a fraction of the figure's height (standing_height)
HEIGHT_PER_ROOT_AREA = 1.15  # a standing figure's height over the square root of its surface area
MIN_POINTS = 6  # fewer boundary points than this cannot show a seam's shape
GOOD_POINTS = 12  # a boundary set this large is fully trusted
# r doubles until S holds this many distinct points, where the literal method stops at the first
# point: on a coarse mesh a handful of points makes the centre jump as the posture changes
ENOUGH_POINTS = 10
EDGES_PER_R0 = 2.0  # r0 is at most this many of the child's median edge lengths
MAX_CELL_REACH = 2  # beyond this many cells around, growing the filled cells costs more than it saves
WELD_TOLERANCE = 1e-6  # vertices of two parts this fraction of r0 apart are one welded vertex
RIM_REACH = 1  # a loop of open edges is a seam when it lies as near the other part as S does
END_DEPTH = 2.0  # a limb's end: the points this many of its radii from its tip
SECTION_REACH = 2.0  # a cross-section's outline counts this many times S's own extent from its middle
# a hip's centre lies this many of the thigh's radii below its top (bench/accuracy.py: at 0.7 Hyun's
# hips come 2.58 % of the height from the authored ones and Ru's median to 0.58; at 0.9 the pooled
# mean goes from 0.713 to 0.723 %)
AXIS_DEPTH = 0.8
BALL_SOURCES = ("sphere", "socket", "axis")  # centre_from values of ball joints, whose centres lie at their limb's axis
# a shoulder's centre lies this many of the upper arm's radii off the arm's centre line, toward its
# socket (bench/accuracy.py: the authored ones lie 0.05-1.10 radii toward the body; at 0.2 or 0.3 no
# joint gets worse by more than 0.1 point of the height, and at 0.4 Ga's shoulders go from 0.58 to
# 0.80 %)
SOCKET_SIDE = 0.3
# a welded seam's middle this many of the limb's radii off its axis (centre_line) was cut beside
# the ball joint (bench/accuracy.py: MakeHuman's shoulders and hips 0.27-0.87, the generated
# figures' at most 0.12)
OFF_AXIS = 0.2
# a toe's joint: the middle of its seam's points in this top fraction of the seam's depth toward the
# ankle (bench/accuracy.py: a pooled mean of 0.72 % at 0.3, 0.73-0.75 % at 0.2-0.5)
DORSAL_BAND = 0.3
# the joint above a toe less than this far (radians) off the toe's axis shows no top to go by
# (the Korean figures' ankles: 29-75 degrees)
FLAT_ABOVE = np.radians(10)
FAR_APART_FRACTION = 0.08  # beyond this r the parts hardly touch: say so
# cross-sections along a limb through whose middles its centre line runs (bench/accuracy.py: a
# pooled mean of 0.713 % with 29, 0.715 with 10, 0.713 with 59)
CENTRE_LINE_SECTIONS = 29
# a limb's rounded ends, this many of its radii deep, are left out of its centre line: there its
# sections shrink to the tip (bench/accuracy.py: pooled means of 0.712-0.714 % at 0.5-1.5)
CAP_DEPTH = 0.5

Line = tuple[np.ndarray, np.ndarray]  # a point on a line, and its unit direction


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
    height = standing_height(figure)
    clouds = _Clouds(figure, r0_fraction * height)
    warnings: list[str] = []
    joints: dict[str, Joint] = {}
    for part in figure.parts.values():
        if part.parent is None:
            continue
        r0 = seam_r0(figure, part, height, r0_fraction)
        # the parent's joint, found before its children's; the root's is found last, and no part needs it
        above = joints[part.parent].centre if part.parent in joints else None
        joints[part.name] = _boundary_joint(clouds, part.name, part.parent, part.joint, r0, above)
        if joints[part.name].radius > FAR_APART_FRACTION * height:
            warnings.append(
                f"{part.name} and {part.parent} do not touch: no vertices within {FAR_APART_FRACTION:.0%} of the "
                f"height; the joint is the mean of the boundary set found with r = {joints[part.name].radius / height:.0%}"
            )
    joints = within_proportions(joints)
    root = _root_joint(figure, joints, warnings)
    joints = {root.part: root, **joints}
    sites = [
        Site(part.end_site, part.name, _farthest_point(figure.mesh.vertices[part.vertices], joints[part.name].centre))
        for part in figure.parts.values()
        if part.end_site
    ]
    return Skeleton(root=root.centre, joints=joints, sites=sites, warnings=warnings)


class _Clouds(dict):
    """Each part's vertex positions and KD-tree, built when first asked for, and its open edges'
    loops and its centre line, each worked out once."""

    def __init__(self, figure: Figure, cell: float):
        super().__init__()
        self.figure = figure
        self.cell = cell
        self.origin = figure.mesh.vertices.min(axis=0) if len(figure.mesh.vertices) else np.zeros(3)
        # kept here, not in a cache on the class, which would keep every figure's clouds alive
        self._loops: dict[str, list[np.ndarray]] = {}
        self._lines: dict[str, Line] = {}

    def __missing__(self, name: str) -> _PartCloud:
        cloud = _PartCloud.of(self.figure.mesh.vertices[self.figure.parts[name].vertices], self.cell, self.origin)
        self[name] = cloud
        return cloud

    def loops(self, name: str) -> list[np.ndarray]:
        """The positions of each loop of the part's open edges."""
        if name not in self._loops:
            rims = rim_loops(self.figure, self.figure.parts[name])
            self._loops[name] = [self.figure.mesh.vertices[loop] for loop in rims]
        return self._loops[name]

    def line(self, name: str) -> Line:
        """The part's centre line, as a point on it and its direction."""
        if name not in self._lines:
            mesh = self.figure.mesh
            self._lines[name] = centre_line(mesh.vertices, mesh.triangles(self.figure.parts[name].faces), self[name].points)
        return self._lines[name]


def seam_r0(figure: Figure, part, height: float, r0_fraction: float = R0_FRACTION) -> float:
    """The r that the search for part's seam with its parent starts from.

    The smaller of a fraction of the (standing) height and two edges of the part's mesh: on a
    dense mesh a fixed fraction would sweep whole rings of faces, and fingers, into S.
    """
    return min(r0_fraction * height, EDGES_PER_R0 * median_edge(figure, part))


def rim_edges(figure: Figure, part) -> np.ndarray:
    """The part's open edges (E x 2 vertex indices): edges that exactly one of its faces uses."""
    mesh = figure.mesh
    corners, sizes = mesh.corners(part.faces)
    here = mesh.corner_vertex[corners].astype(np.int64)
    after = np.roll(here, -1)
    ends = np.cumsum(sizes)
    after[ends - 1] = here[ends - sizes]  # each face's last corner joins its first
    edges = np.sort(np.c_[here, after], axis=1)
    keys, counts = np.unique(edges[:, 0] * len(mesh.vertices) + edges[:, 1], return_counts=True)
    single = keys[counts == 1]
    return np.c_[single // len(mesh.vertices), single % len(mesh.vertices)]


def rim_loops(figure: Figure, part) -> list[np.ndarray]:
    """The part's open edges joined into loops (each the vertex indices of one connected run):
    where a part was cut from its neighbours, each cut leaves one loop."""
    edges = rim_edges(figure, part)
    if not len(edges):
        return []
    vertices, ends = np.unique(edges, return_inverse=True)
    ends = ends.reshape(-1, 2)
    graph = coo_matrix((np.ones(len(ends)), (ends[:, 0], ends[:, 1])), shape=(len(vertices),) * 2)
    count, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    return np.split(vertices[order], np.cumsum(np.bincount(labels, minlength=count))[:-1])


def standing_height(figure: Figure, most: int = 200_000) -> float:
    """The figure's height judged from its surface area, which posing does not change: a figure
    sitting or with raised arms gets the r0 it would get standing (from up to ``most`` faces)."""
    mesh = figure.mesh
    step = max(1, mesh.face_count // most)
    a, b, c = mesh.vertices[mesh.triangles(np.arange(0, mesh.face_count, step))].transpose(1, 0, 2)
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum() * step
    return HEIGHT_PER_ROOT_AREA * float(np.sqrt(area)) if area > 0 else figure.height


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


def boundary_set(child: _PartCloud, parent: _PartCloud, r0: float, child_loops: list[np.ndarray] = (),
                 parent_loops: list[np.ndarray] = ()) -> tuple[np.ndarray, float, bool]:
    """The points of S, for the smallest r = r0 * 2^k that makes S non-empty, that r, and whether
    coincident vertices close the seam.

    Where the seam can be told by the mesh alone, S keeps to it, so that posing a figure cannot
    change its joints: a seam closed by coincident vertices gives them (the limit of S as r
    shrinks; a welded seam, whose parts share the vertices, _boundary_joint reads from the faces
    before any search), and otherwise S is the loop of open edges where one part was cut from the
    other (seam_loops).  A limb posed into the body (a thigh raised against the belly) then adds
    no contacts to S.  Only when neither finds a seam does S take any vertex within r.
    """
    shared = _distinct_rows(_near(child, parent, r0 * WELD_TOLERANCE))
    if len(shared) >= MIN_POINTS:
        return shared, r0, True
    anywhere = _growing(lambda r: np.r_[_near(child, parent, r), _near(parent, child, r)], r0,
                        FAR_APART_FRACTION / R0_FRACTION * r0, ENOUGH_POINTS)
    reach = RIM_REACH * anywhere[1]
    loops = seam_loops(child_loops, parent, reach) + seam_loops(parent_loops, child, reach)
    if loops:
        points = _distinct_rows(np.concatenate(loops))
        if len(points) >= MIN_POINTS:
            return points, anywhere[1], False
    return *anywhere, False


def seam_loops(loops: list[np.ndarray], other: _PartCloud, reach: float) -> list[np.ndarray]:
    """Of a part's loops of open edges, the one nearest the other part, if it lies within reach.

    A whole loop, not the points of it that happen to lie near the other part: its centre is
    the centre of the cut, where a part of the loop would pull the centre to one side."""
    if not loops:
        return []
    distances = [float(np.median(other.tree.query(loop, workers=-1)[0])) for loop in loops]
    best = int(np.argmin(distances))
    return [loops[best]] if distances[best] <= reach else []


def _growing(find, r0: float, largest: float = np.inf, enough: int = 1) -> tuple[np.ndarray, float]:
    """find(r) for r = r0, 2 r0, 4 r0 ... until it finds enough points; past largest, any point
    will do."""
    r = r0
    while True:
        # a welded seam vertex is in both parts, and an unwelded one has a twin: count each place once
        points = _distinct_rows(find(r))
        if len(points) >= enough or (r > largest and len(points)):
            return points, r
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


def welded_vertices(figure: Figure, child: str, parent: str) -> np.ndarray:
    """The vertices that the faces of both parts use, sorted."""
    return np.intersect1d(figure.parts[child].vertices, figure.parts[parent].vertices, assume_unique=True)


def _distinct_rows(points: np.ndarray) -> np.ndarray:
    """The distinct rows, in the order np.unique gives them, sorted as raw bytes."""
    rows = np.ascontiguousarray(points).view(np.dtype((np.void, points.itemsize * points.shape[1]))).ravel()
    _, first = np.unique(rows, return_index=True)
    return points[np.sort(first)]


def _boundary_joint(clouds: _Clouds, child: str, parent: str, name: str, r0: float,
                    above: np.ndarray | None = None) -> Joint:
    # a welded seam is told by the faces alone, and its S is the vertices both parts share: no
    # search, and no KD-tree, is needed
    points, r = _distinct_rows(clouds.figure.mesh.vertices[welded_vertices(clouds.figure, child, parent)]), r0
    closed = len(points) >= MIN_POINTS
    if not closed:
        points, r, closed = boundary_set(clouds[child], clouds[parent], r0, clouds.loops(child), clouds.loops(parent))
    shape, confidence = judge_boundary(points, r, r0)
    centre, method = points.mean(axis=0), "welded" if closed else "boundary"
    how = clouds.figure.parts[child].centre_from
    if how != "seam" and (not closed or _cut_beside_ball(clouds, child, points, how)):
        found = _centre_from(clouds, child, parent, points, how, above)
        if found is not None:
            centre, method = found, how
    return Joint(part=child, name=name, centre=centre, radius=r, boundary_size=len(points),
                 method=method, shape=shape, confidence=confidence, boundary=points)


def _cut_beside_ball(clouds: _Clouds, child: str, seam: np.ndarray, how: str) -> bool:
    """Whether a closed seam passes beside the limb's ball joint rather than through it.  The
    joint lies on the bone, along the limb's axis; a seam whose middle lies off the axis (cut over
    the deltoid's cap, or along the buttock's crease) is not where the limb turns."""
    if how not in BALL_SOURCES:
        return False
    middle = seam.mean(axis=0)
    return off_axis(clouds[child].points, _near_end(clouds, child, middle), middle, clouds.line(child)) > OFF_AXIS


def _centre_from(clouds: _Clouds, child: str, parent: str, seam: np.ndarray, how: str,
                 above: np.ndarray | None = None) -> np.ndarray | None:
    """The joint's centre as the part's centre_from (poser-parts.tsv) has it, from the seam S, the
    two parts' geometry and the parent's own joint (above); None when these give none."""
    middle = seam.mean(axis=0)
    if how == "dorsal":
        return None if above is None else dorsal_centre(seam, clouds[child].points, above, clouds.line(child))
    if how == "ends":
        return hinge_centre(clouds[parent].points, clouds[child].points, _near_end(clouds, child, middle),
                            (clouds.line(parent), clouds.line(child)))
    if how == "section":
        mesh = clouds.figure.mesh
        across = clouds[child].points.mean(axis=0) - clouds[parent].points.mean(axis=0)
        reach = SECTION_REACH * float(np.linalg.norm(seam - middle, axis=1).max())
        return section_centre(mesh.vertices, mesh.triangles(clouds.figure.parts[parent].faces), middle, across, reach)
    near = _near_end(clouds, child, middle)
    if how == "socket":
        return socket_centre(clouds[child].points, near, clouds.line(child),
                             clouds[clouds.figure.root.name].points.mean(axis=0))
    return limb_end_centre(clouds[child].points, near, how, clouds.line(child))


def section_centre(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                   reach: float = np.inf) -> np.ndarray | None:
    """The centroid of the mesh's cross-section by the plane through origin square to normal,
    from its outline within reach of origin: the centre of the area it bounds, which neither where
    the mesh's vertices crowd nor a long thin fold of the outline pulls.  None when the plane
    misses the mesh there, or when normal gives no plane (parts that share their middle)."""
    return outline_centre(section_outline(vertices, triangles, origin, normal, reach))


def outline_centre(segments: np.ndarray) -> np.ndarray | None:
    """The centre of the area a cross-section's outline (k x 2 x 3 segments) bounds; None when
    it has no length."""
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    if not lengths.sum() > 0:
        return None
    middle = lengths @ segments.mean(axis=1) / lengths.sum()
    # a limb's or a trunk's section is star-shaped about its outline's middle, so the triangles
    # fanned from it over the outline cover the section once, whichever way each edge runs
    areas = np.linalg.norm(np.cross(segments[:, 0] - middle, segments[:, 1] - middle), axis=1)
    if not areas.sum() > 0:
        return middle
    return areas @ ((middle + segments[:, 0] + segments[:, 1]) / 3) / areas.sum()


def section_outline(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray, normal: np.ndarray,
                    reach: float = np.inf) -> np.ndarray:
    """The segments (k x 2 x 3) where the plane through origin square to normal cuts the
    triangles, those whose middles lie within reach of origin; none when normal gives no plane."""
    length = float(np.linalg.norm(normal))
    if not length > 0:
        return np.empty((0, 2, 3))
    segments, _ = _plane_cut(vertices, triangles, origin, normal / length)
    return segments[np.linalg.norm(segments.mean(axis=1) - origin, axis=1) <= reach]


def _plane_cut(vertices: np.ndarray, triangles: np.ndarray, origin: np.ndarray,
               normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The segments (k x 2 x 3) where the plane through origin square to the unit normal cuts
    the triangles, and for each segment's two ends the mesh edge it lies on (k x 2 x 2, the edge's
    vertex indices in order)."""
    corners = (vertices[triangles] - origin) @ normal
    above = corners > 0
    start, end = np.array([0, 1, 2]), np.array([1, 2, 0])  # a triangle's three edges
    crossing = above[:, start] != above[:, end]
    cut = crossing.sum(axis=1) == 2
    a, b = triangles[cut][:, start], triangles[cut][:, end]
    ha, hb = corners[cut][:, start], corners[cut][:, end]
    with np.errstate(divide="ignore", invalid="ignore"):  # edges the plane misses may lie in it
        points = vertices[a] + (vertices[b] - vertices[a]) * (ha / (ha - hb))[..., None]
    crossed = crossing[cut]
    edges = np.sort(np.stack([a, b], axis=-1), axis=-1)[crossed]
    return points[crossed].reshape(-1, 2, 3), edges.reshape(-1, 2, 2)


def centre_line(vertices: np.ndarray, triangles: np.ndarray, points: np.ndarray) -> Line:
    """A limb's centre line, as its middle and its unit direction, from its surface (triangles
    into vertices) and its points: the line through the area centres of the limb's cross-sections
    square to its principal axis, between its rounded ends (CAP_DEPTH), of those that its own
    surface closes.

    A bone runs through the middle of its limb's sections.  The principal axis of the points leans
    toward where they crowd (a knee's folds, a buttock's curve) and is turned by how they are
    spaced; the sections' centres are not.  A section that meets an open edge (a welded seam, a
    cut the limb does not close) is partial and is left out.  The principal axis when fewer than
    three sections are closed.
    """
    middle, axis, along, radius = _limb_axis(points, points.mean(axis=0))
    cap = CAP_DEPTH * radius
    if not along.max() - along.min() > 2 * cap:
        return middle, axis
    # each plane need only look at the triangles that reach across its depth (and, lest rounding
    # drop one of an edge's two faces, at those that all but reach it)
    depths = (vertices[triangles] - middle) @ axis
    nearest, farthest = depths.min(axis=1), depths.max(axis=1)
    slack = 1e-9 * float(along.max() - along.min())
    centres = []
    for depth in np.linspace(along.min() + cap, along.max() - cap, CENTRE_LINE_SECTIONS):
        across = triangles[(nearest <= depth + slack) & (farthest >= depth - slack)]
        segments, edges = _plane_cut(vertices, across, middle + depth * axis, axis)
        # on a closed section every edge the plane crosses is crossed by both faces that share it
        _, faces_crossing = np.unique(edges.reshape(-1, 2), axis=0, return_counts=True)
        centre = outline_centre(segments) if len(segments) and np.all(faces_crossing == 2) else None
        if centre is not None:
            centres.append(centre)
    if len(centres) < 3:
        return middle, axis
    centres = np.array(centres)
    middle = centres.mean(axis=0)
    return middle, np.linalg.svd(centres - middle, full_matrices=False)[2][0]


def dorsal_centre(seam: np.ndarray, points: np.ndarray, above: np.ndarray,
                  line: Line | None = None) -> np.ndarray | None:
    """The middle of the seam's dorsal band: its points within DORSAL_BAND of its depth from its
    top, the side toward the parent's joint (above: the ankle, where the toe hangs from the foot)
    square to the part's axis (the toe's length).

    The metatarsal heads ride above the sole's fat pad, so a toe turns about a centre near the
    top of the foot, not in the middle of the cut.  Both the ankle and the toe's axis move with
    the foot, so a posed foot gives the centre the standing one does.  None when the joint above
    lies within FLAT_ABOVE of the toe's axis and shows no top.  The axis is the toe's centre line
    when ``line`` gives it (centre_line), else its points' principal axis.
    """
    middle = seam.mean(axis=0)
    _, axis, _ = _principal_axis(points, middle, line)
    toward = above - middle
    up = toward - (toward @ axis) * axis
    length = float(np.linalg.norm(up))
    if not length > np.sin(FLAT_ABOVE) * float(np.linalg.norm(toward)):
        return None
    depth = (seam - middle) @ (up / length)
    return seam[depth >= depth.max() - DORSAL_BAND * np.ptp(depth)].mean(axis=0)


def _near_end(clouds: _Clouds, child: str, seam: np.ndarray) -> np.ndarray:
    """A point beyond the part's near end: away from the parts it carries, which hang from its
    far end in any posture, or else toward its seam."""
    below = clouds.figure.children(child)
    if not below:
        return seam
    middle = clouds[child].points.mean(axis=0)
    return 2 * middle - np.mean([clouds[name].points.mean(axis=0) for name in below], axis=0)


def limb_end_centre(points: np.ndarray, near: np.ndarray, how: str,
                    line: Line | None = None) -> np.ndarray | None:
    """The centre of a limb's end nearer ``near``, from the limb alone: 'sphere', the centre of
    the sphere that best fits the points within END_DEPTH of the limb's radii from that end; 'axis',
    the point on the limb's axis AXIS_DEPTH radii in from the end.  The axis is ``line`` (the
    limb's centre line) when given, else the points' principal axis.

    The head of a long bone turns in its socket about a centre inside the limb, not on the seam.
    Taken from the limb alone, the centre moves with the limb: a posed limb gives the centre the
    unposed one does, where the seam between parts that are not joined shifts as they turn
    against each other.  None when the points fix no sphere.
    """
    middle, axis, along, radius = _limb_axis(points, near, line)
    if how == "axis":
        return middle + (along.max() - AXIS_DEPTH * radius) * axis
    return _end_ball(points, along, radius)


def _end_ball(points: np.ndarray, along: np.ndarray, radius: float) -> np.ndarray | None:
    """The centre of the sphere that best fits the points within END_DEPTH radii of the far end of
    ``along`` (how far along the limb's axis each point lies), or None."""
    end = points[along > along.max() - END_DEPTH * radius]
    centre = fitted_sphere(end)
    # a flat end fits a sphere far beyond the limb: no ball to go by
    if centre is None or np.linalg.norm(centre - end.mean(axis=0)) > END_DEPTH * radius:
        return None
    return centre


def socket_centre(points: np.ndarray, near: np.ndarray, line: Line | None, midline: np.ndarray) -> np.ndarray | None:
    """A shoulder's centre: as deep in the upper arm as the centre of the sphere fitted to its end
    (limb_end_centre 'sphere'), on its centre line, and SOCKET_SIDE of its radii off that line
    toward the socket; None when the end fixes no sphere.

    The humerus's head sits on the body's side of its shaft, facing the glenoid, and authors put
    the shoulder's centre on that side too.  Which side that is turns with the arm.  Held out level,
    away from the body's ``midline``, the socket lies below the arm; the least turn from there to
    the arm's direction carries it along, so that the socket lies toward the body with the arm
    hanging and away from it with the arm overhead.  The least turn from level is defined for
    every direction but straight into the chest, which the arm cannot take; from hanging it would
    fail with the arm overhead.  The sphere's own offset from the line is left out: it follows the
    shape of the end's cap, not the bone.
    """
    middle, axis, along, radius = _limb_axis(points, near, line)
    ball = _end_ball(points, along, radius)
    if ball is None:
        return None
    on_line = middle + ((ball - middle) @ axis) * axis
    outward = ball - midline
    outward -= (outward @ UP) * UP
    level = float(np.linalg.norm(outward))
    if not level > 0:  # above the midline: no side to go by
        return on_line
    # the turn keeps the socket's side square to the arm, as -UP is square to level
    return on_line + SOCKET_SIDE * radius * (least_turn(outward / level, -axis) @ -UP)


def off_axis(points: np.ndarray, near: np.ndarray, point: np.ndarray, line: Line | None = None) -> float:
    """How far point lies from the limb's axis (``line``, else its principal axis), in the limb's radii."""
    middle, axis, _, radius = _limb_axis(points, near, line)
    offset = point - middle
    return float(np.linalg.norm(offset - (offset @ axis) * axis)) / radius


def _limb_axis(points: np.ndarray, near: np.ndarray,
               line: Line | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """_principal_axis, and the limb's radius: the median distance of its points from the axis."""
    middle, axis, along = _principal_axis(points, near, line)
    return middle, axis, along, float(np.median(np.linalg.norm(points - middle - np.outer(along, axis), axis=1)))


def hinge_centre(parent: np.ndarray, child: np.ndarray, child_near: np.ndarray,
                 lines: tuple[Line | None, Line | None] = (None, None)) -> np.ndarray:
    """The hinge between two long bones (thigh and shin, upper arm and forearm), from the tips of
    their principal axes where they meet.

    Straight, each bone ends about as far beyond the hinge as the other begins before it, whether
    they overlap or leave a gap, so the hinge is the middle of the two tips.  Bent by R (the turn
    from the parent's axis to the child's), the child's tip b, which lay as far beyond the hinge c
    as the parent's tip a lies before it, has turned about c: b = c + R (c - a), so
    (I + R) c = b + R a, which is the middle of the tips again when straight.  ``lines`` gives the
    bones' centre lines, where known, for their principal axes.
    """
    (a, toward_child), (b, toward_parent) = (_axis_tip(parent, child.mean(axis=0), lines[0]),
                                             _axis_tip(child, child_near, lines[1]))
    turn = least_turn(toward_child, -toward_parent)
    return np.linalg.lstsq(np.eye(3) + turn, b + turn @ a, rcond=None)[0]


def _axis_tip(points: np.ndarray, toward: np.ndarray, line: Line | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Where the part's axis leaves it at the end nearer ``toward`` (as far along the axis as the
    part's farthest point goes), and the axis's unit direction toward that end."""
    middle, axis, along = _principal_axis(points, toward, line)
    return middle + along.max() * axis, axis


def _principal_axis(points: np.ndarray, toward: np.ndarray,
                    line: Line | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points' middle, their principal axis (unit, turned toward ``toward``) and how far
    along it each point lies from the middle; or the same for ``line``, a middle and a direction
    given instead."""
    if line is not None:
        middle, axis = line
    else:
        middle = points.mean(axis=0)
        axis = np.linalg.svd(points - middle, full_matrices=False)[2][0]
    if np.dot(toward - middle, axis) < 0:
        axis = -axis
    return middle, axis, (points - middle) @ axis


def within_proportions(joints: dict[str, Joint]) -> dict[str, Joint]:
    """The joints, with each bone that limb-proportions.tsv bounds cut back to its longest: the
    joint at its top slides down the bone toward the next joint.  A centre found from a part's
    shape lies too high when the part reaches up into its parent (a thigh cut high into the
    buttock); a joint on a welded seam is where the mesh has it and stays.  The joint's method
    records the cut, for -v and --report."""
    bounded = dict(joints)
    for rule in tables.limb_proportions():
        names = (rule.part, rule.next, rule.than, rule.than_next)
        found = joints.get(rule.part)
        if not all(name in joints for name in names) or found.method == "welded":
            continue
        top, below, than, than_next = (joints[name].centre for name in names)
        bone, other = float(np.linalg.norm(top - below)), float(np.linalg.norm(than - than_next))
        if bone <= rule.longest * other or other <= 0:  # a bone of no length measures nothing
            continue
        bounded[rule.part] = dataclasses.replace(found, centre=below + (top - below) * (rule.longest * other / bone),
                                                 method=f"{found.method} cut to {rule.longest:g} x {rule.than}")
    return bounded


def fitted_sphere(points: np.ndarray) -> np.ndarray | None:
    """The centre of the least-squares sphere through the points (|p - c|^2 = R^2 is linear in c
    and R^2 - |c|^2), or None when they fix none."""
    if len(points) < 4:
        return None
    offset = points.mean(axis=0)
    local = points - offset
    design = np.c_[2 * local, np.ones(len(local))]
    solution, _, rank, _ = np.linalg.lstsq(design, np.einsum("ij,ij->i", local, local), rcond=None)
    return solution[:3] + offset if rank == 4 else None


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


def _root_joint(figure: Figure, joints: dict[str, Joint], warnings: list[str]) -> Joint:
    """The sacroiliac: where the root part meets the lowest spine part, or the root part's centre."""
    root = figure.root
    spine = [p.name for p in figure.parts.values() if p.parent == root.name and p.spine]
    if spine:
        found = joints[spine[0]]
        return dataclasses.replace(found, part=root.name, name=root.joint, centre=found.centre.copy(),
                                   method=f"{found.method} with {spine[0]}")
    warnings.append(f"{root.name} has no spine part above it; the root is the centre of {root.name}'s vertices")
    points = figure.mesh.vertices[root.vertices]
    return Joint(part=root.name, name=root.joint, centre=points.mean(axis=0), radius=0.0,
                 boundary_size=len(points), method="centroid", shape="patch", confidence=0.3)


def _farthest_point(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    return points[np.argmax(np.einsum("ij,ij->i", points - origin, points - origin))].copy()
