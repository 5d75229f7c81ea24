"""Posing a figure with the rigid skin: each segment moves rigidly with its joint.

Angles come as a JSON object from joint (H-Anim or Poser part name) to a rotation:
``[alpha, beta, gamma]`` or ``{"euler": [alpha, beta, gamma]}`` in degrees about the joint's own
axes (R = Rot(z, gamma) Rot(y, beta) Rot(x, alpha)), or ``{"axis_angle": [x, y, z, radians]}``
in the humanoid's frame.  The mesh moves as rigid.move_mesh moves it.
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
from .rigid import move_mesh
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
    return move_mesh(figure, body, body.transforms_from_rotations(rotations))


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
    write_atomically(target, obj.mesh_bytes(posed))
    return figure
