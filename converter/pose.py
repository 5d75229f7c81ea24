"""Posing a figure with the rigid skin: each segment moves rigidly with its joint.

Angles come as a JSON object from joint (H-Anim or Poser part name) to a rotation:
``[alpha, beta, gamma]`` or ``{"euler": [alpha, beta, gamma]}`` in degrees about the joint's own
axes (R = Rot(z, gamma) Rot(y, beta) Rot(x, alpha)), or ``{"axis_angle": [x, y, z, radians]}``
in the humanoid's frame; or as an --animation keyframe file, posed as it is at a given time.
The mesh moves as rigid.move_mesh moves it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .animate import load_json_object, motion_from_data, rotation_from_spec, rotations_at
from .build_humanoid import build_humanoid
from .errors import ConversionError
from .extract_joints import extract_joints
from .formats import obj
from .jobs import STDIO
from .joint_names import figure_joint
from .kinematics import Body
from .map_parts import map_parts, part_map
from .model import Figure, Humanoid, Mesh, Skeleton
from .rigid import move_mesh
from .units import from_y_up, to_metres

HANIM = "1.0"  # pose speaks H-Anim 1.0's joint names, as the X3D 3.3 output does


def joint_rotations(figure: Figure, body: Body, angles: dict, source: str = "") -> np.ndarray:
    """The X3D rotation of every joint, from angles keyed by H-Anim joint or Poser part."""
    rotations = np.tile(np.eye(3), (body.size, 1, 1))
    parts = {name: part.joint for name, part in figure.parts.items()}
    for key, value in angles.items():
        joint, why = figure_joint(key, figure.hanim_version, body.names, parts)
        if joint is None:
            raise ConversionError(why, source)
        rotations[body.index[joint]] = rotation_from_spec(body, joint, value, source)
    return rotations


def pose_rotations(figure: Figure, humanoid: Humanoid, body: Body, angles: dict, at: float | None,
                   source: str = "") -> np.ndarray:
    """Every joint's rotation from a flat object of angles, or from a keyframe file ("joints")
    as it plays at ``at`` seconds (default 0: its first keys)."""
    if "joints" not in angles:
        if at is not None:
            raise ConversionError("--at needs a keyframe file (one with 'joints'), and this is a flat object of "
                                  "rotations", source)
        return joint_rotations(figure, body, angles, source)
    motion = motion_from_data(humanoid, angles, source)
    at = 0.0 if at is None else at
    if not 0 <= at <= motion.cycle_interval:
        raise ConversionError(f"--at {at:g} is outside the animation's 0-{motion.cycle_interval:g} s", source)
    return rotations_at(body, motion, at / motion.cycle_interval)


def pose_mesh(figure: Figure, skeleton: Skeleton, rotations: np.ndarray) -> Mesh:
    """The figure's mesh with every joint turned by its rotation about its centre."""
    body = Body.from_humanoid(build_humanoid(figure, skeleton))
    return move_mesh(figure, body, body.transforms_from_rotations(rotations))


def pose_file(source: str | Path, target: str | Path, angles_path: str | Path, up: str | None = None,
              mapping: str | Path | None = None, at: float | None = None) -> Figure:
    """Read an OBJ ('-': standard input), pose it with the angles file, and write the posed OBJ
    ('-': standard output, once it is whole) in the same units and axes."""
    from .jobs import readable, write_stdout
    from .pipeline import check_writable, write_atomically

    if str(target) != STDIO:
        check_writable(target)
    angles = load_json_object(angles_path, "angles")
    with readable(str(source)) as path:  # within it, messages name <stdin> rather than the file it is kept in
        figure = to_metres(map_parts(obj.read(path), HANIM, part_map(HANIM, mapping)), "m", up)
        skeleton = extract_joints(figure)
        humanoid = build_humanoid(figure, skeleton)
        body = Body.from_humanoid(humanoid)
        posed = pose_mesh(figure, skeleton, pose_rotations(figure, humanoid, body, angles, at, str(angles_path)))
    up = figure.units.up
    posed = dataclasses.replace(posed, vertices=from_y_up(posed.vertices, up),
                                normals=None if posed.normals is None else from_y_up(posed.normals, up))
    data = obj.mesh_bytes(posed)
    if str(target) == STDIO:
        write_stdout(data)
    else:
        write_atomically(target, data)
    return figure
