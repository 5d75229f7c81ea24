"""The humanoid as a multi-rigid-body system: joint frames, homogeneous transforms, Jacobian, IK.

Conventions (frames, angle order, X3D rotations) and the equations cited: bench/MOTION.md.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .constants import tol
from .model import Humanoid

# H-Anim's default position: facing +Z, +Y up, +X to the humanoid's left
UP = np.array([0.0, 1.0, 0.0])  # the humanoid's up, as in OBJ files and X3D
FORWARD = np.array([0.0, 0, 1])  # the way the humanoid faces
RIGHT = np.array([-1.0, 0, 0])  # the humanoid's right
X_AXIS, Y_AXIS, Z_AXIS = np.eye(3)  # a joint's own axes, in its frame
NO_AXIS = Z_AXIS  # the axis written for no rotation
SIDE_AXES = (X_AXIS, Z_AXIS)  # crossed with a direction to find one square to it: the first not near it
NEAR_AXIS = 0.9  # a unit direction with this much of an axis lies too near it to cross
# solve_ik's defaults
IK_DAMPING = 0.05  # damped least squares' damping, in metres
IK_ITERATIONS = 200  # most linearised steps
IK_MAX_STEP = 0.15  # the largest turn of a joint in one step, radians


def rot_x(a: np.ndarray) -> np.ndarray:
    return _turn_matrices(a, 1, 2)


def rot_y(b: np.ndarray) -> np.ndarray:
    return _turn_matrices(b, 2, 0)


def rot_z(g: np.ndarray) -> np.ndarray:
    return _turn_matrices(g, 0, 1)


def _turn_matrices(angle: np.ndarray, first: int, second: int) -> np.ndarray:
    """Rotations (..., 3, 3) by the angles about the axis square to axes first and second, turning
    first toward second."""
    c, s = np.cos(angle), np.sin(angle)
    matrices = np.zeros(np.shape(c) + (3, 3))
    matrices[..., 3 - first - second, 3 - first - second] = 1.0
    matrices[..., first, first] = matrices[..., second, second] = c
    matrices[..., first, second], matrices[..., second, first] = -s, s
    return matrices


def euler_zyx(angles: np.ndarray) -> np.ndarray:
    """R = Rot(z, gamma) Rot(y, beta) Rot(x, alpha) for angles (..., 3) = (alpha, beta, gamma)."""
    angles = np.asarray(angles, dtype=float)
    return rot_z(angles[..., 2]) @ rot_y(angles[..., 1]) @ rot_x(angles[..., 0])


def angles_of(rotation: np.ndarray) -> np.ndarray:
    """(alpha, beta, gamma) with euler_zyx(angles) == rotation; beta in [-pi/2, pi/2]."""
    r = np.asarray(rotation)
    beta = np.arcsin(np.clip(-r[..., 2, 0], -1.0, 1.0))
    alpha = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    gamma = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([alpha, beta, gamma], -1)


def axis_angle(rotation: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) as X3D SFRotation rows (x, y, z, angle), angle in [0, pi]
    (from atan2(|sin|, cos), accurate for small angles too)."""
    r = np.asarray(rotation, dtype=float)
    skew = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1) / 2
    sine = np.linalg.norm(skew, axis=-1)
    cosine = (np.trace(r, axis1=-2, axis2=-1) - 1) / 2
    angle = np.arctan2(sine, cosine)
    axis = skew / np.where(sine > tol.zero, sine, 1.0)[..., None]
    near_half_turn = (sine < tol.direction) & (cosine < 0)
    if np.any(near_half_turn):
        # sin ~ 0 near pi: the axis is the largest column of R + I
        symmetric = r + np.eye(3)
        best = np.argmax(np.linalg.norm(symmetric, axis=-2), axis=-1)
        column = np.take_along_axis(symmetric, best[..., None, None], axis=-1)[..., 0]
        column = column / np.linalg.norm(column, axis=-1, keepdims=True)
        axis = np.where(near_half_turn[..., None], column, axis)
    axis = np.where((sine <= tol.zero)[..., None] & ~near_half_turn[..., None], NO_AXIS, axis)
    return np.concatenate([axis, angle[..., None]], -1)


def rotation_of(axis_angle_row: np.ndarray) -> np.ndarray:
    """The rotation matrix of an (x, y, z, angle) row (Rodrigues)."""
    row = np.asarray(axis_angle_row, float)
    return rotations_of(row[None, :3], row[None, 3])[0]


