"""The rigid skin: a figure's mesh moved segment by segment, each part with its joint, a vertex
that several parts share with the part furthest down the hierarchy.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .kinematics import Body, rest_frames
from .model import Figure, Mesh, Skeleton


def part_body(figure: Figure, skeleton: Skeleton) -> Body:
    """The joints of the figure's parts, each under its parent part's joint, parents first."""
    parts = list(figure.parts.values())
    index = {p.name: i for i, p in enumerate(parts)}
    parent = np.array([index[p.parent] if p.parent else -1 for p in parts])
    centre = np.array([skeleton.joints[p.name].centre for p in parts], dtype=float)
    return Body([p.joint for p in parts], parent, centre, rest_frames(parent, centre))


def move_mesh(figure: Figure, body: Body, motions: np.ndarray) -> Mesh:
    """The mesh with each part's vertices and normals moved by its joint's 4x4 motion."""
    depth = _depths(body)
    mesh = figure.mesh
    part_joint = np.array([body.index[p.joint] for p in figure.parts.values()])
    corner_joint = np.repeat(part_joint[figure.face_parts()], mesh.face_sizes())
    vertex_joint = _deepest_owner(mesh.corner_vertex, corner_joint, depth, len(mesh.vertices))
    vertices = np.einsum("nij,nj->ni", motions[vertex_joint, :3, :3], mesh.vertices) + motions[vertex_joint, :3, 3]
    normals = mesh.normals
    if normals is not None and mesh.corner_normal is not None:
        used = mesh.corner_normal >= 0
        normal_joint = _deepest_owner(mesh.corner_normal[used], corner_joint[used], depth, len(normals))
        normals = np.einsum("nij,nj->ni", motions[normal_joint, :3, :3], normals)
    return dataclasses.replace(mesh, vertices=vertices, normals=normals)


def _depths(body: Body) -> np.ndarray:
    """Each joint's depth in the hierarchy: 0 for the root."""
    depth = np.zeros(body.size, dtype=np.int64)
    for i in range(body.size):
        depth[i] = depth[body.parent[i]] + 1 if body.parent[i] >= 0 else 0
    return depth


def _deepest_owner(items: np.ndarray, item_joint: np.ndarray, depth: np.ndarray, count: int) -> np.ndarray:
    """For each item (vertex or normal), the deepest joint among the corners that use it."""
    key = np.full(count, -1, dtype=np.int64)
    np.maximum.at(key, items, depth[item_joint] * len(depth) + item_joint)
    return np.where(key >= 0, key % len(depth), 0)
