"""glTF 2.0 (Khronos): the humanoid as a skinned figure with its motion, for Blender, three.js and
game engines; and a segmented figure read back from glTF (read).

The writers take the pipeline's result, not the X3D tree: one node per H-Anim joint (named with
its H-Anim name, nested as the joints are), one skin with the rest pose's inverse bind matrices,
one mesh (POSITION, NORMAL, TEXCOORD_0 when the OBJ has texture coordinates, JOINTS_0,
WEIGHTS_0), a metallic-roughness material per OBJ material, and the motion as an animation with
LINEAR samplers.  ``encode_glb`` gives one binary file; ``encode_gltf`` JSON with the buffer as
a data URI, or (buffer="external") beside it as NAME.bin.  pygltflib assembles the container.
"""

from __future__ import annotations

import base64
from pathlib import Path
from urllib.parse import quote

import numpy as np

from .. import __version__
from ..errors import ConversionError
from ..geometry import component_labels
from ..model import Mesh
from ..options import GLTF_BUFFERS
from ..scene import SHININESS, SKIN_COLOUR
from ._gltf_model import Nodes, SkinnedMesh, Track, joint_nodes, motion_tracks, skinned_mesh
from ._input import refuse_oversized

EXTERNAL = GLTF_BUFFERS[1]  # the buffer beside a .gltf, as NAME.bin, rather than inside it
DATA_URI = "data:application/octet-stream;base64,"
ALIGNMENT = 4  # bytes: every buffer view starts on a multiple of this, as glTF's accessors need
METALLIC = 0.0  # skin is a dielectric
ROUGHNESS = 1.0 - float(SHININESS)  # the X3D material's shininess, as glTF's roughness
SRGB_KNEE, SRGB_SLOPE, SRGB_OFFSET, SRGB_GAMMA = 0.04045, 12.92, 0.055, 2.4  # IEC 61966-2-1

FLOAT32_STEPS = 16  # read vertices this many float32 steps of the figure's size apart are one point

# glTF's numbers for component types, buffer targets and accessor types
FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
COMPONENT_TYPES = {np.dtype(np.float32): FLOAT, np.dtype(np.uint8): UNSIGNED_BYTE,
                   np.dtype(np.uint16): UNSIGNED_SHORT, np.dtype(np.uint32): UNSIGNED_INT}
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
ACCESSOR_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


def encode_glb(result, **settings) -> dict[str, bytes]:
    """The result as one binary glTF file: {name: bytes} (settings: name, the output's file name)."""
    name = settings.get("name") or "figure.glb"
    document, blob = _document(result)
    document.buffers[0].uri = None
    document.set_binary_blob(blob)
    return {name: b"".join(document.save_to_bytes())}


def encode_gltf(result, **settings) -> dict[str, bytes]:
    """The result as glTF JSON: {name: bytes}, and with gltf_buffer="external" also {NAME.bin: bytes}
    beside it (settings: name, the output's file name, and gltf_buffer)."""
    name = settings.get("name") or "figure.gltf"
    document, blob = _document(result)
    files = {}
    if settings.get("gltf_buffer") == EXTERNAL:
        bin_name = buffer_name(name)
        document.buffers[0].uri = quote(bin_name)
        files[bin_name] = blob
    else:
        document.buffers[0].uri = DATA_URI + base64.b64encode(blob).decode("ascii")
    return {name: document.gltf_to_json(indent=1).encode("utf-8") + b"\n", **files}


def buffer_name(name: str) -> str:
    """The file beside NAME.gltf that holds its buffer with gltf_buffer="external": NAME.bin."""
    return Path(name).stem + ".bin"


def companion_files(name: str, **settings) -> list[str]:
    """The files an output named ``name`` writes beside itself."""
    return [buffer_name(name)] if name.lower().endswith(".gltf") and settings.get("gltf_buffer") == EXTERNAL else []


class _Blob:
    """The binary buffer as it is filled: a buffer view per array, each starting aligned."""

    def __init__(self, document):
        self.document = document
        self.chunks: list[bytes] = []
        self.length = 0

    def accessor(self, array: np.ndarray, target: int | None = None, bounds: bool = False) -> int:
        """An accessor over the array (rows of 1-4 components or 4x4 matrices), in a view of its own."""
        from pygltflib import Accessor, BufferView

        array = np.ascontiguousarray(array)
        rows = array.reshape(len(array), -1)
        data = array.tobytes()
        self.document.bufferViews.append(BufferView(buffer=0, byteOffset=self.length, byteLength=len(data),
                                                    target=target))
        self.chunks.append(data + b"\0" * (-len(data) % ALIGNMENT))
        self.length += len(self.chunks[-1])
        accessor = Accessor(bufferView=len(self.document.bufferViews) - 1, componentType=COMPONENT_TYPES[array.dtype],
                            count=len(rows), type=ACCESSOR_TYPES[rows.shape[1]])
        if bounds:
            accessor.min, accessor.max = rows.min(axis=0).tolist(), rows.max(axis=0).tolist()
        self.document.accessors.append(accessor)
        return len(self.document.accessors) - 1

    def bytes(self) -> bytes:
        return b"".join(self.chunks)


