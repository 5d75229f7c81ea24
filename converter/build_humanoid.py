"""Assemble the H-Anim humanoid: its joint hierarchy in the humanoid's frame, a segment per part
with its mesh, the sites, and optionally one skin; bench/ACCURACY.md gives the reasons.
"""

from __future__ import annotations

import re

import numpy as np

from . import tables
from .errors import ConversionError
from .model import Figure, Geometry, Humanoid, HumanoidJoint, Mesh, Part, Segment, Skeleton, Skin
from .options import SKINS
from .skin import skin_weights


def build_humanoid(figure: Figure, skeleton: Skeleton, name: str | None = None, info: list[str] | None = None,
                   skin: str = "segments", smooth_weights: bool = False) -> Humanoid:
    """The H-Anim humanoid: its joint tree, a segment per part, and with ``skin="skinned"`` one
    skin weighted to the joints as well (smoothly across the seams with ``smooth_weights``)."""
    if skin not in SKINS:
        raise ValueError(f"skin must be one of {', '.join(SKINS)}")
    standard = tables.standard(figure.hanim_version)
    _check_joint_names(figure, standard)
    root = HumanoidJoint(standard.root, skeleton.root.copy(), None, None)
    renumber = np.empty(len(figure.mesh.vertices), dtype=np.int32)  # shared scratch: vertex -> place in its part
    joints = {root.name: root}
    for part in figure.parts.values():
        parent = _legal_parent(figure, part, standard)
        segment = Segment(
            name=standard.joints[part.joint].segment,
            part=part.name,
            geometry=segment_geometry(figure.mesh, part, renumber),
            sites=[s for s in skeleton.sites if s.part == part.name],
        )
        joints[part.joint] = HumanoidJoint(part.joint, skeleton.joints[part.name].centre.copy(), parent, segment)
        joints[parent].children.append(part.joint)
    pelvis = figure.root.joint
    _set_initial_rotations(joints, root.name, pelvis, skeleton.posture)
    if skeleton.posture and np.any(skeleton.posture_shift):
        root.translation = skeleton.posture_shift.copy()
    vertices = figure.mesh.vertices
    bounds = np.array([vertices.min(axis=0), vertices.max(axis=0)])
    view = bounds
    if skeleton.posture_bounds is not None:  # the views frame the posture shown and the rest pose
        view = np.array([np.minimum(bounds[0], skeleton.posture_bounds[0]), np.maximum(bounds[1], skeleton.posture_bounds[1])])
    return Humanoid(
        name=humanoid_name(name or figure.mesh.source),
        version=figure.hanim_version,
        info=list(info or []),
        joints=_depth_first(joints, root.name),
        bounds=bounds,
        warnings=list(figure.warnings) + list(skeleton.warnings),
        loa=level_of_articulation(set(joints), standard),
        view_bounds=view,
        skin=skinned(figure, skeleton, smooth_weights, renumber) if skin == "skinned" else None,
    )


def skinned(figure: Figure, skeleton: Skeleton, smooth: bool, renumber: np.ndarray | None = None) -> Skin:
    """One skin over every part, weighted to the joints (smoothly across the seams with ``smooth``)."""
    body, weights = skin_weights(figure, skeleton, smooth)
    geometry = segment_geometry(figure.mesh, body, renumber)
    # the file's normals would stay put while the skin bends: leave shading to the browser
    geometry.normals = geometry.normal_index = None
    return Skin(geometry, weights)


def _set_initial_rotations(joints: dict[str, HumanoidJoint], root: str, pelvis: str,
                           posture: dict[str, np.ndarray]) -> None:
    """Joint rotations that show the posture: each segment's rotation from rest, seen from its
    parent joint's segment.  The root takes the pelvis's, so the spine and the legs turn with it."""
    if not posture:
        return
    world = {root: posture.get(pelvis, np.eye(3))}
    for name, joint in joints.items():  # parents before children
        if name == root:
            joint.rotation = world[root]
            continue
        world[name] = posture.get(name, world[joint.parent])
        joint.rotation = world[joint.parent].T @ world[name]