def rotations_of(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (k, 3, 3) about k axes, not necessarily unit, by k angles; a zero axis
    gives the identity."""
    norms = np.linalg.norm(axes, axis=1)
    k = axes / np.where(norms < tol.zero, 1.0, norms)[:, None]
    angles = np.where(norms < tol.zero, 0.0, angles)
    skew = np.zeros((len(k), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    skew -= skew.transpose(0, 2, 1)
    return (np.eye(3) + np.sin(angles)[:, None, None] * skew
            + (1 - np.cos(angles))[:, None, None] * (skew @ skew))


def least_turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation carrying unit a onto unit b (about any axis square to a when b = -a)."""
    axis = np.cross(a, b)
    sine = float(np.linalg.norm(axis))
    angle = np.arctan2(sine, float(a @ b))
    if sine < tol.parallel and a @ b < 0:
        axis = np.cross(a, SIDE_AXES[0] if abs(a[0]) < NEAR_AXIS else SIDE_AXES[1])
    return rotation_of(np.r_[axis, angle])


def least_turns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """least_turn row by row: the smallest rotations (k x 3 x 3) carrying unit vectors a onto unit
    vectors b (about an axis square to a where b = -a)."""
    axes = np.cross(a, b)
    sines, cosines = np.linalg.norm(axes, axis=1), np.einsum("ka,ka->k", a, b)
    opposite = (sines < tol.parallel) & (cosines < 0)
    if opposite.any():
        side = np.where((np.abs(a[opposite, 0]) < NEAR_AXIS)[:, None], SIDE_AXES[0], SIDE_AXES[1])
        axes[opposite] = np.cross(a[opposite], side)
    return rotations_of(axes, np.arctan2(sines, cosines))


def subtree(parent: np.ndarray, joint: int) -> list[int]:
    """The joint and every joint below it, parents first (parent: each joint's parent index, -1 for
    the root; parents come before their children)."""
    found, inside = [joint], {joint}
    for i in range(joint + 1, len(parent)):
        if parent[i] in inside:
            found.append(i)
            inside.add(i)
    return found


def homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    shape = np.broadcast_shapes(rotation.shape[:-2], translation.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = rotation
    out[..., :3, 3] = translation
    out[..., 3, 3] = 1.0
    return out


@dataclass
class Body:
    """The joint tree of a humanoid with its rest centres and local frames, parents first."""

    names: list[str]
    parent: np.ndarray
    centre: np.ndarray
    frame: np.ndarray
    index: dict[str, int] = field(default_factory=dict)

    def __post_init__(self):
        self.index = {n: i for i, n in enumerate(self.names)}

    @classmethod
    def from_humanoid(cls, humanoid: Humanoid) -> "Body":
        names = [j.name for j in humanoid.joints]
        index = {n: i for i, n in enumerate(names)}
        parent = np.array([index[j.parent] if j.parent else -1 for j in humanoid.joints])
        centre = np.array([j.centre for j in humanoid.joints], dtype=float)
        return cls(names, parent, centre, rest_frames(parent, centre))

    @property
    def size(self) -> int:
        return len(self.names)

    def zero(self) -> np.ndarray:
        return np.zeros((self.size, 3))

    def chain(self, start: str | None, end: str) -> list[int]:
        """Joint indices from start (or the root) down to end, inclusive."""
        path = [self.index[end]]
        while self.parent[path[-1]] >= 0 and (start is None or self.names[path[-1]] != start):
            path.append(int(self.parent[path[-1]]))
        if start is not None and self.names[path[-1]] != start:
            raise ValueError(f"{start} is not an ancestor of {end}")
        return path[::-1]

    def rest_poses(self) -> np.ndarray:
        return homogeneous(self.frame, self.centre)

    @functools.cached_property
    def _relative_rest(self) -> np.ndarray:
        """Each joint's rest frame seen from its parent's rest frame."""
        rest = self.rest_poses()
        parent_rest = np.where(self.parent[:, None, None] >= 0, rest[np.maximum(self.parent, 0)], np.eye(4))
        return np.linalg.inv(parent_rest) @ rest

    @functools.cached_property
    def _inverse_rest(self) -> np.ndarray:
        return np.linalg.inv(self.rest_poses())

    def local_transforms(self, angles: np.ndarray) -> np.ndarray:
        """T_i: each joint's pose relative to its parent's frame (bench/MOTION.md, eq. 2)."""
        return self._local_from(euler_zyx(angles))

    def world_poses(self, angles: np.ndarray, root: np.ndarray | None = None) -> np.ndarray:
        """A_i = A_p T_i: products along the chain (eq. 3); root is an extra 4x4 on the root."""
        return self._chain_products(self.local_transforms(angles), root)

    def segment_transforms(self, angles: np.ndarray, root: np.ndarray | None = None) -> np.ndarray:
        """The motion of each joint's rest geometry: A_i A_i(0)^-1."""
        return self.world_poses(angles, root) @ self._inverse_rest

    def _local_from(self, rotations: np.ndarray) -> np.ndarray:
        return self._relative_rest @ homogeneous(rotations, np.zeros(3))

    def _chain_products(self, local: np.ndarray, root: np.ndarray | None = None,
                        joints: list[int] | None = None) -> np.ndarray:
        """The products down the chain; only those of ``joints`` (sorted, with every ancestor of
        each) when given, the other rows left unset."""
        poses = np.empty_like(local)
        for i in range(self.size) if joints is None else joints:
            base = poses[self.parent[i]] if self.parent[i] >= 0 else (root if root is not None else np.eye(4))
            poses[i] = base @ local[i]
        return poses

    def transforms_from_rotations(self, rotations: np.ndarray) -> np.ndarray:
        """Segment motions from X3D joint rotations: M_i = M_p T(c_i) Q_i T(-c_i)."""
        local = homogeneous(rotations, self.centre - np.einsum("nij,nj->ni", rotations, self.centre))
        return self._chain_products(local)

    def joint_rotations(self, angles: np.ndarray) -> np.ndarray:
        """Each joint's X3D ``rotation`` field as a matrix: Q_i = F_i R_i F_i^T."""
        return self.frame @ euler_zyx(angles) @ np.swapaxes(self.frame, -1, -2)

    def angles_from_rotations(self, rotations: np.ndarray) -> np.ndarray:
        """Inverse of joint_rotations: angles relative to the rest pose."""
        return angles_of(np.swapaxes(self.frame, -1, -2) @ rotations @ self.frame)

    def point(self, angles: np.ndarray, joint: str, rest_point: np.ndarray) -> np.ndarray:
        """Where a point that moves with joint's segment is, in the humanoid's frame."""
        motion = self.segment_transforms(angles)[self.index[joint]]
        return motion[:3, :3] @ rest_point + motion[:3, 3]

    def ancestors(self, joint: str) -> set[int]:
        return set(self.chain(None, joint))

    def jacobian(self, angles: np.ndarray, chain: list[int], joint: str, rest_point: np.ndarray) -> np.ndarray:
        """J (6 x 3k): the end point's linear and angular velocity per joint rate of the chain
        (eq. 5): the rates of (alpha, beta, gamma) turn about B Rz Ry x, B Rz y and B z."""
        poses = self.world_poses(angles)
        end = self.point(angles, joint, rest_point)
        axes = []
        for i in chain:
            alpha, beta, gamma = angles[i]
            base = poses[i][:3, :3] @ euler_zyx(angles[i]).T  # the joint's frame before its own rotation
            axes.append(np.stack([base @ rot_z(gamma) @ rot_y(beta) @ X_AXIS, base @ rot_z(gamma) @ Y_AXIS,
                                  base @ Z_AXIS], axis=1))
        return _velocity_jacobian(axes, [poses[i][:3, 3] for i in chain], end,
                                  [i in self.ancestors(joint) for i in chain])


def _velocity_jacobian(axes: list[np.ndarray], centres: list[np.ndarray], end: np.ndarray,
                       moves: list[bool]) -> np.ndarray:
    """Columns [axis x (end - centre); axis] for each joint's three rotation axes."""
    axes, active = np.asarray(axes), np.asarray(moves, dtype=bool)
    linear = np.cross(axes.transpose(0, 2, 1), (end - np.asarray(centres))[:, None, :]).transpose(0, 2, 1)
    blocks = np.where(active[:, None, None], np.concatenate([linear, axes], axis=1), 0.0)  # (joints, 6, 3)
    return blocks.transpose(1, 0, 2).reshape(6, 3 * len(axes))


def rest_frames(parent: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Each joint's rest frame F_i (bench/MOTION.md), parents first; degenerate bones keep the parent's frame."""
    frames = np.empty((len(parent), 3, 3))
    for i in range(len(parent)):
        if parent[i] < 0:
            frames[i] = np.eye(3)
            continue
        inherited = frames[parent[i]]
        bone = centre[i] - centre[parent[i]]
        length = np.linalg.norm(bone)
        if length < tol.parallel:
            frames[i] = inherited
            continue
        x = bone / length
        z = None
        for reference in (inherited[:, 2], inherited[:, 1], inherited[:, 0]):
            candidate = reference - (reference @ x) * x
            if np.linalg.norm(candidate) > tol.direction:
                z = candidate / np.linalg.norm(candidate)
                break
        y = np.cross(z, x)
        frames[i] = np.stack([x, y, z], axis=1)
    return frames


@dataclass
class Target:
    """An IK goal: a point that moves with a joint's segment, where it should be, and optionally
    the rotation the segment should have."""

    joint: str
    rest_point: np.ndarray
    goal: np.ndarray
    weight: float = 1.0
    orientation: np.ndarray | None = None
    orientation_weight: float = 1.0


def solve_ik(body: Body, chain: list[int], targets: list[Target], angles: np.ndarray | None = None,
             max_angle: np.ndarray | None = None, damping: float = IK_DAMPING, iterations: int = IK_ITERATIONS,
             rest_weight: float = 0.0, max_step: float = IK_MAX_STEP, tolerance: float = tol.identity) -> np.ndarray:
    """The chain's angles that bring the targets nearest their goals (damped least squares), from
    ``angles``; ``max_angle`` (per joint, radians) limits each joint's turn from rest, and
    ``rest_weight`` pulls toward rest where the targets leave freedom."""
    local = euler_zyx(body.zero() if angles is None else angles)
    ancestry = {t.joint: body.ancestors(t.joint) for t in targets}
    posed = sorted(set().union(*ancestry.values(), *(body.ancestors(body.names[i]) for i in chain)))
    for _ in range(iterations):
        poses = body._chain_products(body._local_from(local), joints=posed)
        motions = {name: poses[body.index[name]] @ body._inverse_rest[body.index[name]] for name in ancestry}
        axes = [poses[i][:3, :3] for i in chain]
        centres = [poses[i][:3, 3] for i in chain]
        rows, errors = [], []
        for target in targets:
            motion = motions[target.joint]
            here = motion[:3, :3] @ target.rest_point + motion[:3, 3]
            jac = _velocity_jacobian(axes, centres, here, [i in ancestry[target.joint] for i in chain])
            rows.append(target.weight * jac[:3])
            errors.append(target.weight * (target.goal - here))
            if target.orientation is not None:
                rows.append(target.orientation_weight * jac[3:])
                errors.append(target.orientation_weight * rotation_vector(target.orientation @ motion[:3, :3].T))
        if rest_weight:
            rows.append(rest_weight * np.eye(3 * len(chain)))
            errors.append(-rest_weight * np.concatenate([rotation_vector(local[i]) for i in chain]))
        jac, error = np.vstack(rows), np.concatenate(errors)
        step = _damped_step(jac, error, damping)
        if max_angle is not None:
            # a joint at its limit that would go further is held, and the others solve without it
            held = _beyond_limit(local[chain], step, max_angle[chain])
            if held.any():
                jac[:, np.repeat(held, 3)] = 0.0
                step = _damped_step(jac, error, damping)
        step *= min(1.0, max_step / max(np.linalg.norm(step, axis=1).max(), tol.zero))  # keep the direction
        local[chain] = local[chain] @ euler_zyx(step)
        if max_angle is not None:
            local[chain] = _clamp_rotations(local[chain], max_angle[chain])
        if np.abs(step).max() < tolerance:
            break
    return angles_of(local)


def _damped_step(jac: np.ndarray, error: np.ndarray, damping: float) -> np.ndarray:
    return (jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(len(jac)), error)).reshape(-1, 3)


def _beyond_limit(rotations: np.ndarray, step: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Joints already at their limit that the step would turn further."""
    now = axis_angle(rotations)[:, 3]
    return (now >= limit - tol.parallel) & (axis_angle(rotations @ euler_zyx(step))[:, 3] > now)


def _clamp_rotations(rotations: np.ndarray, limit: np.ndarray) -> np.ndarray:
    rows = axis_angle(rotations)
    over = rows[:, 3] > limit
    for i in np.flatnonzero(over):
        rotations[i] = rotation_of(np.r_[rows[i, :3], limit[i]])
    return rotations


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    row = axis_angle(rotation)
    return row[..., :3] * row[..., 3:]


def twist_angle(rotation: np.ndarray, axis: np.ndarray) -> float:
    """The angle (radians) of the rotation's twist about unit axis: with R = T S, T about the axis
    by this angle and S about an axis square to it (the swing-twist split)."""
    row = axis_angle(rotation)
    half = row[3] / 2
    return float(2 * np.arctan2(np.sin(half) * (row[:3] @ axis), np.cos(half)))
