"""Skinned humanoids: one mesh over the whole body, and each joint's weights on its vertices
(HAnimHumanoid skin and skinCoord, HAnimJoint skinCoordIndex and skinCoordWeight), rigid or
blended across the seams; bench/ACCURACY.md gives the blend's reasons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import NearestTree, median_edge
from .model import MAX_INFLUENCES, Figure, Part, Skeleton

BAND = 0.2  # the blend's reach on either side of a seam, as a fraction of the child part's reach
EDGES_PER_BAND = 3  # and at least this many median edges of the coarser of the two parts
SEAM_SHARE = 0.5  # the other side's weight on a vertex lying on the seam; the most other sides get


def skin_weights(figure: Figure, skeleton: Skeleton,
                 smooth: bool = False) -> tuple[Part, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """The skin as one pseudo-part over every face of every part, and the weights on its vertices
    (joint -> (indices into the part's vertices, weights))."""
    parts = list(figure.parts.values())
    owner = vertex_owners(figure)
    vertices = np.flatnonzero(owner >= 0)
    local = np.full(len(owner), -1, dtype=np.int64)
    local[vertices] = np.arange(len(vertices))
    body = Part("skin", None, parts[0].joint, np.concatenate([p.faces for p in parts]), vertices, [])
    vertex, joint, weight = np.arange(len(vertices)), owner[vertices], np.ones(len(vertices))
    if smooth:
        vertex, joint, weight = _blended(figure, skeleton, owner, local)
    vertex, joint, weight = _strongest(vertex, joint, weight, len(vertices))
    order = np.lexsort((vertex, joint))
    vertex, joint, weight = vertex[order], joint[order], weight[order]
    bounds = np.searchsorted(joint, np.arange(len(parts) + 1))
    weights = {parts[p].joint: (vertex[bounds[p]:bounds[p + 1]], weight[bounds[p]:bounds[p + 1]])
               for p in range(len(parts)) if bounds[p + 1] > bounds[p]}
    return body, weights


def vertex_owners(figure: Figure) -> np.ndarray:
    """For each mesh vertex, the index of the part that most of its face corners belong to
    (the later part, a child, on a tie), or -1 for a vertex no face uses."""
    vertex, part, counts = _vertex_parts(figure)
    order = np.lexsort((part, counts, vertex))  # the winner of each vertex comes last
    last = np.r_[vertex[order][1:] != vertex[order][:-1], True]
    owner = np.full(len(figure.mesh.vertices), -1, dtype=np.int64)
    owner[vertex[order][last]] = part[order][last]
    return owner


def _vertex_parts(figure: Figure) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each (vertex, part) that a face corner joins, sorted by vertex, with its count of corners."""
    mesh, parts = figure.mesh, list(figure.parts.values())
    face_part = figure.face_parts()
    faces = np.flatnonzero(face_part >= 0)
    corners, sizes = mesh.corners(faces)
    keys = mesh.corner_vertex[corners].astype(np.int64) * len(parts) + np.repeat(face_part[faces], sizes)
    pairs, counts = np.unique(keys, return_counts=True)
    return pairs // len(parts), pairs % len(parts), counts


@dataclass
class Seam:
    """Where two parts meet: near here each takes a share of the other's vertices."""

    part: int  # the part whose size sets the band: the child, or the smaller of two
    other: int
    points: np.ndarray
    band: float


def seams(figure: Figure, skeleton: Skeleton) -> list[Seam]:
    """Each part's seam with its parent, the boundary set S (which unwelded meshes have too), and
    where welded parts share vertices without being parent and child (an upper arm against the
    chest, beside the collar)."""
    parts = list(figure.parts.values())
    index = {p.name: i for i, p in enumerate(parts)}
    found: dict[tuple[int, int], np.ndarray] = {}
    for child in parts:
        joint = skeleton.joints.get(child.name)
        if child.parent is not None and joint is not None and joint.boundary is not None and len(joint.boundary):
            found[index[child.name], index[child.parent]] = joint.boundary
    for (a, b), vertices in _shared_vertices(figure).items():
        if (a, b) in found or (b, a) in found:
            continue
        smaller, larger = sorted((a, b), key=lambda p: len(parts[p].vertices))
        found[smaller, larger] = figure.mesh.vertices[vertices]
    return [Seam(a, b, points, seam_band(figure, parts[a], parts[b], points)) for (a, b), points in found.items()]


def _shared_vertices(figure: Figure) -> dict[tuple[int, int], np.ndarray]:
    """(part, part) -> the vertices that faces of both use."""
    vertex, part, _ = _vertex_parts(figure)
    pairs = []
    for step in range(1, MAX_INFLUENCES):  # a vertex rarely joins more than four parts
        same = vertex[step:] == vertex[:-step]
        pairs.append(np.c_[part[:-step][same], part[step:][same], vertex[step:][same]])
    pairs = np.concatenate(pairs)
    if not len(pairs):
        return {}
    keys, inverse = np.unique(np.sort(pairs[:, :2], axis=1), axis=0, return_inverse=True)
    order = np.argsort(inverse.ravel(), kind="stable")
    bounds = np.searchsorted(inverse.ravel()[order], np.arange(len(keys) + 1))
    return {(int(a), int(b)): pairs[order[bounds[k]:bounds[k + 1]], 2] for k, (a, b) in enumerate(keys)}


def _blended(figure: Figure, skeleton: Skeleton, owner: np.ndarray, local: np.ndarray):
    """(vertex, part, weight) triplets: each vertex's own part, and the parts across nearby seams."""
    points = figure.mesh.vertices
    owned = np.argsort(owner, kind="stable")
    starts = np.searchsorted(owner[owned], np.arange(len(figure.parts) + 1))
    vertices_of = lambda p: owned[starts[p]:starts[p + 1]]  # noqa: E731
    foreign = []
    for seam in seams(figure, skeleton):
        tree = NearestTree(seam.points)
        for side, other in ((vertices_of(seam.part), seam.other), (vertices_of(seam.other), seam.part)):
            distance, _ = tree.query(points[side], distance_upper_bound=seam.band)
            near = np.isfinite(distance)
            foreign.append((local[side[near]], np.full(near.sum(), other), SEAM_SHARE * (1 - distance[near] / seam.band)))
    vertices = np.flatnonzero(owner >= 0)
    if not foreign:
        return np.arange(len(vertices)), owner[vertices], np.ones(len(vertices))
    vertex, joint, weight = (np.concatenate(column) for column in zip(*foreign))
    taken = np.bincount(vertex, weight, minlength=len(vertices))
    weight = weight * (SEAM_SHARE / np.maximum(taken, SEAM_SHARE))[vertex]
    own = 1 - np.minimum(taken, SEAM_SHARE)
    return np.r_[np.arange(len(vertices)), vertex], np.r_[owner[vertices], joint], np.r_[own, weight]


def seam_band(figure: Figure, part: Part, other: Part, seam: np.ndarray) -> float:
    """How far from a seam the two parts blend: a share of part's reach from the seam, and a few
    edges of the coarser part at least."""
    reach = float(np.sqrt(np.max(np.sum((figure.mesh.vertices[part.vertices] - seam.mean(axis=0)) ** 2, axis=1))))
    mesh = figure.mesh
    edge = max(median_edge(mesh.vertices, *mesh.polygons(p.faces)) for p in (part, other))
    return max(BAND * reach, EDGES_PER_BAND * edge)


def _strongest(vertex: np.ndarray, joint: np.ndarray, weight: np.ndarray, count: int):
    """At most MAX_INFLUENCES joints per vertex, the heaviest, one triplet per (vertex, joint),
    and weights rescaled to sum to 1."""
    span = int(joint.max(initial=0)) + 1
    keys, inverse = np.unique(vertex.astype(np.int64) * span + joint, return_inverse=True)
    weight = np.bincount(inverse, weight)
    vertex, joint = keys // span, keys % span
    keep = weight > 0
    vertex, joint, weight = vertex[keep], joint[keep], weight[keep]
    order = np.lexsort((-weight, vertex))
    vertex, joint, weight = vertex[order], joint[order], weight[order]
    first = np.searchsorted(vertex, vertex)
    keep = np.arange(len(vertex)) - first < MAX_INFLUENCES
    vertex, joint, weight = vertex[keep], joint[keep], weight[keep]
    weight = weight / np.bincount(vertex, weight, minlength=count)[vertex]
    return vertex, joint, weight
