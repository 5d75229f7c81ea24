"""Motion capture onto the figure's own skeleton: the clip's forward kinematics in the figure's axes,
and each of the figure's bones turned, frame by frame, to point where the clip's bone points,
keeping the clip's twist about it (bench/MOTION.md, "Motion capture").

A bone runs from a driven joint to its nearest driven descendant, on the figure as on the clip;
clip joints that drive nothing lie inside such a bone, so their motion bends it and reaches the
figure as the bone's direction. A joint at a chain's end turns as its clip joint does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import tol
from ..errors import ConversionError
from ..geometry import unit
from ..kinematics import Body, least_turn, least_turns, rot_x, rot_y, rot_z, subtree
from ..model import Clip, Humanoid
from .skeletons import ROOT, ClipNames

AXIS_ROTATIONS = {"X": rot_x, "Y": rot_y, "Z": rot_z}
POSITION_AXES = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
SIDES = ("l_", "r_")
SHORT_BONE = 0.02  # a bone shorter than this fraction of the leg gives no direction: its joint only turns
LEFT_HIPS = ("l_hip", "r_hip")  # the clip's left: from its right hip to its left
LEG_JOINTS = ("hip", "knee", "ankle")  # a leg, from the top
# a chain's last joint that lies at less than this share of the clip's joint's place along the way
# from the joint above to the chain's tip is not the same joint (Korean figures' toe joints lie
# 0.11-0.24 of the way from the ankle to the toe tip, CMU's toe joint 0.67, MakeHuman's 0.73)
END_SHARE = 0.5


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
        inside = set(subtree(self.point_parent[: self.joints], joint))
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
    axes = clip_axes(clip, rest, names)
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


def clip_axes(clip: Clip, rest: np.ndarray, names: ClipNames) -> np.ndarray:
    """The rotation that turns the clip's axes into the figure's: its up (root to head, taken as the
    nearest axis) to +Y, and its left (right hip to left hip, square to up) to +X."""
    index = names.index
    root = index[ROOT]
    top = index.get("skullbase", max((i for n, i in index.items() if n.startswith(("vl", "vt", "vc"))), default=root))
    rise = rest[top] - rest[root]
    if np.linalg.norm(rise) < tol.zero:
        rise = rest[root] - rest[index["l_knee"]]
    up = np.zeros(3)
    up[np.argmax(np.abs(rise))] = np.sign(rise[np.argmax(np.abs(rise))])
    left = rest[index[LEFT_HIPS[0]]] - rest[index[LEFT_HIPS[1]]]
    left = left - (left @ up) * up
    if np.linalg.norm(left) < tol.direction:
        hip = index[LEFT_HIPS[0]]
        raise ConversionError("the clip's hips lie one above the other at rest: it has no left and right",
                              clip.source, clip.lines[hip])
    left = unit(left)
    return np.stack([left, up, np.cross(left, up)])


def initial_rotations(humanoid: Humanoid) -> np.ndarray:
    """Each joint's initial rotation in the file (the modelled posture; the identity where none)."""
    return np.array([j.rotation if j.rotation is not None else np.eye(3) for j in humanoid.joints])


def bones(body: Body, humanoid: Humanoid, clip: ClipMotion, driven: dict[int, int], leg: float) -> list[Bone]:
    """The bone of every driven figure joint but the root (driven: figure joint -> clip joint). A
    joint that ends its chain (a hand, a foot, the head) turns as its clip joint does, from its rest
    turned as the bone above it is: the landmarks at chains' ends (End Sites, skull tops) differ
    from skeleton to skeleton, the limbs' joints do not."""
    base = initial_rotations(humanoid)
    for j in driven:
        base[j] = np.eye(3)
    motion = body.transforms_from_rotations(base)
    place = lambda j: motion[j][:3, :3] @ body.centre[j] + motion[j][:3, 3]  # noqa: E731
    turns: dict[int, np.ndarray] = {}
    out = []
    for j, a in driven.items():
        if body.parent[j] < 0:
            continue
        above = turns.get(_driven_ancestor(body, j, driven), np.eye(3))
        end = _figure_end(body, j, driven)
        figure_bone = motion[j][:3, :3].T @ (place(end) - place(j)) if end is not None else np.zeros(3)
        clip_bone = clip.rest[driven[end]] - clip.rest[a] if end is not None else np.zeros(3)
        if min(np.linalg.norm(figure_bone), np.linalg.norm(clip_bone)) < SHORT_BONE * leg:
            turns[j] = above
            out.append(Bone(j, a, None, a, figure_bone, above))
            continue
        turns[j] = least_turn(unit(figure_bone), unit(clip_bone))
        out.append(Bone(j, a, driven[end], int(clip.point_parent[driven[end]]), figure_bone, turns[j]))
    return out


