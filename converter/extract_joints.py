"""Joint centres by the centre method, and the end points of the limbs.

A joint's centre is the mean of its seam's boundary set S, or, where the part's centre_from
(poser-parts.tsv) says so, comes from the parts' shapes; bench/ACCURACY.md gives each rule's reasons.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import tables
from .constants import tol
from .geometry import (Line, PointCloud, axis_tip, checked_section, distinct_rows, edge_loops, farthest_point,
                       fitted_centre_line, fitted_sphere, largest_gap, limb_axis, median_edge, off_axis, open_edges,
                       principal_axis, section_outline, surface_area)
from .kinematics import UP, least_turn
from .model import Figure, Joint, Part, Site, Skeleton


@dataclass(frozen=True)
class JointRules:
    """The tuning of the joints' method; bench/ACCURACY.md records why each value is what it is."""

    r0_fraction: float = 0.01  # r0 as a fraction of the figure's height (standing_height)
    height_per_root_area: float = 1.15  # a standing figure's height over the square root of its surface area
    edges_per_r0: float = 2.0  # r0 is at most this many of the child's median edge lengths
    min_points: int = 6  # fewer boundary points than this cannot show a seam's shape
    good_points: int = 12  # a boundary set this large is fully trusted
    enough_points: int = 10  # r doubles until S holds this many distinct points
    widest_search: float = 8.0  # past r = this many r0, S takes whatever points it finds
    far_apart_fraction: float = 0.08  # beyond this r, as a fraction of the height, the parts hardly touch: say so
    max_cell_reach: int = 2  # beyond this many cells around, growing the filled cells costs more than it saves
    rim_reach: float = 1  # a loop of open edges is a seam when it lies this many times as near the other part as S
    ring_flatness: float = 3  # S is a ring when its thinnest spread is under its widest over this
    ring_trust: float = 1.0  # the confidence a ring keeps
    patch_trust: float = 0.7  # the confidence a patch keeps
    few_trust: float = 0.5  # the confidence a set of too few points keeps
    centroid_trust: float = 0.3  # the confidence of a root joint put at its part's centre, with no spine above
    off_axis: float = 0.2  # a welded seam's middle this many limb radii off its axis was cut beside the ball joint
    end_depth: float = 2.0  # a limb's end: its points this many of its radii from its tip
    axis_depth: float = 0.7  # an 'axis' centre (the hip) lies this many of the limb's radii in from its end
    socket_side: float = 0.4  # a shoulder's centre lies this many upper arm radii off its axis, toward the socket
    section_reach: float = 2.0  # a cross-section's outline counts this many times S's own extent from its middle
    dorsal_band: float = 0.3  # a toe's joint: the middle of its seam's points in this top fraction of its depth
    flat_above: float = float(np.radians(10))  # a joint above a toe this near (radians) the toe's axis shows no top
    centre_line_sections: int = 29  # cross-sections along a limb through whose middles its centre line runs
    cap_depth: float = 0.5  # a limb's rounded ends, this many of its radii deep, are left out of its centre line
    bound_limbs: bool = True  # cut back bones longer than limb-proportions.tsv allows
    arc_gap: float = float(np.radians(120))  # a loose seam's S leaving more of its ring empty than this touches on one side only


DEFAULT_RULES = JointRules()
BALL_SOURCES = ("sphere", "socket", "axis")  # centre_from values of ball joints, whose centres lie on their limb's axis
WELD_TOLERANCE = tol.weld  # vertices of two parts this fraction of r0 apart are one welded vertex
AREA_FACES = 200_000  # standing_height measures the area of up to this many faces, evenly spread
CONFIDENCE_DIGITS = 3  # a joint's confidence is rounded to this many decimals
SEAM_WHY = {"welded": "the vertices both parts use", "loop": "the loop of open edges where the parts were cut",
            "near": "the points within r of the other part"}  # a seam's centre, by the kind of seam


