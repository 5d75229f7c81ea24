"""Each segment's rotation from a rest pose to the figure's posture: its bone's direction, and a
second direction fixed in it (rest-poses.tsv) from the joints it carries or from its own shape
(rest_cues); bench/ACCURACY.md gives the reasons.
"""

from __future__ import annotations

import numpy as np

from . import tables
from .constants import tol
from .geometry import degrees_between, unit
from .kinematics import Body, least_turn, rotation_of, rotations_of, twist_angle
from .model import Figure
from .rest_cues import flat_normal, long_axis, mirror_axis, own_triangles, own_vertices, parts_using, sole_normal

BENT_DEGREES = 15.0  # a child joint bent less than this says nothing about the twist
MIN_BONE = 0.01  # a bone shorter than this fraction of the figure's size has no direction to go by
GROUND_STEP = 1.0  # degrees: the steps in which a toe is turned down to the ground, before refining
TWIST_FROM = {"l_elbow": "l_wrist", "r_elbow": "r_wrist"}  # the forearm turns with the hand: the wrist does not twist


class _Posture:
    """A figure's joints and parts in its posture, and the rows of rest-poses.tsv that apply."""

    def __init__(self, body: Body, figure: Figure | None, rest_pose: str):
        self.body, self.figure, self.pose = body, figure, rest_pose
        self.names = [tables.hanim_1_equivalents().get(n, n) for n in body.names]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.children = [[c for c in range(body.size) if body.parent[c] == i] for i in range(body.size)]
        rows = tables.rest_directions()
        self.bones = {d.joint: d for d in rows if d.kind == "bone"}
        self.pairs = [d for d in rows if d.kind in ("across", "mirror") and d.joint == "*"]
        self.own = {d.joint: d for d in rows if d.kind not in ("bone", "across") and d.joint != "*"}
        self.spine = {d.joint for d in self.bones.values() if d.toward == "spine"} | {"skullbase"}
        self.shortest = MIN_BONE * float(np.ptp(body.centre, axis=0).max()) if body.size else 0.0
        self._own: dict[int, np.ndarray] = {}
        self.using = parts_using(figure)  # how many parts use each vertex

    def points(self, i: int) -> np.ndarray:
        """The vertices that only the part of joint i uses, in the posture."""
        if i not in self._own:
            part = list(self.figure.parts)[i]
            self._own[i] = self.figure.mesh.vertices[own_vertices(self.figure, part, self.using)]
        return self._own[i]

    def reach(self, i: int, toward: str) -> np.ndarray | None:
        """The unit direction from joint i to the joint toward, else to its own vertices' middle."""
        c = self.index.get(toward)
        if c is not None and c in self.children[i]:
            return unit(self.body.centre[c] - self.body.centre[i])
        if self.figure is None or not len(self.points(i)):
            return None
        return unit(self.points(i).mean(axis=0) - self.body.centre[i])


def segment_rotations(body: Body, rest_pose: str, figure: Figure | None = None) -> np.ndarray:
    """Each segment's rotation from rest_pose to the figure's posture, in the humanoid's frame;
    with the figure (in the same posture), also from the segments' own shapes."""
    posture = _Posture(body, figure, rest_pose)
    world = np.tile(np.eye(3), (body.size, 1, 1))
    for i in range(body.size):  # parents first
        parent = world[body.parent[i]] if body.parent[i] >= 0 else np.eye(3)
        world[i] = _rotation(posture, i, parent, world)
    for i in range(body.size):
        hand = posture.index.get(TWIST_FROM.get(posture.names[i], ""))
        if hand is not None and hand in posture.children[i] and posture.names[i] in posture.bones:
            axis = np.asarray(posture.bones[posture.names[i]].direction[rest_pose], float)
            world[i] = world[i] @ rotation_of(np.r_[axis, twist_angle(world[i].T @ world[hand], axis)])
    return world


def _rotation(posture: _Posture, i: int, parent: np.ndarray, world: np.ndarray) -> np.ndarray:
    """Segment i's rotation from rest, given its parent's (and those found so far): by the first
    row that applies."""
    name = posture.names[i]
    bone = posture.bones.get(name)
    now = _bone_now(posture, i, bone) if bone else None
    if now is not None:
        rest = np.asarray(bone.direction[posture.pose], float)
        side = _side(posture, i, now, bone, parent)
        if side is not None:
            return _frame(now, side[1]) @ _frame(rest, side[0]).T
        return least_turn(parent @ rest, now) @ parent
    row = posture.own.get(name)
    if row is None or posture.figure is None:
        return parent
    turn = {"sole": _sole, "mirror": _mirrored, "unflex": _unflexed, "ground": _grounded}.get(row.kind)
    found = turn(posture, i, row, parent, world) if turn else None
    return parent if found is None else found


