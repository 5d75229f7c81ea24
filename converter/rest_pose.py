"""Between extract_joints and build_humanoid: stand the figure in the humanoid's frame, facing +Z
on the ground between its feet, and turn each segment about its joint into a rest pose, keeping
the posture as rotations from rest; bench/ACCURACY.md gives the reasons.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import tables
from .constants import tol
from .extract_joints import extract_joints, standing_height
from .geometry import unit
from .kinematics import UP, Body, homogeneous, least_turn
from .model import Figure, Skeleton
from .options import REST_POSES
from .rigid import move_mesh, part_body

QUARTER_TURN = 90.0  # degrees
SNAP_DEGREES = 15.0  # a facing this close to a quarter turn is taken to be exactly it
DISAGREE_DEGREES = 60.0  # cues for the facing further apart than this are worth a warning
BENT_DEGREES = 15.0  # a child joint bent less than this says nothing about the twist
MIN_BONE = 0.01  # a bone shorter than this fraction of the figure's size has no direction to go by
SETTLE_ROUNDS = 8  # at most this many rounds of finding the joints again in the rest geometry
SETTLED = 0.001  # joints that move less than this fraction of the height in a round have settled


def place(figure: Figure, skeleton: Skeleton, rest_pose: str = "as-is") -> tuple[Figure, Skeleton]:
    """The figure facing +Z with its origin on the ground between the feet, and re-posed into
    rest_pose unless that is 'as-is'."""
    if rest_pose not in REST_POSES:
        raise ValueError(f"rest_pose must be one of {', '.join(REST_POSES)}")
    angle, warnings = facing_turn(figure, skeleton)
    figure, skeleton = moved(figure, skeleton, homogeneous(_about_up(angle), np.zeros(3)))
    modelled_ground = ground_point(figure, skeleton)
    modelled = np.array([figure.mesh.vertices.min(axis=0), figure.mesh.vertices.max(axis=0)]) - modelled_ground
    if rest_pose != "as-is":
        skeleton = settled(figure, skeleton, rest_pose)
        figure, skeleton = unposed(figure, skeleton, rest_pose)
    ground = ground_point(figure, skeleton)
    figure, skeleton = moved(figure, skeleton, homogeneous(np.eye(3), -ground))
    if rest_pose == "as-is":
        return figure, dataclasses.replace(skeleton, warnings=skeleton.warnings + warnings)
    # the posture shown from the rest pose stands where the modelled figure stood
    return figure, dataclasses.replace(skeleton, warnings=skeleton.warnings + warnings,
                                       posture_shift=ground - modelled_ground, posture_bounds=modelled)


# Facing and ground

def facing_cues(figure: Figure, skeleton: Skeleton) -> dict[str, np.ndarray]:
    """Where the figure faces, level and unit, as each cue tells it: the feet (ankle to the
    foot's middle), the face (skull base to the eyes) and the sides of the hips and shoulders
    (the left lies at +X when facing +Z)."""
    centre = _centres_by_hanim_1_name(figure, skeleton)
    cues = {}
    for side in "lr":
        if f"{side}_ankle" in centre:
            foot = _points_of(figure, [f"{side}_ankle", f"{side}_subtalar", f"{side}_midtarsal"])
            if len(foot):
                cues[f"{side} foot"] = foot.mean(axis=0) - centre[f"{side}_ankle"]
    eyes = _points_of(figure, ["l_eyeball_joint", "r_eyeball_joint"])
    if "skullbase" in centre and len(eyes):  # a head without eyes shows no face to go by
        cues["face"] = eyes.mean(axis=0) - centre["skullbase"]
    for pair in ("hip", "shoulder"):
        if f"l_{pair}" in centre and f"r_{pair}" in centre:
            cues[f"{pair}s"] = np.cross(centre[f"l_{pair}"] - centre[f"r_{pair}"], UP)
    level = {name: cue * [1, 0, 1] for name, cue in cues.items()}
    return {name: cue / np.linalg.norm(cue) for name, cue in level.items() if np.linalg.norm(cue) > tol.parallel}


def facing_turn(figure: Figure, skeleton: Skeleton) -> tuple[float, list[str]]:
    """The turn about +Y (radians) that makes the figure face +Z, and warnings when cues disagree."""
    cues = facing_cues(figure, skeleton)
    if not cues:
        return 0.0, ["no feet, face, hips or shoulders to tell the facing by: kept as it is"]
    forward = sum(cues.values())
    if np.linalg.norm(forward) < tol.parallel:
        return 0.0, ["the facing cues cancel out: kept as it is"]
    heading = np.degrees(np.arctan2(forward[0], forward[2]))
    quarter = QUARTER_TURN * round(heading / QUARTER_TURN)
    if abs(heading - quarter) <= SNAP_DEGREES:
        heading = quarter
    warnings = [f"the {name} face {np.degrees(np.arctan2(cue[0], cue[2])):.0f} degrees, the figure {heading:.0f}"
                for name, cue in cues.items()
                if _degrees_between(cue, forward) > DISAGREE_DEGREES]
    return float(np.radians(-heading)), warnings


def ground_point(figure: Figure, skeleton: Skeleton) -> np.ndarray:
    """On the ground under the middle of the ankles (or of the whole figure without feet)."""
    centre = _centres_by_hanim_1_name(figure, skeleton)
    ankles = [centre[n] for n in ("l_ankle", "r_ankle") if n in centre]
    vertices = figure.mesh.vertices
    middle = np.mean(ankles, axis=0) if ankles else (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    return np.array([middle[0], vertices[:, 1].min(), middle[2]])


def moved(figure: Figure, skeleton: Skeleton, motion: np.ndarray) -> tuple[Figure, Skeleton]:
    """The figure and its skeleton under one rigid 4x4 motion."""
    rotation, shift = motion[:3, :3], motion[:3, 3]
    apply = lambda points: points @ rotation.T + shift  # noqa: E731
    mesh = figure.mesh
    normals = None if mesh.normals is None else mesh.normals @ rotation.T
    figure = dataclasses.replace(figure, mesh=dataclasses.replace(mesh, vertices=apply(mesh.vertices), normals=normals))
    joints = {name: dataclasses.replace(j, centre=apply(j.centre),
                                        boundary=None if j.boundary is None else apply(j.boundary))
              for name, j in skeleton.joints.items()}
    sites = [dataclasses.replace(s, position=apply(s.position)) for s in skeleton.sites]
    posture = {name: rotation @ r @ rotation.T for name, r in skeleton.posture.items()}
    return figure, dataclasses.replace(skeleton, root=apply(skeleton.root), joints=joints, sites=sites,
                                       posture=posture, placement=motion @ skeleton.placement)


# The rest pose

def unposed(figure: Figure, skeleton: Skeleton, rest_pose: str) -> tuple[Figure, Skeleton]:
    """Each segment turned about its joint into the rest pose; the posture kept as rotations."""
    body, world, motions, rest = _rest_geometry(figure, skeleton, rest_pose)
    index = {name: i for i, name in enumerate(figure.parts)}
    apply = lambda part, points: points @ motions[index[part], :3, :3].T + motions[index[part], :3, 3]  # noqa: E731
    joints = {name: dataclasses.replace(joint, centre=apply(name, joint.centre),
                                        boundary=None if joint.boundary is None else apply(name, joint.boundary))
              for name, joint in skeleton.joints.items()}
    sites = [dataclasses.replace(s, position=apply(s.part, s.position)) for s in skeleton.sites]
    posture = {body.names[i]: world[i] for i in range(body.size)}
    root = next(iter(figure.parts))  # parents come first: the root part
    return rest, dataclasses.replace(skeleton, root=apply(root, skeleton.root), joints=joints, sites=sites,
                                     posture=posture)


def settled(figure: Figure, skeleton: Skeleton, rest_pose: str) -> Skeleton:
    """The skeleton with its joints on loose seams found again in the rest geometry they un-pose,
    each round moving them to the mean of the rounds so far, until they settle (else with a warning)."""
    moving = [name for name, joint in skeleton.joints.items() if joint.on_loose_seam]
    if not moving:
        return skeleton
    height = standing_height(figure)
    for rounds in range(1, SETTLE_ROUNDS + 1):
        again = _found_again(figure, skeleton, rest_pose, moving)
        joints = dict(skeleton.joints)
        for name, centre in again.items():
            mean = joints[name].centre + (centre - joints[name].centre) / (rounds + 1)
            joints[name] = dataclasses.replace(joints[name], centre=mean)
        step = max(float(np.linalg.norm(joints[name].centre - skeleton.joints[name].centre)) for name in moving)
        skeleton = dataclasses.replace(skeleton, joints=joints)
        if step < SETTLED * height:
            return skeleton
    warning = (f"the joints did not settle in the rest pose: the last of {SETTLE_ROUNDS} rounds moved one "
               f"{step / height:.1%} of the height")
    return dataclasses.replace(skeleton, warnings=skeleton.warnings + [warning])


def _found_again(figure: Figure, skeleton: Skeleton, rest_pose: str, names: list[str]) -> dict[str, np.ndarray]:
    """The named joints as the centre method finds them in the figure un-posed about the skeleton,
    taken back into the posture with the segment each rests on: its parent's (the root's, its own)."""
    _, _, motions, rest = _rest_geometry(figure, skeleton, rest_pose)
    found = extract_joints(rest).joints
    index = {name: i for i, name in enumerate(figure.parts)}
    back = {}
    for name in names:
        motion = motions[index[figure.parts[name].parent or name]]
        back[name] = motion[:3, :3].T @ (found[name].centre - motion[:3, 3])
    return back


def _rest_geometry(figure: Figure, skeleton: Skeleton, rest_pose: str) -> tuple[Body, np.ndarray, np.ndarray, Figure]:
    """The figure's body, its segments' rotations from rest, their motions back to rest, and the
    figure moved by them."""
    body = part_body(figure, skeleton)
    world = segment_rotations(body, rest_pose)
    motions = _unposing(body, world)
    return body, world, motions, dataclasses.replace(figure, mesh=move_mesh(figure, body, motions))


def _unposing(body: Body, world: np.ndarray) -> np.ndarray:
    """Each segment's motion from the posture to rest: turned back about its joint, which rests
    where its parent's segment takes it."""
    motions = np.empty((body.size, 4, 4))
    for i in range(body.size):  # parents first
        parent = body.parent[i]
        centre = body.centre[i] if parent < 0 else motions[parent, :3, :3] @ body.centre[i] + motions[parent, :3, 3]
        motions[i] = homogeneous(world[i].T, centre - world[i].T @ body.centre[i])
    return motions