def _document(result):
    """The glTF document of the result (pygltflib's GLTF2) and its binary buffer."""
    from pygltflib import GLTF2, Asset, Buffer, Scene

    humanoid, motion = result.humanoid, result.motion
    document = GLTF2(asset=Asset(generator=f"poser2hanim {__version__}", version="2.0"))
    blob = _Blob(document)
    nodes = joint_nodes(humanoid)
    _add_skeleton(document, nodes)
    mesh_node = _add_mesh(document, blob, skinned_mesh(humanoid, result.figure), humanoid.name)
    _add_skin(document, blob, nodes, humanoid.name)
    if motion is not None:
        _add_animation(document, blob, motion_tracks(motion, nodes), motion)
    document.scenes = [Scene(name=humanoid.name, nodes=[0, mesh_node], extras=_extras(humanoid))]
    document.scene = 0
    data = blob.bytes()
    document.buffers = [Buffer(byteLength=len(data))]
    return document, data


def _extras(humanoid) -> dict:
    """What H-Anim says of the humanoid, which glTF has no field for."""
    return {"hanim": {"name": humanoid.name, "version": humanoid.version, "loa": humanoid.loa, "info": humanoid.info}}


def _add_skeleton(document, nodes: Nodes) -> None:
    """The joints as nodes 0..n-1 (the root first), then the sites as their children."""
    from pygltflib import Node

    children: list[list[int]] = [[] for _ in nodes.names]
    for k, parent in enumerate(nodes.parents.tolist()):
        if parent >= 0:
            children[parent].append(k)
    for k, name in enumerate(nodes.names):
        rotation = nodes.rotations[k].tolist()
        document.nodes.append(Node(name=name, translation=nodes.translations[k].tolist(),
                                   rotation=rotation if rotation != [0.0, 0.0, 0.0, 1.0] else None,
                                   children=children[k] or None))
    for name, joint, translation in nodes.sites:
        document.nodes.append(Node(name=name, translation=np.asarray(translation, float).tolist()))
        node = document.nodes[joint]
        node.children = (node.children or []) + [len(document.nodes) - 1]


def _add_mesh(document, blob: _Blob, mesh: SkinnedMesh, name: str) -> int:
    """The skinned mesh, a primitive per material, and the node that shows it; that node's index."""
    from pygltflib import Attributes, Material, Mesh, Node, PbrMetallicRoughness, Primitive

    attributes = Attributes(
        POSITION=blob.accessor(mesh.positions, ARRAY_BUFFER, bounds=True),
        NORMAL=blob.accessor(mesh.normals, ARRAY_BUFFER),
        TEXCOORD_0=blob.accessor(mesh.texcoords, ARRAY_BUFFER) if mesh.texcoords is not None else None,
        JOINTS_0=blob.accessor(mesh.joints, ARRAY_BUFFER),
        WEIGHTS_0=blob.accessor(mesh.weights, ARRAY_BUFFER),
    )
    colour = [*_linear(np.array(SKIN_COLOUR.split(), dtype=float)).tolist(), 1.0]
    for material in mesh.materials:
        document.materials.append(Material(name=material, doubleSided=True, pbrMetallicRoughness=PbrMetallicRoughness(
            baseColorFactor=colour, metallicFactor=METALLIC, roughnessFactor=ROUGHNESS)))
    primitives = [Primitive(attributes=attributes, indices=blob.accessor(indices, ELEMENT_ARRAY_BUFFER),
                            material=material) for material, indices in mesh.primitives]
    document.meshes.append(Mesh(name=name, primitives=primitives))
    document.nodes.append(Node(name=name, mesh=0, skin=0))
    return len(document.nodes) - 1


def _linear(srgb: np.ndarray) -> np.ndarray:
    """sRGB colour components (as X3D's colours show) in glTF's linear ones."""
    return np.where(srgb <= SRGB_KNEE, srgb / SRGB_SLOPE, ((srgb + SRGB_OFFSET) / (1 + SRGB_OFFSET)) ** SRGB_GAMMA)


def _add_skin(document, blob: _Blob, nodes: Nodes, name: str) -> None:
    from pygltflib import Skin

    matrices = np.ascontiguousarray(nodes.inverse_bind.transpose(0, 2, 1), dtype=np.float32)  # column-major
    document.skins.append(Skin(name=name, inverseBindMatrices=blob.accessor(matrices), skeleton=0,
                               joints=list(range(len(nodes.names)))))


