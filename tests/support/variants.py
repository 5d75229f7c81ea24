"""Figures made from figures: posed rigidly about known joint centres, or with their seams unwelded.

They give the accuracy benchmark and the tests figures whose true joints are known in every
posture: a rigid pose moves each true centre with its parent's segment.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from converter import tables
from converter.build_humanoid import build_humanoid
from converter.extract_joints import extract_joints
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


def authored_pivots(figure: Figure, truth: dict) -> Skeleton:
    """The skeleton to pose a figure about: its authored joints (truth.json's), but a part the
    truth's skip list leaves out turns about its found joint (No's and Mi's heads are authored at
    waist height, ../shared/models/README.md); the root at the authored hip."""
    centres = {part: np.array(c) for part, c in truth["joints"].items()}
    found = extract_joints(figure).joints
    centres.update({part: found[part].centre for part in truth.get("skip", [])
                    if figure.parts.get(part) and figure.parts[part].parent})
    return skeleton_from(centres, centres.get("hip", figure.mesh.vertices.mean(axis=0)), figure)


def posed_figure(figure: Figure, skeleton: Skeleton, posture: dict) -> tuple[Figure, dict[str, np.ndarray]]:
    """The figure posed about the skeleton's centres, and where each part's centre goes."""
    return posed_by(figure, skeleton, {joint: rotation_of(np.array([x, y, z, np.radians(degrees)]))
                                       for joint, (x, y, z, degrees) in posture.items()})


def posed_by(figure: Figure, skeleton: Skeleton, turns: dict[str, np.ndarray]) -> tuple[Figure, dict[str, np.ndarray]]:
    """The figure posed about the skeleton's centres by X3D joint rotations (joint -> 3x3), and
    where each part's centre goes."""
    body = Body.from_humanoid(build_humanoid(figure, skeleton))
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    for joint, rotation in turns.items():
        if joint in body.index:
            rotations[body.index[joint]] = rotation
    mesh = pose_mesh(figure, skeleton, rotations)
    motions = body.transforms_from_rotations(rotations)
    centres = {}
    for name, joint in skeleton.joints.items():
        motion = motions[body.index[figure.parts[name].joint]]
        centres[name] = motion[:3, :3] @ joint.centre + motion[:3, 3]
    return dataclasses.replace(figure, mesh=mesh), centres


# Postures within human joint ranges (schemas/joint-ranges.tsv)

def range_rows(figure: Figure) -> list[tables.JointRange]:
    """The rows of joint-ranges.tsv for the figure's joints, in the table's order."""
    present = {_hanim_1(part.joint) for part in figure.parts.values()}
    return [row for row in tables.joint_ranges() if row.joint in present]


def ranged_posture(figure: Figure, skeleton: Skeleton, angles) -> dict[str, np.ndarray]:
    """X3D joint rotations (figure's joint name -> 3x3), one angle (degrees) per row of
    range_rows(figure): each joint turned about its rows' axes, the last row's first."""
    centre = {_hanim_1(figure.parts[p].joint): j.centre for p, j in skeleton.joints.items() if p in figure.parts}
    name = {_hanim_1(part.joint): part.joint for part in figure.parts.values()}
    turns: dict[str, np.ndarray] = {}
    for row, degrees in zip(range_rows(figure), angles):
        axis = _range_axis(figure, skeleton, centre, row)
        turn = rotation_of(np.r_[axis / np.linalg.norm(axis), np.radians(degrees)])
        turns[name[row.joint]] = turns.get(name[row.joint], np.eye(3)) @ turn
    return turns


AXES = dict(zip("xyz", np.eye(3)))


def _range_axis(figure: Figure, skeleton: Skeleton, centre: dict, row: tables.JointRange) -> np.ndarray:
    """A joint-ranges.tsv row's axis in the figure as modelled."""
    if row.axis in AXES:
        return AXES[row.axis]
    if row.axis == "bone":
        children = [_hanim_1(p.joint) for p in figure.parts.values()
                    if p.parent and _hanim_1(figure.parts[p.parent].joint) == row.joint]
        return np.mean([centre[c] for c in children], axis=0) - centre[row.joint]
    side = row.joint[:2]
    knuckles = centre[side + "index1"] - centre[side + "pinky1"]
    if row.axis == "knuckles":
        return knuckles
    return np.cross(centre[side + "middle1"] - centre[side + "wrist"], knuckles)


def _hanim_1(joint: str) -> str:
    return tables.hanim_1_equivalents().get(joint, joint)


def unwelded(figure: Figure) -> Mesh:
    """The figure's mesh with every part given its own copy of the vertices it shares."""
    mesh = figure.mesh
    part_of_face = np.empty(mesh.face_count, dtype=np.int64)
    for code, part in enumerate(figure.parts.values()):
        part_of_face[part.faces] = code
    corner_part = np.repeat(part_of_face, mesh.face_sizes())
    pairs, corner_vertex = np.unique(np.stack([corner_part, mesh.corner_vertex]), axis=1, return_inverse=True)
    return dataclasses.replace(mesh, vertices=mesh.vertices[pairs[1]], corner_vertex=corner_vertex.astype(np.int32))
