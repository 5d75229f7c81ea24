"""The data that flows forward through the pipeline stages.

read_obj gives a Mesh; map_parts a Figure; units rescales it; extract_joints
a Skeleton; build_humanoid a Humanoid; animate a Motion.  Arrays are numpy;
vertex positions are float64 and face indices 0-based.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import fan_corners


@dataclass
class Mesh:
    """A polygon mesh as read from a file, faces stored as flat corner arrays.

    Face ``i`` has the corners ``face_start[i]:face_start[i + 1]``; each corner
    has a vertex index and, when the file gave them, a texture coordinate and a
    normal index (-1 where a face has none).
    """

    source: str
    vertices: np.ndarray
    face_start: np.ndarray
    corner_vertex: np.ndarray
    face_group: np.ndarray
    group_names: list[tuple[str, ...]]
    group_lines: list[int]
    texcoords: np.ndarray | None = None
    normals: np.ndarray | None = None
    corner_texcoord: np.ndarray | None = None
    corner_normal: np.ndarray | None = None
    line_count: int = 0
    face_material: np.ndarray | None = None  # each face's index into material_names (usemtl), -1 for none
    material_names: list[str] = field(default_factory=list)

    @property
    def face_count(self) -> int:
        return len(self.face_start) - 1

    def face_sizes(self) -> np.ndarray:
        return np.diff(self.face_start)

    def corners(self, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The corner indices of the given faces, in order, and each face's size."""
        starts = self.face_start[faces]
        sizes = self.face_start[faces + 1] - starts
        offsets = np.cumsum(sizes) - sizes
        return np.repeat(starts - offsets, sizes) + np.arange(int(sizes.sum())), sizes

    def polygons(self, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The given faces as each corner's vertex index, in order, and each face's size."""
        corners, sizes = self.corners(faces)
        return self.corner_vertex[corners], sizes

    def triangles(self, faces: np.ndarray) -> np.ndarray:
        """The vertex indices (T x 3) of the given faces, each polygon split into a fan."""
        starts = self.face_start[faces]
        return self.corner_vertex[fan_corners(starts, self.face_start[faces + 1] - starts)]


@dataclass
class Part:
    """One body part: a Poser part name, its faces and the H-Anim joint at its proximal end."""

    name: str
    parent: str | None
    joint: str
    faces: np.ndarray
    vertices: np.ndarray
    groups: list[str]
    end_site: str | None = None
    spine: bool = False
    # or where else an unwelded joint's centre comes from (tables.CENTRE_SOURCES), as does a ball
    # joint's where its welded seam lies off the limb's axis
    centre_from: str = "seam"
    line: int | None = None


@dataclass
class Units:
    name: str
    metres_per_unit: float
    detected: bool
    height_in_units: float
    up: str = "y"  # the OBJ's up axis as units.UP_FRAMES names it: y, z, or the one its figure stood along
    up_how: str = "given"  # given (--up), detected (from the feet to the head), or assumed (y: no head or feet)
    note: str = ""  # how an auto unit was chosen, and the units that came close (said at -v)

    @property
    def up_detected(self) -> bool:
        return self.up_how == "detected"


@dataclass
class Figure:
    """A mesh cut into H-Anim-mapped parts, parents listed before their children."""

    mesh: Mesh
    parts: dict[str, Part]
    hanim_version: str
    warnings: list[str] = field(default_factory=list)
    units: Units | None = None

    @property
    def height(self) -> float:
        v = self.mesh.vertices
        return float(v[:, 1].max() - v[:, 1].min()) if len(v) else 0.0

    @property
    def root(self) -> Part:
        """The part with no parent (the hip, as map_parts guarantees)."""
        return next(p for p in self.parts.values() if p.parent is None)

    def children(self, part: str) -> list[str]:
        return [p.name for p in self.parts.values() if p.parent == part]

    def face_parts(self) -> np.ndarray:
        """For each face, the index (in parts' order) of the part it belongs to, or -1."""
        owner = np.full(self.mesh.face_count, -1, dtype=np.int64)
        for index, part in enumerate(self.parts.values()):
            owner[part.faces] = index
        return owner


@dataclass
class Joint:
    """A joint centre found by extract_joints, with the evidence it rests on: the radius r and
    the size |S| of the boundary set, its shape ('ring', 'patch' or 'few') and a confidence, 0-1."""

    part: str
    name: str
    centre: np.ndarray
    radius: float
    boundary_size: int
    method: str
    shape: str = "ring"
    confidence: float = 1.0
    boundary: np.ndarray | None = None  # the points of S: where the part meets its parent
    why: str = ""  # which rule gave the centre and why, or why a rule fell back to the seam

    @property
    def rule(self) -> str:
        """The rule that gave the centre: the method's first word ('boundary with chest': 'boundary')."""
        return self.method.split()[0]

    @property
    def on_loose_seam(self) -> bool:
        """Whether the centre comes from a seam between parts that are not joined (method
        'boundary', or the root's 'boundary with <spine part>', 'section', whose plane goes
        through the seam, and 'dorsal', the top of the seam), which shifts as the parts turn;
        'welded', 'sphere', 'socket', 'axis', 'ends' and 'centroid' centres are the same in any posture."""
        return self.rule in ("boundary", "section", "dorsal")


@dataclass
class Site:
    name: str
    part: str
    position: np.ndarray


@dataclass
class Skeleton:
    """Joint centres (by part), the root, and the end sites; after rest_pose, also the posture the
    figure was modelled in (H-Anim joint -> its segment's rotation from rest, humanoid frame) and
    the rigid placement (4x4) that turned and moved the input into the humanoid's frame."""

    root: np.ndarray
    joints: dict[str, Joint]
    sites: list[Site]
    warnings: list[str] = field(default_factory=list)
    posture: dict[str, np.ndarray] = field(default_factory=dict)
    posture_shift: np.ndarray = field(default_factory=lambda: np.zeros(3))  # moves the posture onto the ground
    posture_bounds: np.ndarray | None = None  # the box (2 x 3) of the figure shown in its posture
    placement: np.ndarray = field(default_factory=lambda: np.eye(4))


@dataclass
class Geometry:
    """One segment's IndexedFaceSet: local coordinates and -1 terminated index lists."""

    points: np.ndarray
    coord_index: np.ndarray
    normals: np.ndarray | None = None
    normal_index: np.ndarray | None = None
    texcoords: np.ndarray | None = None
    texcoord_index: np.ndarray | None = None


@dataclass
class Segment:
    name: str
    part: str
    geometry: Geometry | None
    sites: list[Site] = field(default_factory=list)


@dataclass
class HumanoidJoint:
    name: str
    centre: np.ndarray
    parent: str | None
    segment: Segment | None
    children: list[str] = field(default_factory=list)
    rotation: np.ndarray | None = None  # the initial rotation (3x3) about the centre, from the parent's frame
    translation: np.ndarray | None = None  # the initial translation, in the parent's frame


@dataclass
class Humanoid:
    """An H-Anim humanoid: joints in depth-first order, the root first."""

    name: str
    version: str
    info: list[str]
    joints: list[HumanoidJoint]
    bounds: np.ndarray
    warnings: list[str] = field(default_factory=list)
    loa: int = -1  # H-Anim level of articulation: every joint of this LOA and the ones below is present
    skin: Skin | None = None  # when set, the output carries this skin and segments without geometry
    view_bounds: np.ndarray | None = None  # the box the viewpoints frame: the rest pose and the posture

    def joint(self, name: str) -> HumanoidJoint:
        return next(j for j in self.joints if j.name == name)

    @property
    def segments(self) -> list[Segment]:
        return [j.segment for j in self.joints if j.segment is not None]

    @property
    def sites(self) -> list[Site]:
        return [s for seg in self.segments for s in seg.sites]


MAX_INFLUENCES = 4  # joints weighing one skin vertex at the most: what real-time skinning takes


@dataclass
class Skin:
    """One mesh over the whole body, in the humanoid's frame, and how much each joint moves
    each of its vertices: joint -> (vertex indices, weights); a vertex's weights sum to 1, and
    at most MAX_INFLUENCES joints weigh one vertex."""

    geometry: Geometry
    weights: dict[str, tuple[np.ndarray, np.ndarray]]


@dataclass
class Interpolator:
    """Key rotations of one joint, as axis-angle rows (x, y, z, angle)."""

    joint: str
    key: np.ndarray
    key_value: np.ndarray


@dataclass
class Translation:
    """Key positions of one joint (the root), as rows (x, y, z) in metres, in the humanoid's frame:
    the joint's translation field (X3D's HAnimJoint translation), its displacement from its rest centre."""

    joint: str
    key: np.ndarray
    key_value: np.ndarray


@dataclass
class Motion:
    """A clip: key times are fractions of cycle_interval seconds; rotations are each joint's
    turn from rest (X3D's HAnimJoint rotation); translations move the root. frame_time is the
    sampling of the source (motion capture), None for keyframed motion; info and warnings are
    what the motion's making found, said at -v and as warnings."""

    name: str
    cycle_interval: float
    loop: bool
    interpolators: list[Interpolator]
    translations: list[Translation] = field(default_factory=list)
    frame_time: float | None = None
    info: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


@dataclass
class Clip:
    """A motion-capture clip as a BVH file holds it, in the file's own units and axes: joints with
    parents listed first (-1 for the root), each one's offset from its parent, its channels in the
    file's order and the line that declares it; the End Sites (their joints and offsets); and the
    frames, one row of every joint's channels in joint order per frame."""

    source: str
    names: list[str]
    parents: np.ndarray
    offsets: np.ndarray
    channels: list[tuple[str, ...]]
    lines: list[int]
    site_parents: np.ndarray
    site_offsets: np.ndarray
    frames: np.ndarray
    frame_time: float

    @property
    def channel_start(self) -> np.ndarray:
        """The column of each joint's first channel in frames."""
        counts = np.array([len(c) for c in self.channels], dtype=np.int64)
        return np.cumsum(counts) - counts

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return (len(self.frames) - 1) * self.frame_time
