"""The choices of the conversion options, defined once: the command line offers these, and the
stages and registries that act on them are checked against them (tests/test_options.py).

Light on purpose: the command line imports it to build its help without loading the pipeline.
"""

from __future__ import annotations

X3D_VERSIONS = ("3.3", "4.0")  # 3.3: H-Anim 1.0 names; 4.0: HAnim 2.0 names
SKINS = ("segments", "skinned")  # a rigid mesh per segment, or one skin weighted to the joints
REST_POSES = ("as-is", "hanim", "tpose")  # as modelled, H-Anim's default position, arms out level
ANIMATIONS = ("salute", "none")  # the built-in motions; any other value names a keyframe file
FORMATS = ("x3d", "x3dv", "wrl", "x3dj", "json", "html")  # output encodings, by file extension
