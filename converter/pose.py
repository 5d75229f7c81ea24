"""Posing a figure with the rigid skin: each segment moves rigidly with its joint.

Angles come as a JSON object from joint (H-Anim or Poser part name) to a rotation:
``[alpha, beta, gamma]`` or ``{"euler": [alpha, beta, gamma]}`` in degrees about the joint's own
axes (R = Rot(z, gamma) Rot(y, beta) Rot(x, alpha)), or ``{"axis_angle": [x, y, z, radians]}``
in the humanoid's frame.  A vertex that several parts share (a welded seam) follows the part
furthest down the hierarchy, so every child segment moves exactly rigidly.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .animate import load_json_object, rotation_from_spec
from .build_humanoid import build_humanoid
from .errors import ConversionError
from .extract_joints import extract_joints
from .formats import obj
from .kinematics import Body
from .map_parts import map_parts, part_map
from .model import Figure, Mesh, Skeleton
from .units import from_y_up, to_metres


def joint_rotations(figure: Figure, body: Body, angles: dict, source: str = "") -> np.ndarray:
    """The X3D rotation of every joint, from angles keyed by H-Anim joint or Poser part."""
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    for key, value in angles.items():
        joint = figure.parts[key].joint if key in figure.parts else key
        if joint not in body.index:
            raise ConversionError(f"{key!r} is no joint or part of this figure", source)
        rotations[body.index[joint]] = rotation_from_spec(body, joint, value, source)
    return rotations


def pose_mesh(figure: Figure, skeleton: Skeleton, rotations: np.ndarray) -> Mesh:
    """The figure's mesh with every joint turned by its rotation about its centre."""
    body = Body.from_humanoid(build_humanoid(figure, skeleton))
    motions = body.transforms_from_rotations(rotations)
    depth = _depths(body)
    mesh = figure.mesh
    face_joint = np.empty(mesh.face_count, dtype=np.int64)
    for part in figure.parts.values():
        face_joint[part.faces] = body.index[part.joint]
    corner_joint = np.repeat(face_joint, mesh.face_sizes())
    vertex_joint = _deepest_owner(mesh.corner_vertex, corner_joint, depth, len(mesh.vertices))
    vertices = np.einsum("nij,nj->ni", motions[vertex_joint, :3, :3], mesh.vertices) + motions[vertex_joint, :3, 3]
    normals = mesh.normals
    if normals is not None and mesh.corner_normal is not None:
        used = mesh.corner_normal >= 0
        normal_joint = _deepest_owner(mesh.corner_normal[used], corner_joint[used], depth, len(normals))
        normals = np.einsum("nij,nj->ni", motions[normal_joint, :3, :3], normals)
    return dataclasses.replace(mesh, vertices=vertices, normals=normals)


def _depths(body: Body) -> np.ndarray:
    depth = np.zeros(body.size, dtype=np.int64)
    for i in range(body.size):
        depth[i] = depth[body.parent[i]] + 1 if body.parent[i] >= 0 else 0
    return depth


def _deepest_owner(items: np.ndarray, item_joint: np.ndarray, depth: np.ndarray, count: int) -> np.ndarray:
    """For each item (vertex or normal), the deepest joint among the corners that use it."""
    key = np.full(count, -1, dtype=np.int64)
    np.maximum.at(key, items, depth[item_joint] * len(depth) + item_joint)
    return np.where(key >= 0, key % len(depth), 0)


def pose_file(source: str | Path, target: str | Path, angles_path: str | Path, up: str = "y",
              mapping: str | Path | None = None) -> Figure:
    """Read an OBJ, pose it with the angles file, write the posed OBJ in the same units and axes."""
    from .pipeline import check_writable, write_atomically

    check_writable(target)
    angles = load_json_object(angles_path, "angles")
    figure = to_metres(map_parts(obj.read(source), "1.0", part_map("1.0", mapping)), "m", up)
    skeleton = extract_joints(figure)
    body = Body.from_humanoid(build_humanoid(figure, skeleton))
    posed = pose_mesh(figure, skeleton, joint_rotations(figure, body, angles, str(angles_path)))
    posed = dataclasses.replace(posed, vertices=from_y_up(posed.vertices, up),
                                normals=None if posed.normals is None else from_y_up(posed.normals, up))
    write_atomically(target, obj.encode(posed))
    return figure
