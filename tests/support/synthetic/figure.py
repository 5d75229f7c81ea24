"""A synthetic figure made whole: the rest mesh scaled to a stature, posed, dropped to the floor,
its vertices numbered per file, in the chosen units and up axis."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .names import PART_ORDER, UNITS, present_parent
from .posing import apply_pose, preset_pose
from .rest import build_rest

ARMS = ("A", "T")  # rest poses of the arms: 45 degrees down, or horizontal
UPS = ("y", "z")  # height axes of the output
MIN_SEGMENTS = 8  # fewest vertices around a limb ring
A_COLLAR_DROP = 0.10  # of the A pose's arm drop, the part the collars take, radians
ATLAS_TILES = 8  # texture atlas: tiles per row and column, one per part
TILE_MARGIN, TILE_FILL = 0.05, 0.9  # a part's (u, v) within its tile: margin and extent


@dataclass
class SyntheticFigure:
    """A generated figure: vertices (n, 3) in output units; faces, one int array per face
    (0-based, 3 or 4 corners, counter-clockwise from outside); groups, (part, indices into faces)
    in file order; texcoords / normals, per-vertex (n, 2) / (n, 3) or None."""
    vertices: np.ndarray
    faces: list
    groups: list
    joints: dict
    height: float
    units: str
    up: str
    texcoords: np.ndarray | None = None
    normals: np.ndarray | None = None
    parents: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    @property
    def parts(self):
        """The parts' names, in file order."""
        return [g for g, _ in self.groups]

    def part_faces(self, part):
        """The faces of ``part``; KeyError if it has none."""
        for g, idx in self.groups:
            if g == part:
                return [self.faces[i] for i in idx]
        raise KeyError(part)

    def part_vertices(self, part):
        """Sorted unique vertex indices used by ``part``'s faces."""
        return np.unique(np.concatenate(self.part_faces(part)))

    def triangles(self):
        """(m, 3) triangles (quads split 0-1-2, 0-2-3) and their part per row."""
        tris, owner = [], []
        for g, idx in self.groups:
            for i in idx:
                f = self.faces[i]
                for k in range(1, len(f) - 1):
                    tris.append((f[0], f[k], f[k + 1]))
                    owner.append(g)
        return np.array(tris, dtype=np.int64), owner


