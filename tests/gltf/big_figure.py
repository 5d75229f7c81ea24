"""A figure of more vertices than 16-bit indices reach: a sample with every face cut into four,
again and again, its parts kept (trimesh.remesh.subdivide keeps each face's four together)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from converter.formats import obj
from converter.geometry import fan_corners
from converter.model import Mesh


def subdivided(source: Path, target: Path, more_than: int) -> Path:
    """source's triangles subdivided until the figure has more than ``more_than`` vertices, as OBJ."""
    mesh = obj.read(source)
    sizes = mesh.face_sizes()
    vertices = mesh.vertices
    faces = mesh.corner_vertex[fan_corners(mesh.face_start[:-1], sizes)]
    groups = np.repeat(mesh.face_group, sizes - 2)
    while len(vertices) <= more_than:
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
        groups = np.repeat(groups, 4)
    big = Mesh(str(target), vertices, np.arange(0, 3 * len(faces) + 1, 3), faces.ravel().astype(np.int32),
               groups.astype(np.int32), mesh.group_names, mesh.group_lines)
    target.write_bytes(obj.mesh_bytes(big))
    return target
