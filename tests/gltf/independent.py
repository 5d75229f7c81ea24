"""The tests' own reading of glTF and X3D, written from the two standards and sharing no code with
converter/: a glTF file's JSON, buffers and accessors, where its nodes sit in the scene, and where
an X3D document's HAnimJoints put their centres.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np
from lxml import etree

GLB_MAGIC = b"glTF"
JSON_CHUNK, BIN_CHUNK = 0x4E4F534A, 0x004E4942
COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_gltf(path: str | Path) -> tuple[dict, list[bytes]]:
    """A .glb's or .gltf's JSON and its buffers' bytes (data URIs decoded, files beside it read)."""
    path = Path(path)
    data = path.read_bytes()
    if data[:4] == GLB_MAGIC:
        document, binary = _glb_chunks(data)
    else:
        document, binary = json.loads(data), None
    buffers = []
    for buffer in document.get("buffers", []):
        uri = buffer.get("uri")
        if uri is None:
            buffers.append(binary)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((path.parent / unquote(uri)).read_bytes())
    return document, buffers


def _glb_chunks(data: bytes) -> tuple[dict, bytes | None]:
    _, version, length = struct.unpack_from("<4sII", data)
    assert version == 2 and length == len(data), (version, length, len(data))
    at, document, binary = 12, None, None
    while at < length:
        size, kind = struct.unpack_from("<II", data, at)
        chunk = data[at + 8:at + 8 + size]
        if kind == JSON_CHUNK:
            document = json.loads(chunk)
        elif kind == BIN_CHUNK:
            binary = chunk
        at += 8 + size
    return document, binary


def accessor(document: dict, buffers: list[bytes], index: int) -> np.ndarray:
    """An accessor's elements, one row each (tightly packed views, as the converter writes them)."""
    spec = document["accessors"][index]
    view = document["bufferViews"][spec["bufferView"]]
    dtype = np.dtype(COMPONENTS[spec["componentType"]])
    width = WIDTHS[spec["type"]]
    start = view.get("byteOffset", 0) + spec.get("byteOffset", 0)
    values = np.frombuffer(buffers[view["buffer"]], dtype=dtype, count=spec["count"] * width, offset=start)
    return values.reshape(spec["count"], width)


def quaternion_matrix(q) -> np.ndarray:
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def node_matrix(node: dict) -> np.ndarray:
    """A node's local matrix: its matrix, or T * R * S."""
    if "matrix" in node:
        return np.array(node["matrix"], float).reshape(4, 4).T
    m = np.eye(4)
    m[:3, :3] = quaternion_matrix(node.get("rotation", [0, 0, 0, 1])) * np.array(node.get("scale", [1, 1, 1]))
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m


def node_worlds(document: dict) -> dict[str, np.ndarray]:
    """Each named node's world matrix in the default scene, as the file is loaded (no animation)."""
    worlds: dict[str, np.ndarray] = {}
    scene = document["scenes"][document.get("scene", 0)]
    stack = [(n, np.eye(4)) for n in scene["nodes"]]
    while stack:
        index, parent = stack.pop()
        node = document["nodes"][index]
        world = parent @ node_matrix(node)
        worlds[node.get("name", str(index))] = world
        stack.extend((child, world) for child in node.get("children", []))
    return worlds


def rotation_matrix(axis_angle) -> np.ndarray:
    x, y, z, angle = (float(v) for v in axis_angle)
    axis = np.array([x, y, z])
    if np.linalg.norm(axis) == 0 or angle == 0:
        return np.eye(3)
    k = axis / np.linalg.norm(axis)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def _numbers(element, name: str, default: str) -> np.ndarray:
    return np.array(element.get(name, default).replace(",", " ").split(), float)


def x3d_joint_centres(document: str | Path | etree._ElementTree) -> dict[str, np.ndarray]:
    """Where each HAnimJoint's centre lies in the humanoid's frame, by X3D's Transform rule
    P' = T * C * R * C^-1 * P, parents' transforms applied after their children's."""
    tree = etree.parse(str(document)) if isinstance(document, (str, Path)) else document
    centres: dict[str, np.ndarray] = {}

    def visit(element, parent: np.ndarray) -> None:
        world = parent
        if element.tag == "HAnimJoint" and element.get("USE") is None:
            centre = _numbers(element, "center", "0 0 0")
            local = np.eye(4)
            local[:3, :3] = rotation_matrix(_numbers(element, "rotation", "0 0 1 0"))
            local[:3, 3] = _numbers(element, "translation", "0 0 0") + centre - local[:3, :3] @ centre
            world = parent @ local
            centres[element.get("name")] = (world @ np.r_[centre, 1.0])[:3]
        for child in element:
            if isinstance(child.tag, str):
                visit(child, world)

    visit(tree.getroot(), np.eye(4))
    return centres


def x3d_joint_parents(document: etree._ElementTree) -> dict[str, str | None]:
    """Each HAnimJoint's parent joint in the document's nesting (None for the skeleton's root)."""
    parents = {}
    for joint in document.iter("HAnimJoint"):
        if joint.get("USE") is None:
            up = next((a for a in joint.iterancestors("HAnimJoint")), None)
            parents[joint.get("name")] = up.get("name") if up is not None else None
    return parents