def extract_joints(figure: Figure, r0_fraction: float | None = None, rules: JointRules = DEFAULT_RULES) -> Skeleton:
    """Each part's joint centre and each limb's end point, by ``rules`` (with ``r0_fraction`` in
    place of theirs, where given)."""
    if r0_fraction is not None:
        rules = dataclasses.replace(rules, r0_fraction=r0_fraction)
    height = standing_height(figure, rules)
    clouds = _Clouds(figure, height, rules)
    warnings: list[str] = []
    joints: dict[str, Joint] = {}
    for part in figure.parts.values():
        if part.parent is None:
            continue
        # the parent's joint, found before its children's; the root's is found last, and no part needs it
        above = joints[part.parent].centre if part.parent in joints else None
        joints[part.name] = _boundary_joint(clouds, part.name, part.parent, part.joint, above)
        if joints[part.name].radius > rules.far_apart_fraction * height:
            warnings.append(
                f"{part.name} and {part.parent} do not touch: no vertices within {rules.far_apart_fraction:.0%} of the "
                f"height; the joint is the mean of the boundary set found with r = {joints[part.name].radius / height:.0%}"
            )
    if rules.bound_limbs:
        joints = within_proportions(joints)
    root = _root_joint(figure, joints, warnings, rules)
    joints = {root.part: root, **joints}
    sites = [
        Site(part.end_site, part.name, farthest_point(figure.mesh.vertices[part.vertices], joints[part.name].centre))
        for part in figure.parts.values()
        if part.end_site
    ]
    return Skeleton(root=root.centre, joints=joints, sites=sites, warnings=warnings)


class _Clouds(dict):
    """Each part's point cloud, and its open edges' loops and its centre line, each worked out
    once, for one figure and its rules."""

    def __init__(self, figure: Figure, height: float, rules: JointRules = DEFAULT_RULES):
        super().__init__()
        self.figure = figure
        self.height = height
        self.cell = rules.r0_fraction * height
        self.rules = rules
        self.origin = figure.mesh.vertices.min(axis=0) if len(figure.mesh.vertices) else np.zeros(3)
        # kept here, not in a cache on the class, which would keep every figure's clouds alive
        self._loops: dict[str, list[np.ndarray]] = {}
        self._lines: dict[str, tuple[Line, int]] = {}
        self._seams: dict[str, tuple[np.ndarray, float, str, float]] = {}

    def seam(self, name: str) -> tuple[np.ndarray, float, str, float]:
        """The points of the part's seam with its parent, the r that found them, the kind of
        seam ('welded', 'loop' or 'near') and the r0 the search started from."""
        if name not in self._seams:
            part, rules = self.figure.parts[name], self.rules
            r0 = seam_r0(self.figure, part, self.height, rules)
            # a welded seam is told by the faces alone: no search, and no KD-tree, is needed
            points = distinct_rows(self.figure.mesh.vertices[welded_vertices(self.figure, name, part.parent)])
            found = (points, r0, "welded")
            if len(points) < rules.min_points:
                found = seam_search(self[name], self[part.parent], r0, self.loops(name), self.loops(part.parent), rules)
            self._seams[name] = (*found, r0)
        return self._seams[name]

    def __missing__(self, name: str) -> PointCloud:
        cloud = PointCloud.of(self.figure.mesh.vertices[self.figure.parts[name].vertices], self.cell, self.origin)
        self[name] = cloud
        return cloud

    def loops(self, name: str) -> list[np.ndarray]:
        """The positions of each loop of the part's open edges."""
        if name not in self._loops:
            mesh = self.figure.mesh
            rims = edge_loops(open_edges(*mesh.polygons(self.figure.parts[name].faces), len(mesh.vertices)))
            self._loops[name] = [mesh.vertices[loop] for loop in rims]
        return self._loops[name]

    def line(self, name: str) -> Line:
        """The part's centre line, as a point on it and its direction."""
        if name not in self._lines:
            mesh, rules = self.figure.mesh, self.rules
            self._lines[name] = fitted_centre_line(mesh.vertices, mesh.triangles(self.figure.parts[name].faces),
                                                   self[name].points, rules.cap_depth, rules.centre_line_sections)
        return self._lines[name][0]

    def fitted(self, name: str) -> bool:
        """Whether the part's centre line runs through its closed sections, not its principal axis."""
        self.line(name)
        return self._lines[name][1] > 0


