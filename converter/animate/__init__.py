"""Motion as keyframed joint rotations: the salute fitted to each figure, or keys from a JSON file.

plan aims the salute, path keys it, collision keeps it clear; playback, keyframes; a BVH clip is
retargeted by mocap (skeletons, retarget, feet, frames, keys) (bench/MOTION.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..model import Humanoid, Motion
from ..options import is_motion_clip
from .collision import Obstacles
from .keyframes import load_json_object, motion_from_data, motion_from_file, named_joint, rotation_from_spec
from .names import SALUTE_JOINTS, can_salute, in_hanim_1_names, in_hanim_1_names_of, in_names_of
from .path import HOLD_UNTIL, READY_AT, SALUTE_AT, TOUCH, salute
from .plan import SalutePlan, brow_point, plan_salute, salute_pose
from .playback import angles_at, great_arc, rotations_at

if TYPE_CHECKING:
    from .mocap import MocapSettings

__all__ = ["HOLD_UNTIL", "MocapSettings", "Obstacles", "READY_AT", "SALUTE_AT", "SALUTE_JOINTS", "SalutePlan", "TOUCH",
           "angles_at", "animate", "brow_point", "can_salute", "great_arc", "in_hanim_1_names", "in_hanim_1_names_of",
           "in_names_of", "load_json_object", "motion_from_bvh", "motion_from_data", "motion_from_file", "named_joint",
           "plan_salute", "rotation_from_spec", "rotations_at", "salute", "salute_pose"]


_FROM_MOCAP = ("MocapSettings", "motion_from_bvh")  # loaded on first use: a salute needs none of mocap's modules


def __getattr__(name: str):
    """MocapSettings and motion_from_bvh from .mocap, imported when first asked for."""
    if name in _FROM_MOCAP:
        from . import mocap

        return getattr(mocap, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def animate(humanoid: Humanoid, animation: str | Path | None = "salute",
            mocap: MocapSettings | None = None) -> Motion | None:
    """The motion named by ``animation``: 'salute', 'none' (None), a BVH clip (a .bvh file, as
    mocap says), or a JSON keyframe file."""
    if animation in (None, "none"):
        return None
    if animation == "salute":
        return salute(humanoid)
    if is_motion_clip(animation):
        from .mocap import MocapSettings, motion_from_bvh

        return motion_from_bvh(humanoid, Path(animation), mocap or MocapSettings())
    return motion_from_file(humanoid, Path(animation))
