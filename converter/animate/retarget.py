"""Motion capture onto the figure's own skeleton: the clip's forward kinematics in the figure's axes,
and each of the figure's bones turned, frame by frame, to point where the clip's bone points,
keeping the clip's twist about it (bench/MOTION.md, "Motion capture").

A bone runs from a driven joint to its nearest driven descendant (or, at a chain's end, to the
farthest point below it), on the figure as on the clip; clip joints that drive nothing lie inside
such a bone, so their motion bends it and reaches the figure as the bone's direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..geometry import unit
from ..kinematics import Body, least_turn, rot_x, rot_y, rot_z, rotations_of
from ..model import Clip, Humanoid
from .skeletons import ROOT, ClipNames

AXIS_ROTATIONS = {"X": rot_x, "Y": rot_y, "Z": rot_z}
POSITION_AXES = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
SIDES = ("l_", "r_")
SHORT_BONE = 0.02  # a bone shorter than this fraction of the leg gives no direction: its joint only turns
LEFT_HIPS = ("l_hip", "r_hip")  # the clip's left: from its right hip to its left
LEG_JOINTS = ("hip", "knee", "ankle")  # a leg, from the top


@dataclass
class ClipMotion:
    """The clip's forward kinematics in the figure's axes, in the clip's units: every point (joints,
    then End Sites) per frame and at rest, each joint's rotation from rest per frame, and each
    point's joint (a joint's own index; an End Site's joint)."""

    positions: np.ndarray  # (F, P, 3)
    rest: np.ndarray  # (P, 3)
    rotations: np.ndarray  # (F, J, 3, 3)
    point_joint: np.ndarray  # (P,)
    point_parent: np.ndarray  # (P,) each point's parent joint, -1 for the root

    @property
    def joints(self) -> int:
        return self.rotations.shape[1]

    def below(self, joint: int) -> list[int]:
        """The points below a joint: the joints of its subtree and their End Sites, not itself."""
        inside = _subtree(self.point_parent[: self.joints], joint)
        return [p for p in range(len(self.rest)) if p != joint and int(self.point_joint[p]) in inside]


@dataclass
class Bone:
    """One driven figure joint's bone: the clip joint that drives it, the clip point its bone ends
    at, the clip joint whose turn gives its twist, the bone in the figure's rest (the joint's
    frame) and the turn from it to the clip's rest bone."""

    joint: int
    clip_joint: int
    clip_end: int | None
    twist_joint: int
    figure_bone: np.ndarray
    rest_turn: np.ndarray


def clip_motion(clip: Clip, names: ClipNames) -> ClipMotion:
    """The clip's forward kinematics, turned into the figure's axes (up +Y, left +X, facing +Z at rest)."""
    joints = len(clip.names)
    local = _local_rotations(clip)
    offsets = np.broadcast_to(clip.offsets, (len(clip.frames), joints, 3)).copy()
    for j, channels in enumerate(clip.channels):
        for k, channel in enumerate(channels):
            if channel in POSITION_AXES:
                offsets[:, j, POSITION_AXES[channel]] = clip.frames[:, clip.channel_start[j] + k]
    world = np.empty_like(local)
    positions = np.empty((len(clip.frames), joints + len(clip.site_parents), 3))
    rest = np.empty((joints + len(clip.site_parents), 3))
    for j, parent in enumerate(clip.parents):
        if parent < 0:
            world[:, j], positions[:, j], rest[j] = local[:, j], offsets[:, j], clip.offsets[j]
            continue
        world[:, j] = world[:, parent] @ local[:, j]
        positions[:, j] = positions[:, parent] + np.einsum("fab,fb->fa", world[:, parent], offsets[:, j])
        rest[j] = rest[parent] + clip.offsets[j]
    for s, parent in enumerate(clip.site_parents):
        positions[:, joints + s] = positions[:, parent] + np.einsum("fab,b->fa", world[:, parent], clip.site_offsets[s])
        rest[joints + s] = rest[parent] + clip.site_offsets[s]
    axes = clip_axes(rest, names)
    point_joint = np.r_[np.arange(joints), clip.site_parents]
    point_parent = np.r_[clip.parents, clip.site_parents]
    return ClipMotion(positions @ axes.T, rest @ axes.T, axes @ world @ axes.T, point_joint, point_parent)