def seam_r0(figure: Figure, part: Part, height: float, rules: JointRules = DEFAULT_RULES) -> float:
    """The r that the search for part's seam with its parent starts from: the smaller of a
    fraction of the (standing) height and a few of the part's edges."""
    mesh = figure.mesh
    return min(rules.r0_fraction * height, rules.edges_per_r0 * median_edge(mesh.vertices, *mesh.polygons(part.faces)))


def standing_height(figure: Figure, rules: JointRules = DEFAULT_RULES, most: int = AREA_FACES) -> float:
    """The figure's height judged from its surface area (of up to ``most`` faces), which posing
    does not change; its bounding height when it has no area."""
    mesh = figure.mesh
    step = max(1, mesh.face_count // most)
    area = surface_area(mesh.vertices, mesh.triangles(np.arange(0, mesh.face_count, step))) * step
    return rules.height_per_root_area * float(np.sqrt(area)) if area > 0 else figure.height


def boundary_set(child: PointCloud, parent: PointCloud, r0: float, child_loops: list[np.ndarray] = (),
                 parent_loops: list[np.ndarray] = (),
                 rules: JointRules = DEFAULT_RULES) -> tuple[np.ndarray, float, bool]:
    """The points of S, for the smallest r = r0 * 2^k that gives it, that r, and whether
    coincident vertices close the seam: those vertices, else the loop of open edges nearest the
    other part (seam_loops), else any vertices within r."""
    points, r, kind = seam_search(child, parent, r0, child_loops, parent_loops, rules)
    return points, r, kind == "welded"


def seam_search(child: PointCloud, parent: PointCloud, r0: float, child_loops: list[np.ndarray] = (),
                parent_loops: list[np.ndarray] = (),
                rules: JointRules = DEFAULT_RULES) -> tuple[np.ndarray, float, str]:
    """boundary_set's points and r, and which kind of seam gave them: 'welded', 'loop' or 'near'."""
    cells = rules.max_cell_reach
    shared = distinct_rows(parent.near(child.points, r0 * tol.weld, cells))
    if len(shared) >= rules.min_points:
        return shared, r0, "welded"
    anywhere = _growing(lambda r: np.r_[parent.near(child.points, r, cells), child.near(parent.points, r, cells)],
                        r0, rules.widest_search * r0, rules.enough_points)
    reach = rules.rim_reach * anywhere[1]
    loops = seam_loops(child_loops, parent, reach) + seam_loops(parent_loops, child, reach)
    if loops:
        points = distinct_rows(np.concatenate(loops))
        if len(points) >= rules.min_points:
            return points, anywhere[1], "loop"
    return *anywhere, "near"


def seam_loops(loops: list[np.ndarray], other: PointCloud, reach: float) -> list[np.ndarray]:
    """Of a part's loops of open edges, the one nearest the other part (by its points' median
    distance), if that lies within reach; else none."""
    if not loops:
        return []
    distances = [float(np.median(other.tree.query(loop)[0])) for loop in loops]
    best = int(np.argmin(distances))
    return [loops[best]] if distances[best] <= reach else []


def _growing(find, r0: float, largest: float = np.inf, enough: int = 1) -> tuple[np.ndarray, float]:
    """find(r)'s distinct points for r = r0, 2 r0, 4 r0 ... until it finds enough of them (past
    largest, any point will do), and that r."""
    r = r0
    while True:
        # a welded seam vertex is in both parts, and an unwelded one has a twin: count each place once
        points = distinct_rows(find(r))
        if len(points) >= enough or (r > largest and len(points)):
            return points, r
        r *= 2


def welded_vertices(figure: Figure, child: str, parent: str) -> np.ndarray:
    """The vertices that the faces of both parts use, sorted."""
    return np.intersect1d(figure.parts[child].vertices, figure.parts[parent].vertices, assume_unique=True)


def _boundary_joint(clouds: _Clouds, child: str, parent: str, name: str, above: np.ndarray | None = None) -> Joint:
    """The joint between child and parent: from their welded vertices, else from seam_search, and
    from the child's centre_from where that applies and its checks pass; its why says which."""
    rules = clouds.rules
    points, r, kind, r0 = clouds.seam(child)
    closed = kind == "welded"
    shape, confidence = judge_boundary(points, r, r0, rules)
    centre, method, why = points.mean(axis=0), "welded" if closed else "boundary", SEAM_WHY[kind]
    if not closed:
        arc = _arc_section(clouds, child, parent, points)
        if arc is not None:
            centre, method, why = arc, "section", "seam: the boundary set covers an arc only; the parent's section"
    how = clouds.figure.parts[child].centre_from
    if how != "seam" and (not closed or _cut_beside_ball(clouds, child, points, how)):
        found, reason = _centre_from(clouds, child, parent, points, how, above)
        if found is not None:
            centre, method, why = found, how, reason
        else:
            why = f"{how}: fallback, {reason}"
    return Joint(part=child, name=name, centre=centre, radius=r, boundary_size=len(points),
                 method=method, shape=shape, confidence=confidence, boundary=points, why=why)


def _arc_section(clouds: _Clouds, child: str, parent: str, seam: np.ndarray) -> np.ndarray | None:
    """Where the boundary set leaves more than rules.arc_gap of its ring empty round the parent's
    closed section through it (the parts touch on one side only), the child lies mostly beyond the
    seam, the parent's axis passes through the section and its centre lies within the set's reach
    of its middle: that centre; else None."""
    if not clouds.rules.arc_gap < 2 * np.pi:
        return None
    across, middle = _across(clouds, child, parent), seam.mean(axis=0)
    # a part set into a larger one (an eye in the head) touches it round a patch, not across a
    # ring of the parent's: most of it does not lie beyond the seam
    if not np.mean((clouds[child].points - middle) @ across > 0) > 0.5:
        return None
    centre, _ = _section(clouds, parent, seam, across)
    if centre is None or not largest_gap(seam, centre, across) > clouds.rules.arc_gap:
        return None
    # nor where the plane cuts a cap off the parent's side (a collar on the chest), away from its axis
    line_middle, line_axis = clouds.line(parent)
    offset = centre - line_middle
    if not np.linalg.norm(offset - (offset @ line_axis) * line_axis) <= _section_radius(clouds, parent, seam, across, centre):
        return None
    return centre if np.linalg.norm(centre - middle) <= np.linalg.norm(seam - middle, axis=1).max() else None


def _section_radius(clouds: _Clouds, parent: str, seam: np.ndarray, across: np.ndarray, centre: np.ndarray) -> float:
    """The median distance from centre of the parent's section outline through the seam."""
    mesh = clouds.figure.mesh
    outline = section_outline(mesh.vertices, mesh.triangles(clouds.figure.parts[parent].faces), seam.mean(axis=0),
                              across, _section_reach(clouds, seam))
    return float(np.median(np.linalg.norm(outline.reshape(-1, 3) - centre, axis=1)))


def _section_reach(clouds: _Clouds, seam: np.ndarray) -> float:
    """How far from the seam's middle a section's outline counts: rules.section_reach times S's extent."""
    return clouds.rules.section_reach * float(np.linalg.norm(seam - seam.mean(axis=0), axis=1).max())


def _across(clouds: _Clouds, child: str, parent: str) -> np.ndarray:
    """The unit direction from the parent's points' middle to the child's: square to their seam."""
    across = clouds[child].points.mean(axis=0) - clouds[parent].points.mean(axis=0)
    return across / np.linalg.norm(across)


def _section(clouds: _Clouds, parent: str, seam: np.ndarray, across: np.ndarray) -> tuple[np.ndarray | None, str]:
    """geometry.checked_section of the parent by the plane through the seam's middle square to across."""
    mesh = clouds.figure.mesh
    return checked_section(mesh.vertices, mesh.triangles(clouds.figure.parts[parent].faces), seam.mean(axis=0), across,
                           _section_reach(clouds, seam))


def _cut_beside_ball(clouds: _Clouds, child: str, seam: np.ndarray, how: str) -> bool:
    """Whether a closed seam of a ball joint has its middle more than rules.off_axis of the
    limb's radii off the limb's centre line."""
    if how not in BALL_SOURCES:
        return False
    middle = seam.mean(axis=0)
    near = _near_end(clouds, child, middle)
    return off_axis(clouds[child].points, near, middle, clouds.line(child)) > clouds.rules.off_axis


def _centre_from(clouds: _Clouds, child: str, parent: str, seam: np.ndarray, how: str,
                 above: np.ndarray | None = None) -> tuple[np.ndarray | None, str]:
    """The joint's centre as the part's centre_from (poser-parts.tsv) has it, from the seam S, the
    two parts' geometry and the parent's own joint (above), and what its check found; None and
    why not when the check fails."""
    middle, rules = seam.mean(axis=0), clouds.rules
    if how == "section":
        centre, reason = _section(clouds, parent, seam, _across(clouds, child, parent))
        return centre, reason or "the parent's closed section through the seam"
    if how == "dorsal":
        if above is None:
            return None, "no joint above the foot"
        if len(seam) < rules.min_points:
            return None, f"fewer than {rules.min_points} seam points"
        centre = dorsal_centre(seam, clouds[child].points, above, clouds.line(child), rules)
        return centre, "the top of the seam" if centre is not None else "the ankle lies along the toe"
    if how == "ends":
        return _hinge(clouds, child, parent, middle)
    near = _near_end(clouds, child, middle)
    if how in ("socket", "sphere") and _end_points(clouds[child].points, near, clouds.line(child), rules) < rules.min_points:
        return None, f"fewer than {rules.min_points} points at the limb's end"
    if how == "axis" and not clouds.fitted(child):
        return None, "the limb's axis is not fitted: too few closed sections"
    if how == "socket":
        centre = socket_centre(clouds[child].points, near, clouds.line(child),
                               clouds[clouds.figure.root.name].points.mean(axis=0), rules)
    else:
        centre = limb_end_centre(clouds[child].points, near, how, clouds.line(child), rules)
    return centre, {"socket": "the arm's end fits a ball; toward the socket", "sphere": "the limb's end fits a ball",
                    "axis": "on the limb's axis below its end"}[how] if centre is not None else "no sphere fits the limb's end"


def _hinge(clouds: _Clouds, child: str, parent: str, middle: np.ndarray) -> tuple[np.ndarray | None, str]:
    """hinge_centre, where both bones' axes are fitted and the hinge lies within rules.end_depth
    of the child's radii from the seam's middle."""
    if not (clouds.fitted(parent) and clouds.fitted(child)):
        return None, "a bone's axis is not fitted: too few closed sections"
    near = _near_end(clouds, child, middle)
    centre = hinge_centre(clouds[parent].points, clouds[child].points, near, (clouds.line(parent), clouds.line(child)),
                          middle)
    radius = limb_axis(clouds[child].points, near, clouds.line(child))[3]
    if not np.linalg.norm(centre - middle) <= clouds.rules.end_depth * radius:
        return None, "the bones' tips meet beyond the limb"
    return centre, "where the bones' tips meet"


def _end_points(points: np.ndarray, near: np.ndarray, line: Line, rules: JointRules) -> int:
    """How many of the limb's points lie within rules.end_depth radii of its end nearer ``near``."""
    _, _, along, radius = limb_axis(points, near, line)
    return int(np.sum(along > along.max() - rules.end_depth * radius))


def dorsal_centre(seam: np.ndarray, points: np.ndarray, above: np.ndarray, line: Line | None = None,
                  rules: JointRules = DEFAULT_RULES) -> np.ndarray | None:
    """The middle of the seam's points in its top rules.dorsal_band, toward ``above`` square to
    the toe's axis (``line``, else its points' principal axis); None when above lies within
    rules.flat_above of that axis."""
    middle = seam.mean(axis=0)
    _, axis, _ = principal_axis(points, middle, line)
    toward = above - middle
    up = toward - (toward @ axis) * axis
    length = float(np.linalg.norm(up))
    if not length > np.sin(rules.flat_above) * float(np.linalg.norm(toward)):
        return None
    depth = (seam - middle) @ (up / length)
    return seam[depth >= depth.max() - rules.dorsal_band * np.ptp(depth)].mean(axis=0)


def _near_end(clouds: _Clouds, child: str, seam: np.ndarray) -> np.ndarray:
    """A point beyond the part's near end: away from where the parts it carries meet it (at its
    far end in any posture, however far they fold back), or else its seam."""
    below = clouds.figure.children(child)
    if not below:
        return seam
    middle = clouds[child].points.mean(axis=0)
    return 2 * middle - np.mean([clouds.seam(name)[0].mean(axis=0) for name in below], axis=0)


def limb_end_centre(points: np.ndarray, near: np.ndarray, how: str, line: Line | None = None,
                    rules: JointRules = DEFAULT_RULES) -> np.ndarray | None:
    """The centre of the limb's end nearer ``near``: 'sphere', of the sphere fitted to that end;
    'axis', rules.axis_depth radii in from it on the axis (``line``, else the points' principal
    axis). None when the end fixes no sphere."""
    middle, axis, along, radius = limb_axis(points, near, line)
    if how == "axis":
        return middle + (along.max() - rules.axis_depth * radius) * axis
    return _end_ball(points, along, radius, rules.end_depth)


def _end_ball(points: np.ndarray, along: np.ndarray, radius: float, end_depth: float) -> np.ndarray | None:
    """The centre of the sphere fitted to the points within end_depth radii of the far end of
    ``along`` (how far along the limb's axis each lies); None when none fits near them."""
    end = points[along > along.max() - end_depth * radius]
    centre = fitted_sphere(end)
    # a flat end fits a sphere far beyond the limb: no ball to go by
    if centre is None or np.linalg.norm(centre - end.mean(axis=0)) > end_depth * radius:
        return None
    return centre


def socket_centre(points: np.ndarray, near: np.ndarray, line: Line | None, midline: np.ndarray,
                  rules: JointRules = DEFAULT_RULES) -> np.ndarray | None:
    """A shoulder's centre: on the upper arm's axis as deep as its end's fitted sphere, and
    rules.socket_side radii off that axis toward the socket, away from the arm's side of the
    body's ``midline``; on the axis above the midline; None when the end fixes no sphere."""
    middle, axis, along, radius = limb_axis(points, near, line)
    ball = _end_ball(points, along, radius, rules.end_depth)
    if ball is None:
        return None
    on_line = middle + ((ball - middle) @ axis) * axis
    outward = ball - midline
    outward -= (outward @ UP) * UP
    level = float(np.linalg.norm(outward))
    if not level > 0:  # above the midline: no side to go by
        return on_line
    # the turn keeps the socket's side square to the arm, as -UP is square to level
    return on_line + rules.socket_side * radius * (least_turn(outward / level, -axis) @ -UP)


def hinge_centre(parent: np.ndarray, child: np.ndarray, child_near: np.ndarray,
                 lines: tuple[Line | None, Line | None] = (None, None), seam: np.ndarray | None = None) -> np.ndarray:
    """The hinge between two long bones, from the tips of their axes (``lines``, where given,
    else principal axes) where they meet: the c with c - a turned onto the child's axis = b - c.
    The parent's tip is the one nearer the seam's middle, where given, else the child's middle."""
    (a, toward_child), (b, toward_parent) = (axis_tip(parent, child.mean(axis=0) if seam is None else seam, lines[0]),
                                             axis_tip(child, child_near, lines[1]))
    turn = least_turn(toward_child, -toward_parent)
    return np.linalg.lstsq(np.eye(3) + turn, b + turn @ a, rcond=None)[0]


def within_proportions(joints: dict[str, Joint]) -> dict[str, Joint]:
    """The joints, with each bone that limb-proportions.tsv bounds and that is not welded cut back
    to its longest: its top joint slides down toward the next, its method noting the cut."""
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


def judge_boundary(points: np.ndarray, r: float, r0: float, rules: JointRules = DEFAULT_RULES) -> tuple[str, float]:
    """The boundary set's shape ('ring', 'patch', or 'few' points) and a confidence, 0-1, that
    falls with few points, with every doubling of r past r0, and for a patch."""
    if len(points) < rules.min_points:
        shape = "few"
    else:
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        shape = "ring" if spread[2] < spread[0] / rules.ring_flatness else "patch"
    trust = {"ring": rules.ring_trust, "patch": rules.patch_trust, "few": rules.few_trust}[shape]
    confidence = min(1.0, len(points) / rules.good_points) * (r0 / r) * trust
    return shape, round(float(confidence), CONFIDENCE_DIGITS)


def _root_joint(figure: Figure, joints: dict[str, Joint], warnings: list[str],
                rules: JointRules = DEFAULT_RULES) -> Joint:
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
                 boundary_size=len(points), method="centroid", shape="patch",
                 confidence=rules.centroid_trust)
