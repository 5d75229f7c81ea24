"""Figures made from figures for the robustness suite: the same body cut, sampled or shaped otherwise.

Each variant keeps the figure's parts as groups and returns a new Mesh (map_parts reads it again):
decimated by vertex clustering per part, subdivided once, its seams re-cut one ring of faces toward
the parent or the child, its seams opened into gaps, its vertices jittered, or its body reshaped
smoothly about its authored joints, which move with it. Everything is deterministic.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import cKDTree

from converter.extract_joints import welded_vertices
from converter.geometry import polygon_edges
from converter.model import Figure, Mesh

SEAM_REACH = 0.01  # beyond the nearest distance between two unwelded parts, a vertex this fraction of the height away is on the seam
GAP_STEP = 0.5  # a gap's seam vertex moves this fraction of the way toward its part's next ring
NOISE_SEED = 27
CLUSTER_STEPS = 40  # bisections of a part's grid cell, to hit its share of faces
SHORTEST_BONE = 0.01
BLEND_REACH = 0.015  # a reshaped vertex follows another part's bone by half exp(-distance / this fraction of the height)

# Girth about the bone's axis and length along it, per joint class (part name without its side),
# and the head's size; classes not named keep 1. Heavier: the trunk's soft tissue most, then the
# thighs and upper arms; thinner: the reverse; muscular: the limbs' and chest's muscle bellies. A
# child of about six: the head about 1/6 of the stature against an adult's 1/7.5, and the sitting
# height about 0.56 of the stature against 0.52 (legs relatively shorter), with arm span ~ stature.
TRUNK = ("hip", "waist", "abdomen", "chest", "chestUpper")
SHAPES: dict[str, dict[str, tuple[float, float]]] = {
    "heavier": {**{c: (1.25, 1) for c in TRUNK}, "Thigh": (1.2, 1), "Shldr": (1.15, 1), "Shin": (1.1, 1),
                "ForeArm": (1.1, 1), "neck": (1.15, 1), "Collar": (1.15, 1)},
    "thinner": {**{c: (0.85, 1) for c in TRUNK}, "Thigh": (0.85, 1), "Shldr": (0.85, 1), "Shin": (0.9, 1),
                "ForeArm": (0.9, 1), "neck": (0.9, 1), "Collar": (0.9, 1)},
    "muscular": {"chest": (1.12, 1), "chestUpper": (1.12, 1), "Collar": (1.12, 1), "Shldr": (1.2, 1),
                 "ForeArm": (1.15, 1), "Thigh": (1.15, 1), "Shin": (1.15, 1), "neck": (1.15, 1)},
    "child": {"Thigh": (1, 0.9), "Shin": (1, 0.9), "Shldr": (1, 0.92), "ForeArm": (1, 0.92), "head": (1.3, 1.3)},
}
UNIFORM = ("head",)  # classes whose (girth, length) scale the part evenly about its joint


def joint_class(part: str) -> str:
    """A part's class: its name without the side, the fingers as one."""
    name = part[1:] if len(part) > 1 and part[0] in "lr" and part[1].isupper() else part
    return "finger" if name.rstrip("123") in ("Thumb", "Index", "Mid", "Ring", "Pinky") else name


def rebuilt(figure: Figure, vertices: np.ndarray, corner_vertex: np.ndarray, sizes: np.ndarray,
            face_part: np.ndarray, label: str) -> Mesh:
    """A mesh of the polygons (corner vertices, sizes), one group per part of the figure, in its order."""
    names = list(figure.parts)
    order = np.argsort(face_part, kind="stable")
    order = order[face_part[order] >= 0]  # a face of no part is left out
    starts = np.cumsum(sizes) - sizes
    offsets = np.cumsum(sizes[order]) - sizes[order]
    corners = np.repeat(starts[order] - offsets, sizes[order]) + np.arange(int(sizes[order].sum()))
    return Mesh(source=f"{figure.mesh.source} ({label})", vertices=np.asarray(vertices, float),
                face_start=np.r_[0, np.cumsum(sizes[order])].astype(np.int64),
                corner_vertex=corner_vertex[corners].astype(np.int32), face_group=face_part[order].astype(np.int32),
                group_names=[(name,) for name in names], group_lines=[0] * len(names))


def _polygons(figure: Figure) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every face's corner vertices and size, and the part (index in figure.parts) it belongs to."""
    mesh = figure.mesh
    return mesh.corner_vertex.astype(np.int64), mesh.face_sizes(), figure.face_parts()


def _memberships(figure: Figure) -> np.ndarray:
    """For each vertex, a code of the set of parts whose faces use it."""
    mesh = figure.mesh
    member = np.zeros((len(mesh.vertices), len(figure.parts)), dtype=bool)
    for index, part in enumerate(figure.parts.values()):
        member[part.vertices, index] = True
    packed = np.packbits(member, axis=1)
    return np.unique(packed, axis=0, return_inverse=True)[1].ravel()