def _local_rotations(clip: Clip) -> np.ndarray:
    """Each joint's rotation per frame (F, J, 3, 3), its rotation channels applied in the order listed."""
    frames = len(clip.frames)
    local = np.tile(np.eye(3), (frames, len(clip.names), 1, 1))
    for j, channels in enumerate(clip.channels):
        for k, channel in enumerate(channels):
            if channel.endswith("rotation"):
                angles = np.radians(clip.frames[:, clip.channel_start[j] + k])
                local[:, j] = local[:, j] @ AXIS_ROTATIONS[channel[0]](angles)
    return local


def clip_axes(rest: np.ndarray, names: ClipNames) -> np.ndarray:
    """The rotation that turns the clip's axes into the figure's: its up (root to head, taken as the
    nearest axis) to +Y, and its left (right hip to left hip, square to up) to +X."""
    index = names.index()
    top = index.get("skullbase", max((i for n, i in index.items() if n.startswith(("vl", "vt", "vc"))), default=0))
    rise = rest[top] - rest[0]
    if np.linalg.norm(rise) < tol.zero:
        rise = rest[0] - rest[index["l_knee"]]
    up = np.zeros(3)
    up[np.argmax(np.abs(rise))] = np.sign(rise[np.argmax(np.abs(rise))])
    left = rest[index[LEFT_HIPS[0]]] - rest[index[LEFT_HIPS[1]]]
    left = left - (left @ up) * up
    if np.linalg.norm(left) < tol.direction:
        raise ValueError("the clip's hips lie one above the other")
    left = unit(left)
    return np.stack([left, up, np.cross(left, up)])


def initial_rotations(humanoid: Humanoid) -> np.ndarray:
    """Each joint's initial rotation in the file (the modelled posture; the identity where none)."""
    return np.array([j.rotation if j.rotation is not None else np.eye(3) for j in humanoid.joints])


def bones(body: Body, humanoid: Humanoid, clip: ClipMotion, driven: dict[int, int], leg: float) -> list[Bone]:
    """The bone of every driven figure joint but the root (driven: figure joint -> clip joint)."""
    base = initial_rotations(humanoid)
    for j in driven:
        base[j] = np.eye(3)
    motion = body.transforms_from_rotations(base)
    points = _figure_points(body, humanoid)
    out = []
    for j, a in driven.items():
        if body.parent[j] < 0:
            continue
        here = motion[j][:3, :3] @ body.centre[j] + motion[j][:3, 3]
        end = _figure_end(body, j, driven)
        if end is not None:
            figure_end, clip_end = motion[end][:3, :3] @ body.centre[end] + motion[end][:3, 3], driven[end]
        else:
            figure_end = _farthest(points, motion, _subtree(body.parent, j), here)
            clip_end = _farthest_clip_point(clip, a)
        figure_bone = motion[j][:3, :3].T @ (figure_end - here)
        clip_bone = clip.rest[clip_end] - clip.rest[a] if clip_end is not None else np.zeros(3)
        if min(np.linalg.norm(figure_bone), np.linalg.norm(clip_bone)) < SHORT_BONE * leg:
            out.append(Bone(j, a, None, a, figure_bone, np.eye(3)))
            continue
        turn = least_turn(unit(figure_bone), unit(clip_bone))
        out.append(Bone(j, a, clip_end, int(clip.point_parent[clip_end]), figure_bone, turn))
    return out


def _figure_points(body: Body, humanoid: Humanoid) -> list[tuple[int, np.ndarray]]:
    """(joint, rest point): every joint centre and every site, with the joint whose segment holds it."""
    points = [(i, body.centre[i]) for i in range(body.size)]
    for i, joint in enumerate(humanoid.joints):
        if joint.segment is not None:
            points += [(i, np.asarray(site.position, float)) for site in joint.segment.sites]
    return points


def _subtree(parent: np.ndarray, joint: int) -> set[int]:
    found = {joint}
    for i in range(joint + 1, len(parent)):
        if parent[i] in found:
            found.add(i)
    return found


