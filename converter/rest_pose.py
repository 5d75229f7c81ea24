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
from .geometry import degrees_between
from .kinematics import UP, Body, homogeneous
from .model import Figure, Joint, Skeleton
from .options import REST_POSES
from .rest_turns import segment_rotations
from .rigid import move_mesh, part_body

QUARTER_TURN = 90.0  # degrees
SNAP_DEGREES = 15.0  # a facing this close to a quarter turn is taken to be exactly it
DISAGREE_DEGREES = 60.0  # cues for the facing further apart than this are worth a warning
SETTLE_ROUNDS = 12  # at most this many rounds of finding the joints again in the rest geometry
SETTLED = 0.001  # joints that move less than this fraction of the height in a round have settled
# centres not found again: a welded seam's and the root's middle, which posing does not move, and
# the thigh's axis fit, which re-finding in the rest geometry moved further (bench/ACCURACY.md)
FIXED_METHODS = ("welded", "centroid", "axis")
CHILD_END_METHODS = ("sphere", "socket")  # centres in the child's own end, which move with it
SETTLE_SHARE = 0.5  # the share of the way to where a round finds a joint on a seam that it moves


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
                if degrees_between(cue, forward) > DISAGREE_DEGREES]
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
    """The skeleton with its joints (but those of FIXED_METHODS) found again in the rest geometry
    they un-pose, round after round until they settle (else as found in the posture, with a
    warning): a centre from the child's own end is taken whole, any other half way, and one that
    a round finds by another rule than the posture's is passed over in that round."""
    moving = [name for name, joint in skeleton.joints.items() if joint.rule not in FIXED_METHODS]
    if not moving:
        return skeleton
    height = standing_height(figure)
    given = skeleton
    for _ in range(SETTLE_ROUNDS):
        again = _found_again(figure, skeleton, rest_pose, moving)
        joints = dict(skeleton.joints)
        step = 0.0
        for name, found in again.items():
            if found.rule != joints[name].rule:
                continue  # another rule's centre says nothing of where this joint's own rule puts it
            share = 1.0 if found.rule in CHILD_END_METHODS + FIXED_METHODS else SETTLE_SHARE
            offset = found.centre - joints[name].centre
            step = max(step, float(np.linalg.norm(offset)))
            joints[name] = dataclasses.replace(found, centre=joints[name].centre + share * offset)
        skeleton = dataclasses.replace(skeleton, joints=joints)
        if step < SETTLED * height:
            return skeleton
    warning = (f"the joints did not settle in the rest pose: the last of {SETTLE_ROUNDS} rounds found one "
               f"{step / height:.1%} of the height from where it was; kept where the posture has them")
    return dataclasses.replace(given, warnings=given.warnings + [warning])


def _found_again(figure: Figure, skeleton: Skeleton, rest_pose: str, names: list[str]) -> dict[str, Joint]:
    """The named joints as the centre method finds them in the figure un-posed about the skeleton,
    taken back into the posture with the segment each rests on: its parent's (the root's, its
    own), or its own for a centre from its own end."""
    _, _, motions, rest = _rest_geometry(figure, skeleton, rest_pose)
    found = extract_joints(rest).joints
    index = {name: i for i, name in enumerate(figure.parts)}
    back = {}
    for name in names:
        own = found[name].rule in CHILD_END_METHODS
        motion = motions[index[name if own else figure.parts[name].parent or name]]
        back[name] = dataclasses.replace(found[name], centre=motion[:3, :3].T @ (found[name].centre - motion[:3, 3]),
                                         boundary=skeleton.joints[name].boundary)
    return back


def _rest_geometry(figure: Figure, skeleton: Skeleton, rest_pose: str) -> tuple[Body, np.ndarray, np.ndarray, Figure]:
    """The figure's body, its segments' rotations from rest, their motions back to rest, and the
    figure moved by them."""
    body = part_body(figure, skeleton)
    world = segment_rotations(body, rest_pose, figure)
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