# Decimation

def decimated(figure: Figure, fraction: float) -> Mesh:
    """Each part clustered on a grid fine enough to keep about ``fraction`` of its faces; a vertex
    that several parts use clusters only with vertices the same parts use, so welded seams stay welded."""
    corner_vertex, sizes, face_part = _polygons(figure)
    vertices = figure.mesh.vertices
    membership = _memberships(figure)
    cells = np.array([_part_cell(figure, part, fraction, membership) for part in figure.parts.values()])
    # a shared vertex takes the finest cell of the parts that use it
    vertex_cell = np.full(len(vertices), np.inf)
    for index, part in enumerate(figure.parts.values()):
        vertex_cell[part.vertices] = np.minimum(vertex_cell[part.vertices], cells[index])
    # the parts that use a vertex fix its cell, so the cell's size needs no place in the key
    keys = np.c_[membership, np.floor(vertices / vertex_cell[:, None]).astype(np.int64)]
    _, cluster = np.unique(keys, axis=0, return_inverse=True)
    cluster = cluster.ravel()
    merged = np.zeros((cluster.max() + 1, 3))
    np.add.at(merged, cluster, vertices)
    merged /= np.bincount(cluster)[:, None]
    corner_vertex, sizes, keep = collapsed(cluster[corner_vertex], sizes)
    return rebuilt(figure, merged, corner_vertex, sizes, face_part[keep], f"decimated to {fraction:.0%}")