def make_figure(height=1.75, units="m", welded=True, collars=True, fingers=True, eyes=True,
                arms="A", pose=None, segments=16, texcoords=False, normals=False, quads=True,
                seed=None, up="y"):
    """Generate a synthetic segmented figure.

    height: stature in metres (the rest figure's extent along the height axis); units: output
    units ('m', 'dm', 'cm', 'mm', 'in', 'pnu'; 1 pnu = 2.62128 m); welded: share seam vertices
    between neighbouring parts (else coincident duplicates); collars/fingers/eyes: include those
    parts (without fingers the hands are mittens, without collars the shoulders attach to the
    chest); arms: rest pose of the arms, 'A' (45 degrees down) or 'T' (horizontal); pose: dict
    part -> rotation vector (radians, world frame of the rest pose, about the part's joint,
    inherited by descendants) or a preset name ('rest', 'arms_raised', 'seated', 'mid_stride',
    'sample_posed'); segments: vertices around a limb ring (even, >= 8; torso and head use 2x,
    fingers segments/2); texcoords/normals: also produce vt / vn; quads: tube faces as quads
    (else triangles); seed: None for the standard proportions, an int for a small deterministic
    variation; up: 'y' or 'z'.
    """
    _check_options(units, arms, up)
    segments = max(MIN_SEGMENTS, int(segments) // 2 * 2)
    rng = np.random.default_rng(seed) if seed is not None else None
    b, J, present = _rest_at_height(segments, collars, fingers, eyes, rng, height)
    pose_name, user = _user_pose(pose, arms)
    Xp, Jp = apply_pose(b, J, present, _rest_arms(arms, collars), {k: v for k, v in user.items() if k in present})
    Xp, Jp = _on_floor(Xp, Jp)
    order_parts = [p for p in PART_ORDER if p in present]
    per_part = _part_faces(b, order_parts, quads)
    flat = [f for p in order_parts for f in per_part[p]]
    src, faces = _renumber([flat] if welded else [per_part[p] for p in order_parts], b.n)
    V, joints = _output_frame(Xp, Jp, order_parts, units, up)
    Vout = V[src]
    axis = 2 if up == "z" else 1
    return SyntheticFigure(
        vertices=np.ascontiguousarray(Vout),
        faces=faces,
        groups=_groups(per_part, order_parts),
        joints=joints,
        height=float(Vout[:, axis].max() - Vout[:, axis].min()),
        units=units,
        up=up,
        texcoords=_atlas(b.UV[0][src]) if texcoords else None,
        # normals on the welded mesh (smooth across seams), then gathered
        normals=_vertex_normals(V, flat)[src] if normals else None,
        parents={p: present_parent(p, present) for p in order_parts},
        options=dict(height=height, units=units, welded=welded, collars=collars,
                     fingers=fingers, eyes=eyes, arms=arms, pose=pose_name,
                     segments=segments, texcoords=texcoords, normals=normals,
                     quads=quads, seed=seed, up=up),
    )


def _check_options(units, arms, up):
    """Raise ValueError for an unknown unit, arms rest pose or up axis."""
    if units not in UNITS:
        raise ValueError(f"units must be one of {sorted(UNITS)}")
    if arms not in ARMS:
        raise ValueError("arms must be 'A' or 'T'")
    if up not in UPS:
        raise ValueError("up must be 'y' or 'z'")


def _rest_at_height(segments, collars, fingers, eyes, rng, height):
    """The rest mesh, joints and parts, scaled so the rest figure is ``height`` tall with its
    feet on the ground."""
    b, J, present = build_rest(segments, collars, fingers, eyes, rng)
    b.consolidate()
    P = b.positions()
    ymin, ymax = P[:, 1].min(), P[:, 1].max()
    scale = height / (ymax - ymin)
    offset = np.array([0.0, -ymin, 0.0])
    b.P = [(P + offset) * scale]
    return b, {p: (v + offset) * scale for p, v in J.items()}, present


def _rest_arms(arms, collars):
    """The rotations from the built T pose to the rest pose of the arms."""
    base = {}
    if arms == "A":
        collar = A_COLLAR_DROP if collars else 0.0
        shoulder = np.pi / 4 - collar
        if collars:
            base.update({"lCollar": (0, 0, -collar), "rCollar": (0, 0, collar)})
        base.update({"lShldr": (0, 0, -shoulder), "rShldr": (0, 0, shoulder)})
    return base


def _user_pose(pose, arms):
    """The pose's name ('custom' for a dict) and its rotation vectors; ValueError for a pose
    naming unknown parts."""
    if isinstance(pose, str) or pose is None:
        return pose or "rest", preset_pose(pose, arms)
    user = {k: tuple(np.asarray(v, float)) for k, v in pose.items()}
    unknown = set(user) - set(PART_ORDER)
    if unknown:
        raise ValueError(f"unknown parts in pose: {sorted(unknown)}")
    return "custom", user


def _on_floor(Xp, Jp):
    """Vertices and joints moved down so the lowest vertex is on the ground."""
    dy = Xp[:, 1].min()
    Xp[:, 1] -= dy
    return Xp, {p: v - np.array([0.0, dy, 0.0]) for p, v in Jp.items()}


def _part_faces(b, order_parts, quads):
    """Each part's faces (rows of vertex ids), quads split into two triangles unless ``quads``."""
    out = {}
    for p in order_parts:
        faces = []
        for arr in b.faces[p]:
            if not quads and arr.shape[1] == 4:
                arr = np.stack([arr[:, [0, 1, 2]], arr[:, [0, 2, 3]]], 1).reshape(-1, 3)
            faces.extend(arr)
        out[p] = faces
    return out


def _renumber(batches, n):
    """Vertices numbered by first use, batch after batch (one batch shares its vertices): the
    built vertex of each output vertex, and the faces renumbered."""
    sources, faces = [], []
    count = 0
    for batch in batches:
        every = np.concatenate(batch)
        _, first = np.unique(every, return_index=True)
        used = every[np.sort(first)]
        remap = np.full(n, -1, dtype=np.int64)
        remap[used] = count + np.arange(len(used))
        count += len(used)
        sources.append(used)
        faces.extend(remap[f] for f in batch)
    return np.concatenate(sources), faces


def _groups(per_part, order_parts):
    """(part, indices of its faces) in file order."""
    groups, k = [], 0
    for p in order_parts:
        groups.append((p, np.arange(k, k + len(per_part[p]))))
        k += len(per_part[p])
    return groups


def _z_up(a):
    """Points turned from Y-up to Z-up: (x, y, z) -> (x, -z, y)."""
    return np.stack([a[..., 0], -a[..., 2], a[..., 1]], -1)


def _output_frame(Xp, Jp, order_parts, units, up):
    """Vertices and joints in the output units and up axis."""
    per_metre = UNITS[units]
    V = Xp * per_metre
    joints = {p: Jp[p] * per_metre for p in order_parts}
    if up == "z":
        return _z_up(V), {p: _z_up(v) for p, v in joints.items()}
    return V, joints


def _atlas(uvt):
    """Texture coordinates in the atlas: each part's (u, v) placed in its own tile."""
    tile = uvt[:, 0].astype(int)
    tu, tv = tile % ATLAS_TILES, tile // ATLAS_TILES
    return np.stack([(tu + TILE_MARGIN + TILE_FILL * uvt[:, 1]) / ATLAS_TILES,
                     (tv + TILE_MARGIN + TILE_FILL * uvt[:, 2]) / ATLAS_TILES], 1)


def _vertex_normals(V, faces):
    """Unit vertex normals: the sum of the normals of the triangles of the faces around each."""
    N = np.zeros_like(V)
    by = {}
    for f in faces:
        by.setdefault(len(f), []).append(f)
    for k, fs in by.items():
        F = np.array(fs)
        for j in range(1, k - 1):
            a, b_, c = V[F[:, 0]], V[F[:, j]], V[F[:, j + 1]]
            n = np.cross(b_ - a, c - a)
            for col in (0, j, j + 1):
                np.add.at(N, F[:, col], n)
    ln = np.linalg.norm(N, axis=1, keepdims=True)
    return N / np.where(ln > 0, ln, 1.0)
