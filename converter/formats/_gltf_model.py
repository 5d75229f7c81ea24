"""glTF 2.0's arrays from the humanoid and its motion: the joint nodes, one skinned mesh and the
animation's tracks, as numpy arrays for formats/gltf.py to pack.

Frames: metres, Y up, facing +Z, as the humanoid already is.  A joint's node sits at its centre:
its translation is the centre less its parent's (plus the joint's own X3D translation), its
rotation the joint's (X3D's HAnimJoint.rotation), so that each node's frame is the X3D joint's
frame moved to its centre.  The bind pose is the rest pose: every node at its centre, unturned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..geometry import fan_corners
from ..interpolation import same_hemisphere
from ..kinematics import axis_angle
from ..model import MAX_INFLUENCES, Figure, Geometry, Humanoid, Motion

IDENTITY_QUATERNION = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w
NO_NORMAL = np.array([0.0, 1.0, 0.0])  # a vertex whose faces have no area faces up
BYTE_JOINTS = 256  # up to this many joints, JOINTS_0 fits in unsigned bytes
SHORT_INDEX_VERTICES = 65535  # up to this many vertices, 16-bit indices (65535 itself is the restart value)
DEFAULT_MATERIAL = "skin"  # the material of faces the OBJ gives none


@dataclass
class Nodes:
    """The joints as glTF nodes, parents first (the humanoid's depth-first order), and the sites."""

    names: list[str]
    parents: np.ndarray  # each node's parent, -1 for the root
    translations: np.ndarray  # (n, 3) from the parent's centre, in the parent's frame
    offsets: np.ndarray  # (n, 3) of those, the joints' own X3D translations (the posture's shift)
    rotations: np.ndarray  # (n, 4) quaternions x, y, z, w
    inverse_bind: np.ndarray  # (n, 4, 4): the rest pose's, the inverse of each joint's world matrix at rest
    sites: list[tuple[str, int, np.ndarray]]  # name, joint, translation from the joint's centre


@dataclass
class SkinnedMesh:
    """One mesh over the whole body, in the humanoid's frame, with at most four joints a vertex."""

    positions: np.ndarray  # (V, 3) float32
    normals: np.ndarray  # (V, 3) float32, unit
    texcoords: np.ndarray | None  # (V, 2) float32, glTF's: v from the top
    joints: np.ndarray  # (V, 4) uint8 or uint16, node indices
    weights: np.ndarray  # (V, 4) float32, each row summing to 1
    primitives: list[tuple[int, np.ndarray]]  # (material, triangle corners as vertex indices)
    materials: list[str]


@dataclass
class Track:
    """One animation channel: a node's rotation or translation at key times in seconds."""

    node: int
    path: str  # "rotation" or "translation"
    times: np.ndarray  # float32, rising
    values: np.ndarray  # float32 rows: quaternions (x, y, z, w) or translations


def quaternions(rows: np.ndarray) -> np.ndarray:
    """Axis-angle rows (x, y, z, angle) as unit quaternions (x, y, z, w); a zero axis is no turn."""
    rows = np.asarray(rows, dtype=float).reshape(-1, 4)
    length = np.linalg.norm(rows[:, :3], axis=1)
    axis = rows[:, :3] / np.where(length > tol.zero, length, 1.0)[:, None]
    half = np.where(length > tol.zero, rows[:, 3], 0.0) / 2
    return np.c_[axis * np.sin(half)[:, None], np.cos(half)]


def joint_nodes(humanoid: Humanoid) -> Nodes:
    """The humanoid's joints as nodes: placed at their centres, turned by their initial rotations."""
    names = [j.name for j in humanoid.joints]
    index = {name: k for k, name in enumerate(names)}
    parents = np.array([index[j.parent] if j.parent is not None else -1 for j in humanoid.joints])
    centres = np.array([j.centre for j in humanoid.joints], dtype=float)
    offsets = np.array([j.translation if j.translation is not None else np.zeros(3) for j in humanoid.joints])
    translations = centres - np.where(parents[:, None] >= 0, centres[np.maximum(parents, 0)], 0.0) + offsets
    rotations = np.tile(IDENTITY_QUATERNION, (len(names), 1))
    turned = [k for k, j in enumerate(humanoid.joints) if j.rotation is not None]
    if turned:
        rotations[turned] = quaternions(axis_angle(np.array([humanoid.joints[k].rotation for k in turned])))
    inverse_bind = np.tile(np.eye(4), (len(names), 1, 1))
    inverse_bind[:, :3, 3] = -centres
    sites = [(site.name, index[j.name], site.position - j.centre)
             for j in humanoid.joints if j.segment is not None for site in j.segment.sites]
    return Nodes(names, parents, translations, offsets, rotations, inverse_bind, sites)


def skinned_mesh(humanoid: Humanoid, figure: Figure) -> SkinnedMesh:
    """The mesh: the skin with its weights, or else every segment's geometry, each vertex wholly its
    segment's joint (rigid weights); a primitive per OBJ material the faces use."""
    index = {j.name: k for k, j in enumerate(humanoid.joints)}
    pieces = []
    if humanoid.skin is not None:
        joints, weights = _weight_table(humanoid.skin.weights, index, len(humanoid.skin.geometry.points))
        faces = np.concatenate([p.faces for p in figure.parts.values()])  # the skin's faces, as skin.py joins them
        pieces.append((humanoid.skin.geometry, joints, weights, faces))
    else:
        for joint in humanoid.joints:
            segment = joint.segment
            if segment is None or segment.geometry is None or not len(segment.geometry.points):
                continue
            count = len(segment.geometry.points)
            joints = np.zeros((count, MAX_INFLUENCES), dtype=np.int64)
            joints[:, 0] = index[joint.name]
            weights = np.zeros((count, MAX_INFLUENCES))
            weights[:, 0] = 1.0
            pieces.append((segment.geometry, joints, weights, figure.parts[segment.part].faces))
    return _joined([_piece(*piece) for piece in pieces], figure, len(humanoid.joints))


def _weight_table(weights: dict[str, tuple[np.ndarray, np.ndarray]], index: dict[str, int],
                  count: int) -> tuple[np.ndarray, np.ndarray]:
    """Each point's joints and weights (count x 4), heaviest first; a point no joint weighs goes
    wholly to the root."""
    names = list(weights)
    vertex = np.concatenate([weights[n][0] for n in names]).astype(np.int64)
    joint = np.repeat([index[n] for n in names], [len(weights[n][0]) for n in names])
    weight = np.concatenate([weights[n][1] for n in names]).astype(float)
    order = np.lexsort((-weight, vertex))
    vertex, joint, weight = vertex[order], joint[order], weight[order]
    slot = np.arange(len(vertex)) - np.searchsorted(vertex, vertex)
    keep = slot < MAX_INFLUENCES
    table_joints = np.zeros((count, MAX_INFLUENCES), dtype=np.int64)
    table_weights = np.zeros((count, MAX_INFLUENCES))
    table_joints[vertex[keep], slot[keep]] = joint[keep]
    table_weights[vertex[keep], slot[keep]] = weight[keep]
    table_weights[table_weights.sum(axis=1) <= 0, 0] = 1.0
    return table_joints, table_weights


@dataclass
class _Piece:
    """One geometry's glTF vertices: the point each comes from, its normal and texture coordinate,
    and the triangles with the geometry face each comes from."""

    points: np.ndarray
    normals: np.ndarray
    texcoords: np.ndarray | None
    joints: np.ndarray
    weights: np.ndarray
    triangles: np.ndarray
    triangle_faces: np.ndarray  # the mesh's face each triangle comes from


def _piece(geometry: Geometry, joints: np.ndarray, weights: np.ndarray, faces: np.ndarray) -> _Piece:
    """A geometry's faces as triangles over vertices that each have one position, normal and texture
    coordinate (glTF's), split where the OBJ gives a point two normals or texture coordinates."""
    coords, sizes = _polygons(geometry.coord_index)
    columns = [coords]
    for index in (geometry.normal_index, geometry.texcoord_index):
        if index is not None:
            columns.append(_polygons(index)[0])
    starts = np.cumsum(sizes) - sizes
    corners = fan_corners(starts, sizes)
    triangle_faces = faces[np.repeat(np.arange(len(sizes)), np.maximum(sizes - 2, 0))]
    if len(columns) == 1:  # nothing but positions: the vertices are the points
        first, vertex_of_corner, point = None, coords, np.arange(len(geometry.points))
    else:
        first, vertex_of_corner = _distinct_corners(columns)
        point = coords[first]
    triangles = vertex_of_corner[corners]
    computed = lambda: vertex_normals(geometry.points, coords[corners])[point]  # noqa: E731
    normals = geometry.normals[columns[1][first]] if geometry.normals is not None else computed()
    texcoords = None
    if geometry.texcoords is not None:
        uv = geometry.texcoords[columns[-1][first]]
        texcoords = np.c_[uv[:, 0], 1.0 - uv[:, 1]]  # glTF's v runs down from the top, OBJ's and X3D's up
    return _Piece(geometry.points[point], _unit_normals(normals, computed), texcoords, joints[point], weights[point],
                  triangles, triangle_faces)


def vertex_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of triangles, as their winding faces (not yet unit)."""
    a, b, c = triangles.T
    face = np.cross(points[b] - points[a], points[c] - points[a])
    corners = triangles.T.ravel()
    return np.stack([np.bincount(corners, np.tile(face[:, k], 3), minlength=len(points)) for k in range(3)], axis=1)


def _polygons(index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An X3D index list (-1 after each face) as its corners and each face's size."""
    index = np.asarray(index)
    if len(index) and index[-1] >= 0:
        index = np.r_[index, -1]
    ends = np.flatnonzero(index < 0)
    return index[index >= 0].astype(np.int64), np.diff(np.r_[-1, ends]) - 1


def _distinct_corners(columns: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Corners that share every index are one vertex: the first corner of each vertex, and each
    corner's vertex."""
    spans = [int(c.max(initial=0)) + 1 for c in columns]
    if np.prod(np.array(spans, dtype=float)) < 2.0 ** 62:
        keys = columns[0].copy()
        for column, span in zip(columns[1:], spans[1:]):
            keys = keys * span + column
    else:
        keys = np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True)[1].ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    return first, inverse.ravel()


def _unit_normals(normals: np.ndarray, computed) -> np.ndarray:
    """Normals scaled to length 1; a zero one takes the one computed from the faces (computed()),
    and where that is zero too, faces up."""
    length = np.linalg.norm(normals, axis=1)
    bad = length <= tol.zero
    rows = normals / np.where(bad, 1.0, length)[:, None]
    if bad.any():
        other = computed()[bad]
        other_length = np.linalg.norm(other, axis=1)[:, None]
        rows[bad] = np.where(other_length > tol.zero, other / np.maximum(other_length, tol.zero), NO_NORMAL)
    return rows


def _joined(pieces: list[_Piece], figure: Figure, joint_count: int) -> SkinnedMesh:
    """The pieces as one vertex list, its triangles split into a primitive per material."""
    offsets = np.cumsum([0] + [len(p.points) for p in pieces])
    triangles = np.concatenate([p.triangles + offset for p, offset in zip(pieces, offsets)])
    vertex_count = int(offsets[-1])
    index_type = np.uint16 if vertex_count <= SHORT_INDEX_VERTICES else np.uint32
    joint_type = np.uint8 if joint_count <= BYTE_JOINTS else np.uint16
    weights = np.concatenate([p.weights for p in pieces]).astype(np.float32)
    weights /= weights.sum(axis=1, keepdims=True)
    texcoords = None
    if all(p.texcoords is not None for p in pieces):
        texcoords = np.concatenate([p.texcoords for p in pieces]).astype(np.float32)
    materials, triangle_material = _materials(figure, np.concatenate([p.triangle_faces for p in pieces]))
    primitives = []
    for material in range(len(materials)):
        chosen = triangles[triangle_material == material]
        if len(chosen):
            primitives.append((material, chosen.astype(index_type).ravel()))
    return SkinnedMesh(
        positions=np.concatenate([p.points for p in pieces]).astype(np.float32),
        normals=np.concatenate([p.normals for p in pieces]).astype(np.float32),
        texcoords=texcoords,
        joints=np.concatenate([p.joints for p in pieces]).astype(joint_type),
        weights=weights,
        primitives=primitives,
        materials=materials,
    )


def _materials(figure: Figure, triangle_faces: np.ndarray) -> tuple[list[str], np.ndarray]:
    """The materials' names and each triangle's: the OBJ's usemtl names, and the default for faces
    without one (or for every face, when the OBJ names none)."""
    mesh = figure.mesh
    face_material, names = mesh.face_material, list(mesh.material_names)
    if face_material is None or not names:
        return [DEFAULT_MATERIAL], np.zeros(len(triangle_faces), dtype=np.int64)
    chosen = face_material[triangle_faces].astype(np.int64)
    if (chosen < 0).any():
        names.append(DEFAULT_MATERIAL if DEFAULT_MATERIAL not in names else f"{DEFAULT_MATERIAL}_default")
        chosen = np.where(chosen < 0, len(names) - 1, chosen)
    return names, chosen


def motion_tracks(motion: Motion, nodes: Nodes) -> list[Track]:
    """The motion's channels: each interpolator's rotations, the root's translations, with key times
    in seconds from 0 to the cycle (the first and last keys held to its ends, as X3D holds them)."""
    index = {name: k for k, name in enumerate(nodes.names)}
    cycle = float(motion.cycle_interval)
    tracks = []
    for interpolator in motion.interpolators:
        values = same_hemisphere(quaternions(interpolator.key_value))
        tracks.append(_track(index[interpolator.joint], "rotation", interpolator.key * cycle, values, cycle))
    for translation in motion.translations:
        # a key is the joint's X3D translation, which moves it from its centre
        node = index[translation.joint]
        rest = nodes.translations[node] - nodes.offsets[node]
        tracks.append(_track(node, "translation", translation.key * cycle,
                             rest + np.asarray(translation.key_value, dtype=float), cycle))
    return tracks


def _track(node: int, path: str, times: np.ndarray, values: np.ndarray, cycle: float) -> Track:
    """A channel held from 0 to the cycle's end, its float32 key times strictly rising (a key at the
    same time as the one before, X3D's step, comes the least float32 step later)."""
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    if times[0] > 0:
        times, values = np.r_[0.0, times], np.r_[values[:1], values]
    if times[-1] < cycle:
        times, values = np.r_[times, cycle], np.r_[values, values[-1:]]
    rising = times.astype(np.float32)
    while len(rising) > 1 and (np.diff(rising) <= 0).any():
        late = np.r_[False, np.diff(rising) <= 0]
        rising[late] = np.nextafter(rising[np.flatnonzero(late) - 1], np.float32(np.inf))
    return Track(node, path, rising, values.astype(np.float32))
