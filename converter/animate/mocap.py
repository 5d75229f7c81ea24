"""A BVH clip as the figure's motion: read (formats.bvh), named (skeletons), retargeted bone by bone
(retarget), stood on the ground with its feet planted (feet), and keyed sparsely (keys)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import formats
from ..kinematics import Body, axis_angle
from ..model import Clip, Humanoid, Interpolator, Motion, Translation
from ..options import KEY_TOLERANCE
from . import feet as ground
from .frames import FOOT_SAMPLE, joint_positions, local_rotations, surface
from ..interpolation import quaternions
from .keys import position_keys, rotation_keys
from .names import in_hanim_1_names, in_names_of
from .retarget import (ClipMotion, bones, clip_motion, driven_joints, leg_length, world_rotations, _farthest_clip_point,
                       _subtree)
from .skeletons import ClipNames, name_clip

MOTION_NAME = "mocap"  # the DEF names' stem: mocapClock, l_hip_mocap
# a root position key that its neighbours reproduce within this fraction of the height per degree of
# --key-tolerance is dropped: 0.5 % of the height at the default 0.5 degrees
POSITION_TOLERANCE = 0.01
SIDES = ("l_", "r_")


@dataclass(frozen=True)
class MocapSettings:
    """How a clip becomes the figure's motion: the motion map file, and the key tolerance (degrees)."""

    motion_map: str | Path | None = None
    key_tolerance: float = KEY_TOLERANCE


def motion_from_bvh(humanoid: Humanoid, path: str | Path, settings: MocapSettings = MocapSettings()) -> Motion:
    """The clip in the BVH file retargeted onto the humanoid, on its edition's joint names."""
    clip = formats.motion_reader_for(path)(path)
    names = name_clip(clip, settings.motion_map)
    figure = in_hanim_1_names(humanoid)
    body = Body.from_humanoid(figure)
    pose = clip_motion(clip, names)
    driven, lacking = driven_joints(body, names)
    figure_leg = leg_length(body.centre, body.index) or float(body.centre[0, 1])
    clip_leg = leg_length(pose.rest, names.index())
    scale = figure_leg / clip_leg
    world = world_rotations(body, figure, pose, driven, bones(body, figure, pose, driven, figure_leg))
    translation = root_translation(pose, names, scale, body)
    legs = _feet(body, figure, pose, names)
    plantings = ground.plant(body, world, translation, legs, pose.positions, clip.frame_time, clip_leg)
    ground.keep_above_ground(body, world, translation, surface(figure, body))
    height = float(figure.bounds[1, 1] - figure.bounds[0, 1])
    motion = _keyed(body, driven, local_rotations(body, world), translation, clip, settings, height)
    motion.info[:0] = [f"motion: {Path(path).name}, {clip.frames.shape[0]} frames at {1 / clip.frame_time:.4g} fps "
                       f"({clip.duration:.3g} s), {len(clip.names)} joints, {names.title} "
                       f"({names.matched} of {len(clip.names)} joints by name and parent)",
                       f"retargeted: legs {figure_leg:.3f} m against {clip_leg:.4g} clip units (scale {scale:.4g}); "
                       f"feet planted {', '.join(f'{side}{n}' for side, n in zip(('left ', 'right '), plantings))} times"]
    if lacking:
        motion.warnings.append(f"the figure lacks {', '.join(lacking)}, which the clip moves: their motion is skipped")
    return in_names_of(humanoid, motion)


def root_translation(pose: ClipMotion, names: ClipNames, scale: float, body: Body) -> np.ndarray:
    """The root's translation per frame (F, 3), metres: its path from the first frame scaled by the
    legs' ratio, and its height above the clip's ground against the clip's at rest, scaled alike."""
    index = names.index()
    feet = [p for side in SIDES for p in [index[side + "ankle"], *pose.below(index[side + "ankle"])]]
    ground_level = np.percentile(pose.positions[:, feet, 1].min(axis=1), ground.FEET.lowest)
    standing = pose.rest[0, 1] - pose.rest[feet, 1].min()
    root = pose.positions[:, 0]
    translation = scale * (root - root[0])
    translation[:, 1] = scale * (root[:, 1] - ground_level - standing)
    return translation


def _feet(body: Body, figure: Humanoid, pose: ClipMotion, names: ClipNames) -> list[ground.Foot]:
    """The figure's legs that have a hip, a knee and an ankle, with the clip's heel and toe points."""
    index = names.index()
    out = []
    for side in SIDES:
        joints = [side + n for n in ("hip", "knee", "ankle")]
        if not all(n in body.index for n in joints):
            continue
        hip, knee, ankle = (body.index[n] for n in joints)
        toe = body.index.get(side + "midtarsal")
        clip_toe = index.get(side + "midtarsal", _farthest_clip_point(pose, index[side + "ankle"]))
        out.append(ground.Foot(hip, knee, ankle, toe, index[side + "ankle"], clip_toe,
                               surface(figure, body, _subtree(body.parent, ankle), FOOT_SAMPLE)))
    return out


def _keyed(body: Body, driven: dict[int, int], local: np.ndarray, translation: np.ndarray, clip: Clip,
           settings: MocapSettings, height: float) -> Motion:
    """The Motion: each driven joint's rotations and the root's positions, on as few keys as keep
    every frame within the tolerances."""
    fractions = np.linspace(0.0, 1.0, len(local)) if len(local) > 1 else np.zeros(1)
    interpolators, total = [], 0
    for j in driven:
        kept = rotation_keys(quaternions(local[:, j]), np.radians(settings.key_tolerance))
        interpolators.append(Interpolator(body.names[j], fractions[kept], axis_angle(local[kept, j])))
        total += len(kept)
    kept = position_keys(translation, POSITION_TOLERANCE * settings.key_tolerance * height)
    translations = [Translation(body.names[0], fractions[kept], translation[kept])]
    info = [f"keys: {total} rotation keys on {len(interpolators)} joints (of {len(local) * len(interpolators)} frames) "
            f"within {settings.key_tolerance:g} degrees, {len(kept)} root positions (of {len(local)}) within "
            f"{POSITION_TOLERANCE * settings.key_tolerance * height * 100:.2g} cm"]
    return Motion(MOTION_NAME, max(clip.duration, clip.frame_time), True, interpolators, translations,
                  frame_time=clip.frame_time, info=info)