def _figure_end(body: Body, joint: int, driven: dict[int, int]) -> int | None:
    """The driven joint a bone ends at: of the nearest driven descendants, those on the joint's own
    side (a spine joint's: the spine), then the one whose subtree reaches farthest."""
    below = [i for i in _subtree(body.parent, joint) if i != joint and i in driven]
    nearest = [i for i in below if not any(k in below for k in body.chain(body.names[joint], body.names[i])[1:-1])]
    if not nearest:
        return None
    side = body.names[joint][:2] if body.names[joint].startswith(SIDES) else ""
    same = [i for i in nearest if (body.names[i][:2] if body.names[i].startswith(SIDES) else "") == side] or nearest
    reach = lambda i: max(np.linalg.norm(body.centre[k] - body.centre[joint]) for k in _subtree(body.parent, i))  # noqa: E731
    return max(same, key=reach)


def _farthest(points, motion: np.ndarray, joints: set[int], origin: np.ndarray) -> np.ndarray:
    """Of the points of the given joints' segments, in the base pose, the farthest from the origin."""
    placed = [motion[j][:3, :3] @ p + motion[j][:3, 3] for j, p in points if j in joints]
    return max(placed, key=lambda p: float(np.linalg.norm(p - origin)))


def _farthest_clip_point(clip: ClipMotion, joint: int) -> int | None:
    """The clip point below a joint (End Sites included) farthest from it at rest, or None."""
    below = clip.below(joint)
    return max(below, key=lambda p: float(np.linalg.norm(clip.rest[p] - clip.rest[joint]))) if below else None


def least_turns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotations (k x 3 x 3) carrying unit vectors a onto unit vectors b, row by row."""
    axes = np.cross(a, b)
    return rotations_of(axes, np.arctan2(np.linalg.norm(axes, axis=1), np.einsum("ka,ka->k", a, b)))


def world_rotations(body: Body, humanoid: Humanoid, clip: ClipMotion, driven: dict[int, int],
                    bone_list: list[Bone]) -> np.ndarray:
    """Every figure joint's world rotation from rest per frame (F, N, 3, 3): driven joints as their
    clip bones point and twist, the others turned with their parents from their initial rotations."""
    frames = len(clip.rotations)
    base = initial_rotations(humanoid)
    world = np.empty((frames, body.size, 3, 3))
    targets = {b.joint: _bone_rotation(clip, b) for b in bone_list}
    for j in range(body.size):
        if j in targets:
            world[:, j] = targets[j]
        elif body.parent[j] < 0:
            world[:, j] = clip.rotations[:, driven[j]] if j in driven else base[j]
        else:
            world[:, j] = world[:, body.parent[j]] @ base[j]
    return world


def _bone_rotation(clip: ClipMotion, bone: Bone) -> np.ndarray:
    twisted = clip.rotations[:, bone.twist_joint] @ bone.rest_turn
    if bone.clip_end is None:
        return twisted
    now = clip.positions[:, bone.clip_end] - clip.positions[:, bone.clip_joint]
    length = np.linalg.norm(now, axis=1, keepdims=True)
    aim = np.where(length > tol.zero, now / np.where(length > tol.zero, length, 1.0), 0.0)
    pointing = twisted @ unit(bone.figure_bone)
    swing = least_turns(pointing, np.where(length > tol.zero, aim, pointing))
    return swing @ twisted


def driven_joints(body: Body, names: ClipNames) -> tuple[dict[int, int], list[str]]:
    """Figure joint -> the clip joint that drives it, and the H-Anim joints the clip drives that the
    figure lacks; the clip's root drives the figure's root."""
    index = names.index()
    driven = {}
    lacking = []
    for name, clip_joint in index.items():
        if name == ROOT:
            driven[0] = clip_joint
        elif name in body.index:
            driven[body.index[name]] = clip_joint
        else:
            lacking.append(name)
    return dict(sorted(driven.items())), lacking


def leg_length(points: np.ndarray, index: dict[str, int]) -> float | None:
    """The mean of the two legs' hip-knee-ankle lengths between the given points; None without legs."""
    sides = []
    for side in SIDES:
        names = [side + n for n in LEG_JOINTS]
        if all(n in index for n in names):
            hip, knee, ankle = (points[index[n]] for n in names)
            sides.append(np.linalg.norm(knee - hip) + np.linalg.norm(ankle - knee))
    return float(np.mean(sides)) if sides else None