def _driven_ancestor(body: Body, joint: int, driven: dict[int, int]) -> int | None:
    parent = body.parent[joint]
    while parent >= 0 and parent not in driven:
        parent = body.parent[parent]
    return int(parent) if parent >= 0 else None


def _figure_end(body: Body, joint: int, driven: dict[int, int]) -> int | None:
    """The driven joint a bone ends at: of the nearest driven descendants, those on the joint's own
    side (a spine joint's: the spine), then the one whose subtree reaches farthest."""
    below = [i for i in subtree(body.parent, joint) if i != joint and i in driven]
    nearest = [i for i in below if not any(k in below for k in body.chain(body.names[joint], body.names[i])[1:-1])]
    if not nearest:
        return None
    side = body.names[joint][:2] if body.names[joint].startswith(SIDES) else ""
    same = [i for i in nearest if (body.names[i][:2] if body.names[i].startswith(SIDES) else "") == side] or nearest
    reach = lambda i: max(np.linalg.norm(body.centre[k] - body.centre[joint]) for k in subtree(body.parent, i))  # noqa: E731
    return max(same, key=reach)


def farthest_below(clip: ClipMotion, joint: int) -> int | None:
    """The clip point below a joint (End Sites included) farthest from it at rest, or None."""
    below = clip.below(joint)
    return max(below, key=lambda p: float(np.linalg.norm(clip.rest[p] - clip.rest[joint]))) if below else None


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


def figure_tip(body: Body, humanoid: Humanoid, joint: int) -> np.ndarray:
    """The rest point below a joint (joint centres and sites of its subtree) farthest from it."""
    below = subtree(body.parent, joint)
    points = [body.centre[i] for i in below if i != joint]
    points += [np.asarray(site.position, float) for i in below if humanoid.joints[i].segment is not None
               for site in humanoid.joints[i].segment.sites]
    return max(points, key=lambda p: float(np.linalg.norm(p - body.centre[joint])), default=body.centre[joint])


def share_along(start: np.ndarray, joint: np.ndarray, tip: np.ndarray) -> float:
    """How far a joint lies from the joint above it, as a share of the way on to the chain's tip."""
    near, far = np.linalg.norm(joint - start), np.linalg.norm(tip - joint)
    return float(near / max(near + far, tol.zero))


def misplaced_ends(body: Body, humanoid: Humanoid, clip: ClipMotion, driven: dict[int, int]) -> dict[int, tuple[float, float]]:
    """Driven joints at a chain's end that lie much nearer the driven joint above them than the clip's
    joint does, as a share of the way to the chain's tip (less than END_SHARE of the clip's share):
    the figure is cut elsewhere there (a toe part that is the whole forefoot), so the clip's joint is
    not its joint. Joint -> (its share, the clip's)."""
    out = {}
    for e, b in driven.items():
        above = _driven_ancestor(body, e, driven) if body.parent[e] >= 0 else None
        if not above or any(k in driven for k in subtree(body.parent, e) if k != e):
            continue
        tip = farthest_below(clip, b)
        if tip is None:
            continue
        shares = (share_along(body.centre[above], body.centre[e], figure_tip(body, humanoid, e)),
                  share_along(clip.rest[driven[above]], clip.rest[b], clip.rest[tip]))
        if shares[0] < END_SHARE * shares[1]:
            out[e] = shares
    return out


def driven_joints(body: Body, names: ClipNames) -> tuple[dict[int, int], list[str]]:
    """Figure joint -> the clip joint that drives it, and the H-Anim joints the clip drives that the
    figure lacks; the clip's root drives the figure's root."""
    index = names.index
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