def _bone_now(posture: _Posture, i: int, bone) -> np.ndarray | None:
    """The direction of segment i's bone in the posture: to its toward joint, or for a segment
    with neither that nor children, to its own vertices' middle; None when it has none."""
    toward = _toward(posture, i, bone)
    if toward is not None:
        return unit(posture.body.centre[toward] - posture.body.centre[i])
    if bone.toward == "spine" or posture.children[i] or posture.figure is None:
        return None
    return posture.reach(i, bone.toward)


def _toward(posture: _Posture, i: int, bone) -> int | None:
    """The joint the segment of joint i points to: a child joint of i, or for the spine the next
    spine joint up that lies more than MIN_BONE apart from i; None when there is none."""
    body, names, children = posture.body, posture.names, posture.children[i]
    if bone.toward != "spine":
        c = posture.index.get(bone.toward)
        return c if c in children else None
    while True:
        c = next((c for c in children if names[c] in posture.spine), None)
        if c is None or np.linalg.norm(body.centre[c] - body.centre[i]) > posture.shortest:
            return c
        children = posture.children[c]


def _side(posture: _Posture, i: int, now: np.ndarray, bone, parent: np.ndarray):
    """(rest side, posed side): a second direction that fixes the segment's turn about its bone:
    across a pair of its child joints (or its own mirror axis near them), across its flat shape,
    or square to the bend of the joint beyond; None when none does."""
    body, index, pose = posture.body, posture.index, posture.pose
    for pair in posture.pairs:
        a, b = index.get(pair.start), index.get(pair.toward)
        if a is not None and b is not None and body.parent[a] == i == body.parent[b]:
            side = body.centre[b] - body.centre[a]
            if pair.kind == "mirror" and posture.figure is not None:
                mirror = mirror_axis(posture.points(i), side)
                side = side if mirror is None else mirror
            return np.asarray(pair.direction[pose], float), side
    flat = posture.own.get(posture.names[i])
    if flat is not None and flat.kind == "flat" and posture.figure is not None:
        normal = flat_normal(posture.points(i))
        rest = np.asarray(flat.direction[pose], float)
        if normal is not None and np.linalg.norm(np.cross(now, normal)) > np.sin(np.radians(BENT_DEGREES)):
            side = unit(np.cross(now, normal))
            return rest, side if side @ (parent @ rest) >= 0 else -side
    return _hinge(posture, i, now, bone)


def _hinge(posture: _Posture, i: int, now: np.ndarray, bone):
    """(rest hinge, posed hinge): the axis the joint beyond bends about, when it is bent."""
    hinge = bone.hinge[posture.pose]
    toward = _toward(posture, i, bone)
    if hinge is None or toward is None:
        return None
    names, body = posture.names, posture.body
    beyond = _toward(posture, toward, posture.bones[names[toward]]) if names[toward] in posture.bones else None
    if beyond is None:
        beyond = next(iter(posture.children[toward]), None)
    if beyond is None:
        return None
    next_bone = unit(body.centre[beyond] - body.centre[toward])
    if degrees_between(now, next_bone) < BENT_DEGREES:
        return None
    return np.asarray(hinge, float), np.cross(now, next_bone)


def _sole(posture: _Posture, i: int, row, parent: np.ndarray, world: np.ndarray) -> np.ndarray | None:
    """A foot's rotation: its sole's normal up, and its length (else its direction to toward)
    square to that, forward."""
    centre = posture.body.centre[i]
    points = posture.points(i)
    triangles = own_triangles(posture.figure, list(posture.figure.parts)[i], posture.using)
    normal = sole_normal(posture.figure.mesh.vertices, triangles, centre) if len(points) else None
    forward = posture.reach(i, row.toward)
    if normal is None or forward is None or np.linalg.norm(np.cross(normal, forward)) < np.sin(np.radians(BENT_DEGREES)):
        return None
    rest_up, rest_forward = (np.asarray(v, float) for v in (row.direction[posture.pose], row.hinge[posture.pose]))
    along = long_axis(points, normal, forward)
    forward = forward if along is None else along
    return _frame(-normal, forward) @ _frame(rest_up, rest_forward).T


