"""The rest (T-pose) skeleton of a synthetic figure, in units of the stature, and what the
builders of its rest mesh share.

Joints follow adult proportions (fractions of the stature H): hip joint 0.53, knee 0.29, ankle
0.046, hip/waist 0.57, chest 0.66, neck 0.85, head 0.91, shoulder 0.80, upper arm 0.186,
forearm 0.146, hand about 0.11.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from converter.geometry import unit

from .builder import Builder
from .rings import rotation_about

X = np.array([1.0, 0.0, 0.0])  # the figure's left
Y = np.array([0.0, 1.0, 0.0])  # up
Z = np.array([0.0, 0.0, 1.0])  # forward

# spread (standard deviation, fraction of the size) of each seeded variation
LEG_SPREAD, ARM_SPREAD, SHOULDER_SPREAD, HIP_SPREAD, TORSO_SPREAD = 0.012, 0.015, 0.02, 0.02, 0.01
GIRTH_SPREAD = 0.03

# fingers of the left hand, palm down, fingers along +X, thumb towards +Z: knuckle offset from
# the wrist, sideways spread, phalanx lengths, radius
FINGER_BONES = {
    "Index": ((0.0575, -0.0010, 0.0172), 0.06, (0.0215, 0.0125, 0.0105), 0.0048),
    "Mid": ((0.0595, 0.0000, 0.0058), 0.00, (0.0230, 0.0140, 0.0110), 0.0050),
    "Ring": ((0.0575, -0.0008, -0.0056), -0.05, (0.0220, 0.0135, 0.0108), 0.0047),
    "Pinky": ((0.0530, -0.0018, -0.0163), -0.11, (0.0175, 0.0105, 0.0098), 0.0041),
}
FINGER_DROOP = -0.02  # downward slant of a finger's direction
FINGER_FLEXION = -0.09  # bend of each further phalanx about Z, radians
THUMB_BASE = (0.0130, -0.0065, 0.0125)  # thumb's base (CMC) offset from the wrist
THUMB_DIRECTIONS = ((0.72, -0.42, 0.55), (0.84, -0.33, 0.43), (0.91, -0.25, 0.33))  # per phalanx
THUMB_LENGTHS = (0.0220, 0.0165, 0.0140)  # phalanx lengths
THUMB_RADIUS = 0.0074


def variation(rng, spread):
    """A factor near 1: 1 exactly without rng, else drawn with the given spread."""
    return 1.0 + (spread * rng.standard_normal() if rng is not None else 0.0)


def skeleton(rng):
    """Rest (T-pose) joints of the left side and the midline, in units of stature, each
    finger's (joints, directions, radius), and the arms' length factor."""
    legf, armf, shf, hipf, torf = (variation(rng, s) for s in
                                   (LEG_SPREAD, ARM_SPREAD, SHOULDER_SPREAD, HIP_SPREAD, TORSO_SPREAD))
    J = {}
    hipy = 0.528 * legf
    J["hip"] = np.array([0.0, 0.568, -0.004])
    J["waist"] = J["hip"].copy()
    J["abdomen"] = np.array([0.0, 0.568 + 0.044 * torf, -0.002])
    J["chest"] = np.array([0.0, 0.568 + 0.096 * torf, -0.002])
    J["neck"] = np.array([0.0, 0.850, -0.014])
    J["head"] = np.array([0.0, 0.907, -0.006])
    J["lEye"] = np.array([0.0185, 0.942, 0.040])
    J["lCollar"] = np.array([0.054 * shf, 0.807, -0.010])
    J["lShldr"] = np.array([0.106 * shf, 0.803, -0.012])
    J["lForeArm"] = J["lShldr"] + np.array([0.186 * armf, 0.0, -0.004])
    J["lHand"] = J["lForeArm"] + np.array([0.146 * armf, 0.0, 0.006])
    J["lThigh"] = np.array([0.052 * hipf, hipy, 0.002])
    J["lShin"] = np.array([0.050 * hipf, hipy - 0.241 * legf, 0.006])
    J["lFoot"] = np.array([0.049 * hipf, 0.046, -0.010])
    J["lToe"] = np.array([0.053 * hipf, 0.0135, 0.088])
    chains = _finger_chains(J["lHand"], armf)
    for finger, (pts, _, _) in chains.items():
        for k in range(3):
            J[f"l{finger}{k + 1}"] = pts[k]
    return J, chains, armf


def _finger_chains(wrist, armf):
    """Each finger's four joints (knuckle to tip), three phalanx directions and radius."""
    chains = {}
    for finger, (offset, spread, lengths, radius) in FINGER_BONES.items():
        d = unit(np.array([1.0, FINGER_DROOP, spread]))
        p = wrist + np.array(offset)
        pts, dirs = [p], []
        for k, length in enumerate(lengths):
            dk = rotation_about(Z, FINGER_FLEXION * (k + 1)).apply(d)   # gentle natural flexion
            dirs.append(dk)
            p = p + dk * length * armf
            pts.append(p)
        chains[finger] = (pts, dirs, radius)
    dirs = [unit(np.array(d)) for d in THUMB_DIRECTIONS]
    pts = [wrist + np.array(THUMB_BASE)]
    for dk, length in zip(dirs, THUMB_LENGTHS):
        pts.append(pts[-1] + dk * length * armf)
    chains["Thumb"] = (pts, dirs, THUMB_RADIUS)
    return chains


@dataclass
class RestFigure:
    """What the builders of the rest mesh share: the mesh so far, the joints, the finger
    chains, the arms' length factor and girth factor, the limb ring size and the options."""
    b: Builder
    joints: dict
    chains: dict
    armf: float
    girth: float
    segments: int
    collars: bool
    fingers: bool
    eyes: bool

    def radii(self, *r):
        """Ring radii scaled by the figure's girth."""
        return tuple(np.asarray(r, float) * self.girth)

    def keys(self, table):
        """A radius key table (s, radii) scaled by the figure's girth."""
        return [(s, self.radii(*r)) for s, r in table]

    @property
    def torso_ring(self):
        """Vertices around the torso."""
        return 2 * self.segments

    @property
    def head_ring(self):
        """Vertices around the head."""
        return 2 * self.segments

    @property
    def finger_ring(self):
        """Vertices around a finger."""
        return max(6, (self.segments // 2) // 2 * 2)
