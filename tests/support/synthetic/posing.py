"""Posing a synthetic figure: named postures, forward kinematics of the joints, and each vertex
moved with its part, blended towards its neighbour's rotation near a joint."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from converter.geometry import unit

from .names import present_parent

POSE_NAMES = ("rest", "arms_raised", "seated", "mid_stride", "sample_posed")


def _forward_kinematics(joints, present, rotvecs):
    """World rotations and translations of each part for FK rotations."""
    Wr, Tr = {}, {}
    for p in present:  # PART_ORDER is topological
        q = present_parent(p, present)
        R_ = Rotation.from_rotvec(np.asarray(rotvecs.get(p, (0, 0, 0)), float))
        j = joints[p]
        if q is None:
            Wr[p] = R_
            Tr[p] = j - R_.apply(j)
        else:
            Wr[p] = Wr[q] * R_
            Tr[p] = Wr[q].apply(j - R_.apply(j)) + Tr[q]
    return Wr, Tr


def _sample_posed(a):
    """The posed sample's posture: right arm raised forward, left knee bent, head turned a little."""
    down = unit(np.array([-np.cos(a), -np.sin(a), 0.0]))
    fwd = unit(np.array([-0.12, 0.30, 0.95]))
    ax = np.cross(down, fwd)
    ang = np.arccos(np.clip(down @ fwd, -1, 1))
    return {"rShldr": tuple(unit(ax) * ang), "rForeArm": (-0.25, 0.0, 0.0),
            "lShldr": (0.15, 0, 0.10), "lForeArm": (-0.35, 0, 0),
            "lThigh": (-0.55, -0.06, 0), "lShin": (1.05, 0, 0), "lFoot": (0.25, 0, 0),
            "neck": (0.05, 0.12, 0), "head": (0.06, 0.35, 0.04),
            "chest": (0, -0.05, 0.03)}


def preset_pose(name, arms="A"):
    """Named postures (rotation vectors, world frame of the rest pose)."""
    a = np.pi / 4 if arms == "A" else 0.0
    if name in (None, "rest"):
        return {}
    if name == "arms_raised":
        return {"lCollar": (0, 0, 0.20), "rCollar": (0, 0, -0.20),
                "lShldr": (0, 0, a + 1.05), "rShldr": (0, 0, -(a + 1.05)),
                "lForeArm": (0, 0, 0.15), "rForeArm": (0, 0, -0.15)}
    if name == "seated":
        return {"lThigh": (-np.pi / 2, -0.10, 0), "rThigh": (-np.pi / 2, 0.10, 0),
                "lShin": (np.pi / 2, 0, 0), "rShin": (np.pi / 2, 0, 0),
                "abdomen": (0.08, 0, 0), "chest": (0.05, 0, 0),
                "lShldr": (-0.30, 0, -0.35), "rShldr": (-0.30, 0, 0.35),
                "lForeArm": (-1.0, 0.25, 0), "rForeArm": (-1.0, -0.25, 0)}
    if name == "mid_stride":
        return {"lThigh": (-0.42, 0, 0), "lShin": (0.20, 0, 0), "lFoot": (0.10, 0, 0),
                "rThigh": (0.30, 0, 0), "rShin": (0.42, 0, 0), "rFoot": (-0.30, 0, 0),
                "lShldr": (0.35, 0, 0), "rShldr": (-0.40, 0, 0),
                "lForeArm": (-0.20, 0, 0), "rForeArm": (-0.55, 0, 0),
                "abdomen": (0, 0.06, 0), "chest": (0, 0.05, 0), "head": (0, -0.08, 0)}
    if name == "sample_posed":
        return _sample_posed(a)
    raise ValueError(f"unknown pose {name!r}; known: {', '.join(POSE_NAMES)}")


POSES = {n: preset_pose(n, "A") for n in POSE_NAMES[:-1]}


def apply_pose(b, J, present, base, user):
    """Vertex positions and joints after the rest-pose offsets ``base``, then the ``user`` pose."""
    X0 = b.positions()
    tag = b.T[0]
    w = b.W[0]
    names = b.names
    Jr = np.array([J.get(n, np.zeros(3)) for n in names])
    # two FK passes: rest-pose offsets (A arms), then the user pose
    W1, T1 = _forward_kinematics(J, present, base)
    J1 = {p: W1[p].apply(J[p]) + T1[p] for p in present}
    W2, T2 = _forward_kinematics(J1, present, user)
    Q = np.zeros((len(names), 4))
    Q[:, 3] = 1.0
    Tt = np.zeros((len(names), 3))
    for p in present:
        Wc = W2[p] * W1[p]
        Q[names.index(p)] = Wc.as_quat()
        Tt[names.index(p)] = W2[p].apply(T1[p]) + T2[p]
    Wp = Rotation.from_quat(Q[tag[:, 0]])
    Wt = Rotation.from_quat(Q[tag[:, 2]])
    rel = (Wp.inv() * Wt).as_rotvec()
    q = Wp * Rotation.from_rotvec(rel * w[:, None])
    piv = Jr[tag[:, 1]]
    piv_posed = Wp.apply(piv) + Tt[tag[:, 0]]
    Xp = piv_posed + q.apply(X0 - piv)
    Jp = {p: Rotation.from_quat(Q[names.index(p)]).apply(J[p]) + Tt[names.index(p)] for p in present}
    return Xp, Jp
