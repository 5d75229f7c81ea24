"""Stage 5: assemble the H-Anim humanoid: joint hierarchy, segments with their meshes, sites.

A rigid skin: each part's mesh becomes the geometry of its joint's segment.
Coordinates stay in the humanoid's frame, so every joint's ``center`` is in
that frame too and a joint at rest has no rotation or translation.  A joint's
parent is the joint of its nearest present Poser ancestor that is also one
of its ancestors in the standard, so the hierarchy is always legal.
"""

from __future__ import annotations

import re

import numpy as np

from . import tables
from .errors import ConversionError
from .model import Figure, Geometry, Humanoid, HumanoidJoint, Mesh, Part, Segment, Skeleton


def build_humanoid(figure: Figure, skeleton: Skeleton, name: str | None = None, info: list[str] | None = None) -> Humanoid:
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
    vertices = figure.mesh.vertices
    bounds = np.array([vertices.min(axis=0), vertices.max(axis=0)])
    return Humanoid(
        name=humanoid_name(name or figure.mesh.source),
        version=figure.hanim_version,
        info=list(info or []),
        joints=_depth_first(joints, root.name),
        bounds=bounds,
        warnings=list(figure.warnings) + list(skeleton.warnings),
    )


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
