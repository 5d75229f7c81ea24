"""The rest mesh of a synthetic figure: a T-pose in units of the stature, left side built and
mirrored to the right."""

from __future__ import annotations

import numpy as np

from . import limbs, torso
from .builder import Builder
from .names import is_left, parts_present
from .skeleton import GIRTH_SPREAD, RestFigure, variation, skeleton


def build_rest(segments, collars, fingers, eyes, rng):
    """Rest T-pose mesh in units of stature. Returns builder, joints, present parts."""
    present = parts_present(collars, fingers, eyes)
    joints, chains, armf = skeleton(rng)
    rest = RestFigure(Builder(present), joints, chains, armf, variation(rng, GIRTH_SPREAD),
                      segments, collars, fingers, eyes)
    seams = torso.girdles(rest)
    chest_ring = torso.hips_and_belly(rest, seams)
    neck_ring, n_neck = torso.chest(rest, chest_ring, seams)
    torso.head(rest, neck_ring, n_neck)
    if eyes:
        torso.eye(rest)
    limbs.leg(rest, seams)
    wrist = limbs.arm(rest, seams)
    if fingers:
        limbs.hand(rest, wrist)
    else:
        limbs.mitten(rest, wrist)
    return rest.b, _mirror(rest, seams, present), present


def _mirror(rest, seams, present):
    """Mirror the left parts to the right, the seam rings onto their twins; returns the joints
    of the present parts, right ones included."""
    rest.b.mirror([p for p in present if is_left(p)], seams.twins)
    J = rest.joints
    for p in list(J):
        if is_left(p):
            J["r" + p[1:]] = J[p] * np.array([-1.0, 1.0, 1.0])
    return {p: J[p] for p in present}