def _add_animation(document, blob: _Blob, tracks: list[Track], motion) -> None:
    """The motion as one animation, a LINEAR sampler per track; tracks with the same key times
    share one input accessor."""
    from pygltflib import Animation, AnimationChannel, AnimationChannelTarget, AnimationSampler

    inputs: dict[bytes, int] = {}
    samplers, channels = [], []
    for track in tracks:
        key = track.times.tobytes()
        if key not in inputs:
            inputs[key] = blob.accessor(track.times, bounds=True)
        samplers.append(AnimationSampler(input=inputs[key], output=blob.accessor(track.values), interpolation="LINEAR"))
        channels.append(AnimationChannel(sampler=len(samplers) - 1,
                                         target=AnimationChannelTarget(node=track.node, path=track.path)))
    document.animations.append(Animation(name=motion.name, samplers=samplers, channels=channels,
                                         extras={"loop": bool(motion.loop), "cycleInterval": float(motion.cycle_interval)}))


def read(path: str | Path, max_input: int | None = None) -> Mesh:
    """A segmented figure from a .glb or .gltf: a group per node that shows a mesh, named by the node
    and its mesh, its triangles moved into the scene's frame by the node's transforms; as obj.read's
    Mesh (texture coordinates with OBJ's v, up from the bottom). A file over max_input bytes is refused."""
    import trimesh  # only a glTF input pays for its import

    path = Path(path)
    if path.is_dir():
        raise ConversionError("is a directory, not a glTF file", str(path))
    if not path.exists():
        raise ConversionError("no such file", str(path))
    refuse_oversized(path, max_input)
    try:
        scene = trimesh.load(str(path), force="scene", process=False)
    except Exception as e:  # trimesh's loaders raise many kinds: each is the file's fault here
        message = " ".join(str(e).split())[:200]
        raise ConversionError(f"not a glTF file that can be read: {type(e).__name__}: {message}", str(path)) from None
    shown = sorted(scene.graph.nodes_geometry)  # a name's order, not a hash's: the same bytes every run
    pieces = [_node_mesh(scene, node) for node in shown]
    pieces = [p for p in pieces if p is not None]
    if len(pieces) < 2:
        what = f"one mesh ({pieces[0][0][0]})" if pieces else "no mesh"
        raise ConversionError(f"{what}, not a segmented figure: a glTF input needs a node or mesh per body part "
                              "(hip, chest, lShldr, ...)", str(path))
    return _mesh_of(str(path), pieces)


def _node_mesh(scene, node: str):
    """A node's (names, vertices in the scene's frame, triangles, texture coordinates or None), or
    None when it shows no triangles."""
    import trimesh

    transform, geometry_name = scene.graph[node]
    geometry = scene.geometry[geometry_name]
    faces = getattr(geometry, "faces", None)
    if faces is None or not len(faces):
        return None
    names = (node,) if node == geometry_name else (node, geometry_name)
    uv = getattr(getattr(geometry, "visual", None), "uv", None)
    texcoords = None if uv is None or len(uv) != len(geometry.vertices) else np.c_[uv[:, 0], 1.0 - uv[:, 1]]
    return names, trimesh.transform_points(np.asarray(geometry.vertices, float), transform), np.asarray(faces), texcoords


def _coincident(vertices: np.ndarray) -> np.ndarray:
    """The vertices with those a few float32 steps apart moved onto one: glTF keeps positions in
    float32, in each node's own frame, so the two copies of a seam's vertex in two parts with
    different transforms come out that far apart, where the OBJ they came from had one point."""
    from scipy.spatial import cKDTree  # for its pairs within reach; imported with trimesh, for a glTF input only

    reach = FLOAT32_STEPS * np.finfo(np.float32).eps * max(float(np.abs(vertices).max(initial=0)), 1.0)
    pairs = cKDTree(vertices).query_pairs(reach, output_type="ndarray")
    if not len(pairs):
        return vertices
    return vertices[component_labels(pairs, len(vertices))]


def _mesh_of(source: str, pieces: list) -> Mesh:
    """The pieces as one Mesh, a group each."""
    offsets = np.cumsum([0] + [len(vertices) for _, vertices, _, _ in pieces])
    vertices = _coincident(np.concatenate([vertices for _, vertices, _, _ in pieces]))
    triangles = np.concatenate([faces + offset for (_, _, faces, _), offset in zip(pieces, offsets)])
    counts = [len(faces) for _, _, faces, _ in pieces]
    corners = triangles.astype(np.int32).ravel()
    with_uv = all(uv is not None for *_, uv in pieces)
    return Mesh(
        source=source,
        vertices=vertices,
        face_start=np.arange(0, len(corners) + 1, 3, dtype=np.int64),
        corner_vertex=corners,
        face_group=np.repeat(np.arange(len(pieces), dtype=np.int32), counts),
        group_names=[names for names, *_ in pieces],
        group_lines=[None] * len(pieces),  # glTF has no lines to point at
        texcoords=np.concatenate([uv for *_, uv in pieces]) if with_uv else None,
        corner_texcoord=corners.copy() if with_uv else None,
    )