def level_of_articulation(joints: set[str], standard: tables.Standard) -> int:
    """The highest H-Anim LOA whose every joint the humanoid has (each LOA includes the lower
    ones); -1 when not even LOA 0's root is there."""
    levels = sorted({j.loa for j in standard.joints.values()})
    reached = -1
    for level in levels:
        if any(j.loa <= level and j.name not in joints for j in standard.joints.values()):
            break
        reached = level
    return reached


def humanoid_name(source: str) -> str:
    """A name for the humanoid from the file name: an XML NMTOKEN that starts with a letter."""
    stem = re.split(r"[\\/]", source)[-1].split(".")[0]
    token = re.sub(r"[^A-Za-z0-9_]+", "_", stem).strip("_") or "humanoid"
    return token if token[0].isalpha() else "h_" + token


def _check_joint_names(figure: Figure, standard: tables.Standard) -> None:
    seen: dict[str, str] = {}
    for part in figure.parts.values():
        if part.joint not in standard.joints:
            raise ConversionError(f"part {part.name}: {part.joint} is no H-Anim {standard.version} joint", figure.mesh.source)
        if part.joint in seen:
            raise ConversionError(
                f"parts {seen[part.joint]} and {part.name} both map to joint {part.joint}", figure.mesh.source
            )
        seen[part.joint] = part.name


def _legal_parent(figure: Figure, part: Part, standard: tables.Standard) -> str:
    """The joint of part's nearest present ancestor that is also its joint's ancestor in the standard, else the root."""
    allowed = set(standard.ancestors(part.joint))
    ancestor = part.parent
    while ancestor is not None:
        joint = figure.parts[ancestor].joint
        if joint in allowed:
            return joint
        ancestor = figure.parts[ancestor].parent
    return standard.root


def _depth_first(joints: dict[str, HumanoidJoint], root: str) -> list[HumanoidJoint]:
    order, stack = [], [root]
    while stack:
        joint = joints[stack.pop()]
        order.append(joint)
        stack.extend(reversed(joint.children))
    return order


def segment_geometry(mesh: Mesh, part: Part, renumber: np.ndarray | None = None) -> Geometry:
    """The part's faces as an IndexedFaceSet over its own vertices.

    ``renumber`` is scratch space of one int per mesh vertex, to be reused across parts.
    """
    corners, sizes = mesh.corners(part.faces)
    renumber = np.empty(len(mesh.vertices), dtype=np.int32) if renumber is None else renumber
    renumber[part.vertices] = np.arange(len(part.vertices), dtype=np.int32)
    points, coord_index = _with_face_ends(mesh.vertices[part.vertices], renumber[mesh.corner_vertex[corners]], sizes)
    geometry = Geometry(points=points, coord_index=coord_index)
    for attribute, values in (("normal", mesh.normals), ("texcoord", mesh.texcoords)):
        per_corner = getattr(mesh, f"corner_{attribute}")
        if values is None or per_corner is None:
            continue
        used = per_corner[corners]
        if (used < 0).any():
            continue  # some faces of the part have none: leave them all to the browser
        data, index = _local_indices(values, used, sizes)
        setattr(geometry, f"{attribute}s", data)
        setattr(geometry, f"{attribute}_index", index)
    return geometry


def _local_indices(values: np.ndarray, indices: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows used, and the indices renumbered into them, each face ended by -1."""
    used, local = np.unique(indices, return_inverse=True)
    return _with_face_ends(values[used], local, sizes)


def _with_face_ends(rows: np.ndarray, local: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if len(sizes) and (sizes == sizes[0]).all():
        # faces of one size (all triangles, say): a column of -1 beside them
        return rows, np.c_[local.reshape(-1, sizes[0]), np.full(len(sizes), -1)].astype(np.int32).ravel()
    index = np.full(len(local) + len(sizes), -1, dtype=np.int32)
    index[np.arange(len(local)) + np.repeat(np.arange(len(sizes)), sizes)] = local
    return rows, index
