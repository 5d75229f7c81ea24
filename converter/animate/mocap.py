"""A BVH clip as the figure's motion: read (formats.bvh), named (skeletons), retargeted bone by bone
(retarget), stood on the ground with its feet planted (feet), and keyed sparsely (keys)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import formats
from ..kinematics import Body, axis_angle, subtree
from ..model import Clip, Humanoid, Interpolator, Motion, Translation
from ..options import KEY_TOLERANCE
from . import feet as ground
from .frames import FOOT_SAMPLE, local_rotations, surface
from ..interpolation import quaternions
from .keys import position_keys, rotation_keys
from .names import in_hanim_1_names, in_names_of
from .retarget import (ClipMotion, bones, clip_motion, driven_joints, farthest_below, figure_tip, initial_rotations,
                       leg_length, misplaced_ends, share_along, world_rotations)
from .skeletons import ROOT, ClipNames, name_clip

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
    elsewhere = misplaced_ends(body, figure, pose, driven)
    driven = {j: c for j, c in driven.items() if j not in elsewhere}
    figure_leg = leg_length(body.centre, body.index) or float(body.centre[0, 1])
    clip_leg = leg_length(pose.rest, names.index)
    scale = figure_leg / clip_leg
    world = world_rotations(body, figure, pose, driven, bones(body, figure, pose, driven, figure_leg))
    translation = root_translation(pose, names, scale, body)
    legs = _feet(body, figure, pose, names, driven)
    plantings = ground.plant(body, world, translation, legs, pose.positions, clip.frame_time, clip_leg)
    ground.keep_above_ground(body, world, translation, surface(figure, body))
    height = float(figure.bounds[1, 1] - figure.bounds[0, 1])
    motion = _keyed(body, driven, local_rotations(body, world), translation, clip, settings, height)
    motion.info[:0] = [f"motion: {Path(path).name}, {clip.frames.shape[0]} frames at {1 / clip.frame_time:.4g} fps "
                       f"({clip.duration:.3g} s), {len(clip.names)} joints, {names.title} "
                       f"({names.matched} of {len(clip.names)} joints by name and parent)",
                       f"retargeted: legs {figure_leg:.3f} m against {clip_leg:.4g} clip units (scale {scale:.4g}); "
                       f"feet planted {', '.join(f'{side}{n}' for side, n in zip(('left ', 'right '), plantings))} times"]
    motion.info += [f"folded: {body.names[j]} lies {a:.0%} of the way from the joint above it to its tip, the clip's "
                    f"{clip.names[c]} {b:.0%}: it turns with its parent" for j, (a, b) in elsewhere.items()
                    for c in [names.index[body.names[j]]]]
    if lacking:
        motion.warnings.append(f"the figure lacks {', '.join(lacking)}, which the clip moves: skipped, their turns "
                               "folded into the bones around them")
    return in_names_of(humanoid, motion)


def root_translation(pose: ClipMotion, names: ClipNames, scale: float, body: Body) -> np.ndarray:
    """The root's translation per frame (F, 3), metres: its path from the first frame scaled by the
    legs' ratio, and its height above the clip's ground against the clip's at rest, scaled alike."""
    index = names.index
    feet = [p for side in SIDES for p in [index[side + "ankle"], *pose.below(index[side + "ankle"])]]
    ground_level = np.percentile(pose.positions[:, feet, 1].min(axis=1), ground.FEET.lowest)
    standing = pose.rest[index[ROOT], 1] - pose.rest[feet, 1].min()
    root = pose.positions[:, index[ROOT]]
    translation = scale * (root - root[0])
    translation[:, 1] = scale * (root[:, 1] - ground_level - standing)
    return translation


def _feet(body: Body, figure: Humanoid, pose: ClipMotion, names: ClipNames, driven: dict[int, int]) -> list[ground.Foot]:
    """The figure's legs that have a hip, a knee and an ankle, with the clip's heel and toe points."""
    index = names.index
    base = initial_rotations(figure)
    out = []
    for side in SIDES:
        joints = [side + n for n in ("hip", "knee", "ankle")]
        if not all(n in body.index for n in joints):
            continue
        hip, knee, ankle = (body.index[n] for n in joints)
        clip_ankle, clip_toe = index[side + "ankle"], index.get(side + "midtarsal")
        clip_tip = farthest_below(pose, clip_ankle)
        toe = body.index.get(side + "midtarsal")
        if toe is not None and toe in driven:
            toe_joint, toe_point = toe, body.centre[toe]
        else:  # the point of the figure's foot as far along it as the clip's toe is along the clip's foot
            share = share_along(pose.rest[clip_ankle], pose.rest[clip_toe], pose.rest[clip_tip]) if (
                clip_toe is not None and clip_tip is not None) else 1.0
            tip = figure_tip(body, figure, ankle)
            toe_joint, toe_point = ankle, body.centre[ankle] + share * (tip - body.centre[ankle])
        below = subtree(body.parent, ankle)
        carried = [(j, int(body.parent[j]), base[j]) for j in below if j != ankle and j not in driven]
        out.append(ground.Foot(hip, knee, ankle, toe_joint, toe_point, clip_ankle,
                               clip_toe if clip_toe is not None else clip_tip,
                               surface(figure, body, set(below), FOOT_SAMPLE), carried,
                               [clip_ankle, *pose.below(clip_ankle)]))
    return out


def _keyed(body: Body, driven: dict[int, int], local: np.ndarray, translation: np.ndarray, clip: Clip,
           settings: MocapSettings, height: float) -> Motion:
    """The Motion: each driven joint's rotations and the root's positions, on as few keys as keep
    every frame within the tolerances."""
    fractions = np.linspace(0.0, 1.0, len(local)) if len(local) > 1 else np.zeros(1)
    joints = list(driven)
    tracks = np.stack([quaternions(local[:, j]) for j in joints])
    every = rotation_keys(tracks, np.radians(settings.key_tolerance))
    interpolators = [Interpolator(body.names[j], fractions[kept], axis_angle(local[kept, j]))
                     for j, kept in zip(joints, every)]
    total = sum(len(kept) for kept in every)
    kept = position_keys(translation[None], POSITION_TOLERANCE * settings.key_tolerance * height)[0]
    translations = [Translation(body.names[0], fractions[kept], translation[kept])]
    info = [f"keys: {total} rotation keys on {len(interpolators)} joints (of {len(local) * len(interpolators)} frames) "
            f"within {settings.key_tolerance:g} degrees, {len(kept)} root positions (of {len(local)}) within "
            f"{POSITION_TOLERANCE * settings.key_tolerance * height * 100:.2g} cm"]
    return Motion(MOTION_NAME, max(clip.duration, clip.frame_time), True, interpolators, translations,
                  frame_time=clip.frame_time, info=info)