def collapsed(corner_vertex: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polygons with each vertex kept once, in order; those left with under 3 dropped. Returns the
    corners, the sizes and which of the polygons were kept."""
    polygon = np.repeat(np.arange(len(sizes)), sizes)
    _, first = np.unique(np.c_[polygon, corner_vertex], axis=0, return_index=True)
    first = np.sort(first)
    new_sizes = np.bincount(polygon[first], minlength=len(sizes))
    keep = new_sizes >= 3
    corners = first[keep[polygon[first]]]
    return corner_vertex[corners], new_sizes[keep], keep


def _part_cell(figure: Figure, part, fraction: float, membership: np.ndarray) -> float:
    """The grid cell that leaves the part about ``fraction`` of its faces, by bisection, its
    vertices clustering only with those the same parts use."""
    mesh = figure.mesh
    corner_vertex, sizes = mesh.polygons(part.faces)
    points = mesh.vertices[part.vertices]
    lookup = np.zeros(len(mesh.vertices), dtype=np.int64)
    lookup[part.vertices] = np.arange(len(part.vertices))
    local = lookup[corner_vertex]
    low, high = 1e-6 * np.ptp(points).max(), np.ptp(points, axis=0).max()
    target = fraction * len(sizes)
    for _ in range(CLUSTER_STEPS):
        cell = np.sqrt(low * high)
        keys = np.c_[membership[part.vertices], np.floor(points / cell).astype(np.int64)]
        _, cluster = np.unique(keys, axis=0, return_inverse=True)
        kept = len(collapsed(cluster.ravel()[local], sizes)[1])
        low, high = (cell, high) if kept > target else (low, cell)
    return float(np.sqrt(low * high))


# Subdivision

def subdivided(figure: Figure) -> Mesh:
    """Every n-gon split into n quads through its edges' middles and its centre, the shape unchanged."""
    corner_vertex, sizes, face_part = _polygons(figure)
    vertices = figure.mesh.vertices
    edges = np.sort(polygon_edges(corner_vertex, sizes), axis=1)
    unique_edges, edge_of_corner = np.unique(edges, axis=0, return_inverse=True)
    edge_of_corner = edge_of_corner.ravel()
    polygon = np.repeat(np.arange(len(sizes)), sizes)
    centres = np.zeros((len(sizes), 3))
    np.add.at(centres, polygon, vertices[corner_vertex])
    centres /= sizes[:, None]
    middle = len(vertices) + edge_of_corner
    centre = len(vertices) + len(unique_edges) + polygon
    starts = np.cumsum(sizes) - sizes
    previous = np.arange(len(corner_vertex)) - 1
    previous[starts] = starts + sizes - 1
    quads = np.stack([corner_vertex, middle, centre, middle[previous]], axis=1).ravel()
    points = np.r_[vertices, vertices[unique_edges].mean(axis=1), centres]
    return rebuilt(figure, points, quads, np.full(len(corner_vertex), 4), face_part[polygon], "subdivided once")


# Seams

def seam_vertices(figure: Figure, part: str, other: str) -> np.ndarray:
    """The part's vertices on its seam with the other part: those both use, or, where they use
    none in common, those within SEAM_REACH of the height beyond the nearest the two parts come."""
    mine, theirs = figure.parts[part].vertices, figure.parts[other].vertices
    shared = welded_vertices(figure, part, other)
    if len(shared):
        return shared
    distance, _ = cKDTree(figure.mesh.vertices[theirs]).query(figure.mesh.vertices[mine])
    return mine[distance <= distance.min() + SEAM_REACH * figure.height]


def _seams(figure: Figure) -> list[tuple[str, str]]:
    """Each part with a parent, and that parent."""
    return [(part.name, part.parent) for part in figure.parts.values() if part.parent is not None]


def recut(figure: Figure, toward: str) -> Mesh:
    """Each seam moved one ring of faces: toward='parent' gives the child the parent's faces that
    touch the seam, toward='child' the parent the child's; a part that would lose every face keeps them."""
    corner_vertex, sizes, face_part = _polygons(figure)
    names = list(figure.parts)
    moved = face_part.copy()
    taken = np.zeros(len(sizes), dtype=bool)
    for child, parent in _seams(figure):
        giver, taker = (parent, child) if toward == "parent" else (child, parent)
        seam = seam_vertices(figure, giver, taker)
        faces = figure.parts[giver].faces
        used = np.isin(figure.mesh.polygons(faces)[0], seam)
        touching = faces[np.bincount(np.repeat(np.arange(len(faces)), sizes[faces]), weights=used,
                                     minlength=len(faces)) > 0]
        touching = touching[~taken[touching]]
        if len(touching) and len(touching) < len(faces):
            moved[touching] = names.index(taker)
            taken[touching] = True
    for index in range(len(names)):  # a part emptied by several seams at once keeps its faces
        if not np.any(moved == index):
            moved[face_part == index] = index
    return rebuilt(figure, figure.mesh.vertices, corner_vertex, sizes, moved, f"seams re-cut toward the {toward}")


def gapped(figure: Figure, step: float = GAP_STEP) -> Mesh:
    """Every part given its own vertices, and each part's seam vertices moved ``step`` of the way
    toward the mean of their neighbours off the seam, so that the parts part."""
    corner_vertex, sizes, face_part = _polygons(figure)
    vertices = figure.mesh.vertices
    names = list(figure.parts)
    corner_part = np.repeat(face_part, sizes)
    pairs, own = np.unique(np.stack([corner_part, corner_vertex]), axis=1, return_inverse=True)
    own = own.ravel()
    points = vertices[pairs[1]].copy()
    edges = polygon_edges(own, sizes)
    for index, name in enumerate(names):
        neighbours = [p for p in (figure.parts[name].parent, *figure.children(name)) if p is not None]
        if not neighbours:
            continue
        seam = np.unique(np.concatenate([seam_vertices(figure, name, other) for other in neighbours]))
        mine = np.flatnonzero(pairs[0] == index)
        on_seam = mine[np.isin(pairs[1, mine], seam)]
        points[on_seam] += step * (_inner_means(points, edges, on_seam) - points[on_seam])
    return rebuilt(figure, points, own, sizes, face_part, "seams opened into gaps")


def _inner_means(points: np.ndarray, edges: np.ndarray, on_seam: np.ndarray) -> np.ndarray:
    """For each seam vertex, the mean of its neighbours (by the edges) off the seam; itself if it has none."""
    seam = np.zeros(len(points), dtype=bool)
    seam[on_seam] = True
    both = np.r_[edges, edges[:, ::-1]]
    inward = both[seam[both[:, 0]] & ~seam[both[:, 1]]]
    inward = np.unique(inward, axis=0)
    count = np.zeros(len(points))
    sums = np.zeros((len(points), 3))
    np.add.at(sums, inward[:, 0], points[inward[:, 1]])
    np.add.at(count, inward[:, 0], 1)
    here = count[on_seam, None]
    return np.where(here > 0, sums[on_seam] / np.maximum(here, 1), points[on_seam])


# Noise

def noisy(figure: Figure, size: float = 0.001, seed: int = NOISE_SEED) -> Mesh:
    """Every vertex moved by a random offset whose root-mean-square length is ``size`` of the height."""
    rng = np.random.default_rng(seed)
    offsets = rng.normal(size=figure.mesh.vertices.shape) * size * figure.height / np.sqrt(3)
    return dataclasses.replace(figure.mesh, vertices=figure.mesh.vertices + offsets,
                               source=f"{figure.mesh.source} (noise {size:.1%} of the height)")


# Reshaping

@dataclasses.dataclass(frozen=True)
class Bone:
    part: str
    start: np.ndarray  # the part's joint
    end: np.ndarray  # its children's joints' middle, or its farthest point
    moved: np.ndarray  # where the reshape puts start
    scale: np.ndarray  # 3 x 3: girth across the bone, length along it
    carry: np.ndarray  # 3 x 3: how the joints below move: by the length alone, or by the whole scale when even


def bones(figure: Figure, truth: dict[str, np.ndarray], shape: dict[str, tuple[float, float]]) -> list[Bone]:
    """Each part's bone and its reshaped map, parents first: a child's joint moves with its
    parent's bone's length, not its girth (soft tissue moves no joint)."""
    vertices = figure.mesh.vertices
    found: dict[str, Bone] = {}
    for part in figure.parts.values():
        start = _bone_start(figure, truth, part)
        farthest = vertices[part.vertices][np.argmax(np.linalg.norm(vertices[part.vertices] - start, axis=1))]
        ends = [np.mean([truth[c] for c in children if c in truth], axis=0)
                for children in (_continuing(figure, part), figure.children(part.name))
                if any(c in truth for c in children)]
        # a bone shorter than SHORTEST_BONE of the height (a joint authored on its parent's) has no direction
        end = next((e for e in ends if np.linalg.norm(e - start) > SHORTEST_BONE * figure.height), farthest)
        girth, length = shape.get(joint_class(part.name), (1.0, 1.0))
        along = end - start
        along = along / np.linalg.norm(along)
        lengthwise = np.outer(along, along)
        if joint_class(part.name) in UNIFORM:
            scale = carry = girth * np.eye(3)
        else:
            scale = length * lengthwise + girth * (np.eye(3) - lengthwise)
            carry = np.eye(3) + (length - 1) * lengthwise
        above = found.get(part.parent)
        moved = start if above is None else above.moved + above.carry @ (start - above.start)
        found[part.name] = Bone(part.name, start, end, moved, scale, carry)
    return list(found.values())


def _continuing(figure: Figure, part) -> list[str]:
    """The children a part's bone runs to: those up the spine (and the head) where it has them,
    so that the trunk's bone runs up its middle, not toward the shoulders; else all of them."""
    children = [c for c in figure.children(part.name) if not _is_leg(figure, part, c)]
    spine = [c for c in children if figure.parts[c].spine or joint_class(c) in ("neck", "head")]
    return spine or children


def _is_leg(figure: Figure, part, child: str) -> bool:
    """Whether the child hangs from the root part beside the spine (a thigh): the root's bone runs up the spine."""
    return part.parent is None and not figure.parts[child].spine and any(
        figure.parts[c].spine for c in figure.children(part.name))


def _bone_start(figure: Figure, truth: dict[str, np.ndarray], part) -> np.ndarray:
    """The part's joint; for the root, the middle of the joints of the parts beside its spine (the hips)."""
    if part.parent is not None or not figure.children(part.name):
        return np.asarray(truth.get(part.name, figure.mesh.vertices[part.vertices].mean(axis=0)), float)
    legs = [truth[c] for c in figure.children(part.name) if c in truth and _is_leg(figure, part, c)]
    return np.mean(legs, axis=0) if legs else np.asarray(truth[part.name], float)


def reshape_points(figure: Figure, skeleton: list[Bone], reach: float) -> np.ndarray:
    """The figure's vertices carried by the bones' maps: each by its own parts' bones, and by each
    other part's as half of exp(-distance / reach) from that part, so that the seams blend."""
    vertices = figure.mesh.vertices
    weights = np.zeros((len(vertices), len(skeleton)))
    for index, part in enumerate(figure.parts.values()):
        near, _ = cKDTree(vertices[part.vertices]).query(vertices)
        weights[:, index] = 0.5 * np.exp(-near / reach)
        weights[part.vertices, index] = 1.0
    weights /= weights.sum(axis=1, keepdims=True)
    carried = np.stack([b.moved + (vertices - b.start) @ b.scale.T for b in skeleton], axis=1)
    return np.einsum("vb,vbk->vk", weights, carried)


def reshaped(figure: Figure, truth: dict[str, np.ndarray], name: str) -> tuple[Mesh, dict[str, np.ndarray], float]:
    """The figure reshaped by SHAPES[name], each authored joint where its part's bone takes its
    start, and the ratio of the new height to the old."""
    skeleton = bones(figure, truth, SHAPES[name])
    vertices = reshape_points(figure, skeleton, BLEND_REACH * figure.height)
    bone_of = {b.part: b for b in skeleton}
    moved = {part: bone_of[part].moved + bone_of[part].carry @ (np.asarray(centre) - bone_of[part].start)
             if part in bone_of else np.asarray(centre, float) for part, centre in truth.items()}
    mesh = dataclasses.replace(figure.mesh, vertices=vertices, source=f"{figure.mesh.source} ({name})")
    return mesh, moved, float(np.ptp(vertices[:, 1]) / np.ptp(figure.mesh.vertices[:, 1]))