def segment_rotations(body: Body, rest_pose: str) -> np.ndarray:
    """Each segment's rotation from rest_pose to the figure's posture, in the humanoid's frame."""
    names = [tables.hanim_1_equivalents().get(n, n) for n in body.names]
    index = {n: i for i, n in enumerate(names)}
    directions = tables.rest_directions()
    bones = {d.joint: d for d in directions if d.kind == "bone"}
    across = [d for d in directions if d.kind == "across"]
    spine = {d.joint for d in bones.values() if d.toward == "spine"} | {"skullbase"}
    world = np.tile(np.eye(3), (body.size, 1, 1))
    for i in range(body.size):
        parent = world[body.parent[i]] if body.parent[i] >= 0 else np.eye(3)
        world[i] = parent
        bone = bones.get(names[i])
        toward = _toward(body, names, index, i, bone, spine) if bone else None
        if toward is None:
            continue
        rest, now = np.asarray(bone.direction[rest_pose]), unit(body.centre[toward] - body.centre[i])
        twist = _twist(body, names, index, i, toward, bone, across, bones, spine, rest_pose)
        if twist is not None:
            rest_side, now_side = twist
            world[i] = _frame(now, now_side) @ _frame(rest, rest_side).T
        else:
            world[i] = least_turn(parent @ rest, now) @ parent
    return world