def _mirrored(posture: _Posture, i: int, row, parent: np.ndarray, world: np.ndarray) -> np.ndarray | None:
    """The rotation of a pelvis or a head: turned the least way from its parent's so that its
    across lies as rest says: the mirror axis of its own shape nearest the line between its pair
    of joints (hips, eyes), else that line, else the mirror axis nearest its parent's across."""
    rest = np.asarray(row.direction[posture.pose], float)
    a, b = posture.index.get(row.start), posture.index.get(row.toward)
    pair = a is not None and b is not None and a in posture.children[i] and b in posture.children[i]
    line = unit(posture.body.centre[b] - posture.body.centre[a]) if pair else None
    across = mirror_axis(posture.points(i), parent @ rest if line is None else line)
    across = line if across is None else across
    return None if across is None else least_turn(parent @ rest, across) @ parent


def _unflexed(posture: _Posture, i: int, row, parent: np.ndarray, world: np.ndarray) -> np.ndarray | None:
    """A finger's rotation: its parent's, bent about its knuckles' line (the hand's across pair,
    else the axis given, in its parent's rest frame) as far as its direction is bent from
    straight on from its parent's bone."""
    p = posture.body.parent[i]
    now = posture.reach(i, row.toward)
    if p < 0 or now is None:
        return None
    axis = parent @ _knuckles(posture, p, world, np.asarray(row.direction[posture.pose], float))
    straight = unit(posture.body.centre[i] - posture.body.centre[p])
    bent, along = now - (now @ axis) * axis, straight - (straight @ axis) * axis
    if min(np.linalg.norm(bent), np.linalg.norm(along)) < np.sin(np.radians(BENT_DEGREES)):
        return None
    angle = np.arctan2(np.cross(along, bent) @ axis, along @ bent)
    return rotation_of(np.r_[axis, angle]) @ parent


def _knuckles(posture: _Posture, i: int, world: np.ndarray, given: np.ndarray) -> np.ndarray:
    """An axis ``given`` in the rest frame along the across direction of the nearest hand from
    segment i up whose across pair (the knuckles) is present: that pair's own line, as the hand
    holds it; any other, as given."""
    body, index = posture.body, posture.index
    hand = i
    while hand >= 0:
        for pair in posture.pairs:
            a, b = index.get(pair.start), index.get(pair.toward)
            if pair.kind == "across" and a is not None and b is not None and body.parent[a] == hand == body.parent[b]:
                along = abs(np.asarray(pair.direction[posture.pose], float) @ given) > 1 - tol.parallel
                return world[hand].T @ unit(body.centre[b] - body.centre[a]) if along else given
        hand = body.parent[hand]
    return given


def _grounded(posture: _Posture, i: int, row, parent: np.ndarray, world: np.ndarray) -> np.ndarray | None:
    """A toe's rotation: its parent's, turned about the given axis (across the foot) as far as
    lifts its lowest point to its parent's, with its middle ahead of its joint."""
    p = posture.body.parent[i]
    toe, foot = posture.points(i), posture.points(p) if p >= 0 else np.zeros((0, 3))
    if not len(toe) or not len(foot):
        return None
    axis = parent @ np.asarray(row.direction[posture.pose], float)
    up, ahead = parent @ np.array([0.0, 1, 0]), parent @ np.array([0.0, 0, 1])
    centre = posture.body.centre[i]
    angles = np.radians(np.arange(-180.0, 180.0, GROUND_STEP))
    turns = rotations_of(np.tile(axis, (len(angles), 1)), angles)
    lowest = np.einsum("kij,nj,i->kn", turns, toe - centre, up)
    gap = lowest.min(axis=1) + centre @ up - (foot @ up).min()
    crossing = np.flatnonzero(np.sign(gap) != np.sign(np.roll(gap, -1)))
    if not len(crossing):
        return None
    middle = toe.mean(axis=0) - centre
    roots = [angles[k] + np.radians(GROUND_STEP) * gap[k] / (gap[k] - gap[(k + 1) % len(gap)]) for k in crossing]
    best = max(roots, key=lambda a: (rotation_of(np.r_[axis, a]) @ middle) @ ahead)
    return rotation_of(np.r_[axis, -best]) @ parent


def _frame(axis: np.ndarray, side: np.ndarray) -> np.ndarray:
    """The right-handed frame of a unit axis and the part of side square to it."""
    second = unit(side - (side @ axis) * axis)
    return np.stack([axis, second, np.cross(axis, second)], axis=1)
