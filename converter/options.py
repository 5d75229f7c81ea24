"""The conversion options, defined once: each option's choices (the first is its default), and
Options, the settings of one conversion; the command line's choices and the registries that act
on them are checked against these (tests/test_options.py).

Light on purpose: the command line imports it to build its help without loading the pipeline.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

X3D_VERSIONS = ("3.3", "4.0")  # 3.3: H-Anim 1.0 names; 4.0: HAnim 2.0 names
SKINS = ("segments", "skinned")  # a rigid mesh per segment, or one skin weighted to the joints
REST_POSES = ("as-is", "hanim", "tpose")  # as modelled, H-Anim's default position, arms out level
ANIMATIONS = ("salute", "none")  # the built-in motions; any other value names a keyframe file
FORMATS = ("x3d", "x3dv", "wrl", "x3dj", "json", "html", "glb", "gltf")  # output encodings, by file extension
UNITS = ("auto", "m", "dm", "cm", "mm", "in", "pnu")  # auto: the unit that makes a person's height
UP_AXES = ("y", "z")  # the OBJ's up axis, when given: by default it is the axis the figure stands along
# glTF 2.0 output
GLTF_FORMATS = ("glb", "gltf")  # of FORMATS, the glTF encodings: the humanoid for Blender, three.js, game engines
GLTF_BUFFERS = ("embedded", "external")  # a .gltf's binary data: a data URI inside it, or NAME.bin beside it
SCHEMA_URL = "https://www.web3d.org/specifications/"  # where `schema fetch` finds the official X3D schemas
# Motion capture (--animation CLIP.bvh)
MOTION_FILE_SUFFIX = ".bvh"  # an --animation file of this name is a motion-capture clip
MOTION_NODES = ("interpolators", "hanim-motion")  # X3D 4.0 may carry the motion as one HAnimMotion node instead
KEY_TOLERANCE = 0.5  # degrees: --key-tolerance's default
# Input limit (--max-input): a figure of millions of vertices is a few hundred MB of text, and parsing
# takes several times the text's size in memory, so more text than this (inflated) is refused unread
MAX_INPUT = 2 << 30  # bytes


@dataclass
class Options:
    """The settings of one conversion, each defaulting to its choices' first (up: to the figure's own)."""

    x3d_version: str = X3D_VERSIONS[0]
    units: str = UNITS[0]
    up: str | None = None  # one of UP_AXES; None: the axis the figure stands along from its feet to its head
    part_map: str | Path | None = None  # a TOML or JSON file that extends the Poser part table
    schema: str | Path | None = None  # an X3D XSD file or folder (default: the schema cache)
    name: str | None = None  # the humanoid's name (default: from the file name)
    animation: str | Path | None = ANIMATIONS[0]  # or a keyframe file; None as "none"
    skin: str = SKINS[0]
    smooth_weights: bool = False  # with skinned, blend the weights across the seams
    xite_url: str | None = None  # the X_ITE script an .html page loads (default: its public CDN)
    rest_pose: str = REST_POSES[0]
    gltf_buffer: str = GLTF_BUFFERS[0]  # where a .gltf keeps its binary data
    motion_map: str | Path | None = None  # a TOML or JSON file that names a clip's joints as H-Anim joints
    key_tolerance: float = KEY_TOLERANCE  # degrees (and 0.5 % of the height for the root's path)
    motion_node: str = MOTION_NODES[0]
    max_input: int = MAX_INPUT  # bytes of OBJ text (a .obj.gz's inflated) beyond which the input is refused


def is_motion_clip(animation) -> bool:
    """Whether an --animation value names a motion-capture clip (a .bvh file)."""
    return animation is not None and str(animation).lower().endswith(MOTION_FILE_SUFFIX)