def _toward(body: Body, names: list[str], index: dict, i: int, bone, spine: set) -> int | None:
    """The joint the segment of joint i points to: a child joint of i, or for the spine the next
    spine joint up that lies more than MIN_BONE apart from i; None when there is none."""
    children = [c for c in range(body.size) if body.parent[c] == i]
    if bone.toward != "spine":
        c = index.get(bone.toward)
        return c if c in children else None
    shortest = MIN_BONE * float(np.ptp(body.centre, axis=0).max())
    while True:
        c = next((c for c in children if names[c] in spine), None)
        if c is None or np.linalg.norm(body.centre[c] - body.centre[i]) > shortest:
            return c
        children = [d for d in range(body.size) if body.parent[d] == c]


def _twist(body, names, index, i, toward, bone, across, bones, spine, rest_pose):
    """(rest side, posed side): a second direction that fixes the segment's turn about its bone."""
    for pair in across:
        a, b = index.get(pair.start), index.get(pair.toward)
        if a is not None and b is not None and body.parent[a] == i == body.parent[b]:
            return np.asarray(pair.direction[rest_pose]), body.centre[b] - body.centre[a]
    hinge = bone.hinge[rest_pose]
    if hinge is None:
        return None
    beyond = _toward(body, names, index, toward, bones[names[toward]], spine) if names[toward] in bones else None
    if beyond is None:
        beyond = next((c for c in range(body.size) if body.parent[c] == toward), None)
    if beyond is None:
        return None
    now, next_bone = unit(body.centre[toward] - body.centre[i]), unit(body.centre[beyond] - body.centre[toward])
    if _degrees_between(now, next_bone) < BENT_DEGREES:
        return None
    return np.asarray(hinge), np.cross(now, next_bone)


def _frame(axis: np.ndarray, side: np.ndarray) -> np.ndarray:
    """The right-handed frame of a unit axis and the part of side square to it."""
    second = unit(side - (side @ axis) * axis)
    return np.stack([axis, second, np.cross(axis, second)], axis=1)


def _about_up(angle: float) -> np.ndarray:
    """The turn by angle (radians) about +Y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _centres_by_hanim_1_name(figure: Figure, skeleton: Skeleton) -> dict[str, np.ndarray]:
    """Each joint's centre, by the joint's H-Anim 1.0 name."""
    equivalents = tables.hanim_1_equivalents()
    return {equivalents.get(figure.parts[p].joint, figure.parts[p].joint): j.centre
            for p, j in skeleton.joints.items() if p in figure.parts}


def _points_of(figure: Figure, joints: list[str]) -> np.ndarray:
    """The vertices of the parts whose joints (H-Anim 1.0 names) are listed."""
    equivalents = tables.hanim_1_equivalents()
    parts = [p for p in figure.parts.values() if equivalents.get(p.joint, p.joint) in joints]
    if not parts:
        return np.zeros((0, 3))
    return figure.mesh.vertices[np.unique(np.concatenate([p.vertices for p in parts]))]


def _degrees_between(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two directions, in degrees."""
    return float(np.degrees(np.arccos(np.clip(unit(a) @ unit(b), -1, 1))))
