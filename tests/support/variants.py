"""Figures made from figures: posed rigidly about known joint centres, or with their seams unwelded.

They give the accuracy benchmark and the tests figures whose true joints are known in every
posture: a rigid pose moves each true centre with its parent's segment.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from converter.build_humanoid import build_humanoid
from converter.kinematics import Body, rotation_of
from converter.model import Figure, Joint, Mesh, Skeleton
from converter.pose import pose_mesh

# Postures as X3D rotations (axis x, y, z, degrees) in the humanoid's frame: +Y up, +Z forward,
# +X to the figure's left.
POSTURES: dict[str, dict[str, tuple[float, float, float, float]]] = {
    "arms_raised": {"l_shoulder": (0, 0, 1, 140), "r_shoulder": (0, 0, 1, -140)},
    "seated": {"l_hip": (1, 0, 0, -90), "r_hip": (1, 0, 0, -90), "l_knee": (1, 0, 0, 90), "r_knee": (1, 0, 0, 90)},
    "mid_stride": {"l_hip": (1, 0, 0, -28), "r_hip": (1, 0, 0, 18), "r_knee": (1, 0, 0, 30), "l_knee": (1, 0, 0, 8),
                   "l_shoulder": (1, 0, 0, 20), "r_shoulder": (1, 0, 0, -20), "l_elbow": (1, 0, 0, -15)},
}


def skeleton_from(centres: dict[str, np.ndarray], root: np.ndarray, figure: Figure) -> Skeleton:
    """A skeleton with given joint centres (part -> centre), as a figure's authored truth."""
    joints = {part.name: Joint(part.name, part.joint, np.asarray(centres.get(part.name, root), float), 0.0, 0, "given")
              for part in figure.parts.values()}
    return Skeleton(np.asarray(root, float), joints, [])


def posed_figure(figure: Figure, skeleton: Skeleton, posture: dict) -> tuple[Figure, dict[str, np.ndarray]]:
    """The figure posed about the skeleton's centres, and where each part's centre goes."""
    body = Body.from_humanoid(build_humanoid(figure, skeleton))
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    for joint, (x, y, z, degrees) in posture.items():
        if joint in body.index:
            rotations[body.index[joint]] = rotation_of(np.array([x, y, z, np.radians(degrees)]))
    mesh = pose_mesh(figure, skeleton, rotations)
    motions = body.transforms_from_rotations(rotations)
    centres = {}
    for name, joint in skeleton.joints.items():
        motion = motions[body.index[figure.parts[name].joint]]
        centres[name] = motion[:3, :3] @ joint.centre + motion[:3, 3]
    return dataclasses.replace(figure, mesh=mesh), centres


def unwelded(figure: Figure) -> Mesh:
    """The figure's mesh with every part given its own copy of the vertices it shares."""
    mesh = figure.mesh
    part_of_face = np.empty(mesh.face_count, dtype=np.int64)
    for code, part in enumerate(figure.parts.values()):
        part_of_face[part.faces] = code
    corner_part = np.repeat(part_of_face, mesh.face_sizes())
    pairs, corner_vertex = np.unique(np.stack([corner_part, mesh.corner_vertex]), axis=1, return_inverse=True)
    return dataclasses.replace(mesh, vertices=mesh.vertices[pairs[1]], corner_vertex=corner_vertex.astype(np.int32))
