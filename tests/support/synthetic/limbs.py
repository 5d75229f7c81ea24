"""The left limbs of the rest mesh: thigh, shin, foot and toe; collar, upper arm and forearm;
a hand of five fingers or a mitten. The right ones are their mirror images."""

from __future__ import annotations

import numpy as np

from converter.geometry import unit

from .junctions import junction
from .names import FINGERS, PHALANGES
from .rings import Ring, slerp_dir
from .skeleton import X, Y, Z, RestFigure
from .sweeps import Cap, Station, bone_tube, interp_stations, seam_ring, sweep
from .torso import COLLAR_SEAM, SHOULDER_SEAM, THIGH_SEAM, Girdles

# radius keys (s along the bone, radii): leg rings have f1 = front, f2 = t x f1 = medial;
# arm rings f1 = up (+Y), f2 = t x f1 = front (+Z), radii (up, down, front, back)
KNEE, ANKLE = (0.032, 0.032, 0.031, 0.031), (0.021, 0.021, 0.019, 0.019)
THIGH_KEYS = ((0, THIGH_SEAM), (0.10, (0.057, 0.060, 0.047, 0.055)), (0.30, (0.052, 0.052, 0.045, 0.050)),
              (0.60, (0.045, 0.044, 0.040, 0.042)), (0.85, (0.037, 0.035, 0.034, 0.034)), (1, KNEE))
SHIN_KEYS = ((0, KNEE), (0.12, (0.032, 0.036, 0.031, 0.030)), (0.30, (0.027, 0.042, 0.033, 0.032)),
             (0.55, (0.024, 0.031, 0.026, 0.025)), (0.82, (0.020, 0.021, 0.020, 0.019)), (1, ANKLE))
LEG_STATIONS = 6  # stations along the thigh and along the shin
THIGH_TURN = 0.35  # fraction of the thigh over which its oblique seam straightens
# foot: a bent tube ankle -> heel corner -> ball, shape frame f1 = lateral (+X), f2 = t x X
# (dorsal side): (offset from the ankle in x, height, z), normal, radii (lateral, medial,
# dorsal, plantar), exponent
FOOT_STATIONS = (((0.0, 0.033, -0.004), (0, -0.85, 0.5), (0.021, 0.022, 0.023, 0.033), 2.3),
                 ((0.0008, 0.027, 0.016), (0, -0.45, 1.0), (0.023, 0.025, 0.021, 0.028), 2.5),
                 ((0.002, 0.021, 0.040), (0, -0.22, 1.0), (0.025, 0.027, 0.017, 0.021), 2.6),
                 ((0.003, 0.017, 0.064), (0, -0.12, 1.0), (0.027, 0.028, 0.013, 0.016), 2.6))
BALL = (0.028, 0.028, 0.0118, 0.0118)  # radii of the toe's seam ring
TOE_STATIONS = (((-0.001, -0.001, 0.012), (0.026, 0.027, 0.0105, 0.0110)),  # offset from the toe joint, radii
                ((-0.002, -0.0015, 0.020), (0.023, 0.025, 0.0090, 0.0100)))
TOE_EXPONENT = 2.6  # super-ellipse exponent of the ball and toe rings
TOE_CAP = Cap(0.010, 3)
WRIST = (0.0108, 0.0108, 0.0168, 0.0168)
COLLAR_KEYS = ((0, COLLAR_SEAM), (0.5, (0.036, 0.036, 0.033, 0.033)), (1, SHOULDER_SEAM))
UPPER_ARM_KEYS = ((0, SHOULDER_SEAM), (0.12, (0.033, 0.030, 0.032, 0.031)), (0.35, (0.028, 0.027, 0.029, 0.027)),
                  (0.60, (0.025, 0.027, 0.026, 0.025)), (0.85, (0.022, 0.023, 0.023, 0.022)),
                  (1, (0.021, 0.021, 0.022, 0.022)))
FOREARM_KEYS = ((0, (0.021, 0.021, 0.022, 0.022)), (0.2, (0.023, 0.022, 0.026, 0.025)),
                (0.5, (0.019, 0.018, 0.023, 0.022)), (0.85, (0.0125, 0.0125, 0.0180, 0.0175)), (1, WRIST))
# mitten (no fingers): stations at fractions of its length, radii; its length and exponent
MITTEN_STATIONS = ((0.15, (0.0125, 0.0110, 0.0200, 0.0190)), (0.40, (0.0120, 0.0100, 0.0235, 0.0215)),
                   (0.62, (0.0085, 0.0080, 0.0225, 0.0205)), (0.82, (0.0068, 0.0063, 0.0200, 0.0180)))
MITTEN_LENGTH, MITTEN_EXPONENT, MITTEN_CAP = 0.108, 2.4, 0.14  # length per arm factor; cap per length
THUMB_UP = (0.0, 1.0, -0.35)  # the thumb rings' shape direction (the other fingers': +Y)
TAPER = (1.0, 0.88, 0.78, 0.70)  # finger radius at each joint, knuckle to tip, per radius
THUMB_TAPER = (1.0, 0.84, 0.78, 0.70)
FLAT, WIDE = 0.95, 1.08  # a finger ring's radii up/down and sideways, per radius
PAD = (0.0004, 0.0007)  # the palmar pad's bulge above and below, at mid-phalanx
PHALANX_STATIONS = (0.33, 0.67)  # stations along a phalanx
FINGER_BLEND = 0.3  # blend distance at a finger joint, per phalanx length
FINGERTIP = 0.75  # the fingertip's dome length, per radius


def leg(rest: RestFigure, seams: Girdles) -> None:
    """Make the left thigh, shin, foot and toe."""
    b, J = rest.b, rest.joints
    j0, j1, j2 = J["lThigh"], J["lShin"], J["lFoot"]
    dth, dsh = unit(j1 - j0), unit(j2 - j1)
    knee_n = unit(dth + dsh)
    stations = interp_stations(j0, j1, seams.thigh_normal, knee_n, Z, rest.keys(THIGH_KEYS), LEG_STATIONS)
    for k, station in enumerate(stations):  # the oblique seam straightens quickly
        s = (k + 1) / (LEG_STATIONS + 1)
        if s < 0.5:
            station.t = slerp_dir(seams.thigh_normal, dth, min(1.0, s / THIGH_TURN))
        else:
            station.t = slerp_dir(dth, knee_n, (s - 0.5) / 0.5 * 0.5)
        station.c = j0 + (j1 - j0) * s
    knee = sweep(b, "lThigh", seams.thigh, stations, end=Station(j1, knee_n, Z, rest.radii(*KNEE)),
                 parent="hip", j_part=j0, child="lShin", j_child=j1, blend=(0.05, 0.04))
    ankle = bone_tube(b, "lShin", knee, (j1, j2), (knee_n, unit(dsh + Y * -1)), Z, rest.keys(SHIN_KEYS),
                      LEG_STATIONS, "lThigh", "lFoot", (0.04, 0.03))
    _foot(rest, ankle)


def _sole(pts):
    """Points kept above the floor: a flat sole."""
    out = pts.copy()
    out[:, 1] = np.maximum(out[:, 1], 0.0)
    return out


def _foot(rest: RestFigure, ankle: Ring) -> None:
    """Make the left foot, from the ankle's seam ring to the ball, and the toe."""
    b, j2, j3 = rest.b, rest.joints["lFoot"], rest.joints["lToe"]
    stations = [Station(np.array([j2[0] + dx, y, z]), unit(np.array(normal)), X, rest.radii(*radii), expo)
                for (dx, y, z), normal, radii, expo in FOOT_STATIONS]
    ball = sweep(b, "lFoot", ankle, stations, end=Station(j3, Z, X, rest.radii(*BALL), TOE_EXPONENT),
                 parent="lShin", j_part=j2, child="lToe", j_child=j3, blend=(0.03, 0.015), deform=_sole)
    stations = [Station(j3 + np.array(offset), Z, X, rest.radii(*radii), TOE_EXPONENT)
                for offset, radii in TOE_STATIONS]
    sweep(b, "lToe", ball, stations, cap=TOE_CAP, parent="lFoot", j_part=j3, blend=(0.012, 0), deform=_sole)


def arm(rest: RestFigure, seams: Girdles) -> Ring:
    """Make the left collar (if any), upper arm and forearm; returns the wrist's seam ring."""
    b, J = rest.b, rest.joints
    jsh, jel, jwr = J["lShldr"], J["lForeArm"], J["lHand"]
    darm, dfa = unit(jel - jsh), unit(jwr - jel)
    el_n = unit(darm + dfa)
    if rest.collars:
        jc = J["lCollar"]
        sh_n = unit(unit(jsh - jc) + darm)
        shoulder = bone_tube(b, "lCollar", seams.shoulder, (jc, jsh), (seams.shoulder_normal, sh_n), Y,
                             rest.keys(COLLAR_KEYS), 2, "chest", "lShldr", (0.02, 0.02))
        sh_parent = "lCollar"
    else:
        shoulder, sh_n, sh_parent = seams.shoulder, X, "chest"
    elbow = bone_tube(b, "lShldr", shoulder, (jsh, jel), (sh_n, el_n), Y, rest.keys(UPPER_ARM_KEYS), 6,
                      sh_parent, "lForeArm", (0.035, 0.03))
    return bone_tube(b, "lForeArm", elbow, (jel, jwr), (el_n, dfa), Y, rest.keys(FOREARM_KEYS), 5,
                     "lShldr", "lHand", (0.03, 0.02))


def mitten(rest: RestFigure, wrist: Ring) -> None:
    """Make the left hand as a mitten: a flat palm with the fingers together, closed at the tip."""
    jwr = rest.joints["lHand"]
    length = MITTEN_LENGTH * rest.armf
    stations = [Station(jwr + X * length * s, X, Y, rest.radii(*radii), MITTEN_EXPONENT)
                for s, radii in MITTEN_STATIONS]
    sweep(rest.b, "lHand", wrist, stations, cap=Cap(MITTEN_CAP * length, 3), parent="lForeArm",
          j_part=jwr, blend=(0.02, 0))


def _finger_up(finger):
    """The shape direction of a finger's rings."""
    return unit(np.array(THUMB_UP)) if finger == "Thumb" else Y


def _finger_radii(rest: RestFigure, r):
    """A finger ring's radii for radius r: a little flattened."""
    return rest.radii(r * FLAT, r * FLAT, r * WIDE, r * WIDE)


def hand(rest: RestFigure, wrist: Ring) -> None:
    """Make the left hand, from the wrist to the five fingers' seam rings, and the fingers."""
    b = rest.b
    rings = {}
    for finger in FINGERS:
        pts, dirs, r = rest.chains[finger]
        up = _finger_up(finger)
        rings[finger] = seam_ring(b, pts[0], dirs[0], up, up, _finger_radii(rest, r), rest.finger_ring,
                                  "lHand", f"l{finger}1")
    junction(b, "lHand", wrist, "lHand", "lForeArm", [rings[f] for f in FINGERS],
             [f"l{f}1" for f in FINGERS], -Z, 1, stations=(), n_loft=4, alpha=(0.35, 0.35),
             start_blend=0.0, ridge_drop=None)
    for finger in FINGERS:
        _finger(rest, finger, rings[finger])


def _finger(rest: RestFigure, finger: str, ring: Ring) -> None:
    """Make a finger's three phalanges from its seam ring, the last one capped."""
    pts, dirs, r = rest.chains[finger]
    names = [f"l{finger}{k}" for k in PHALANGES]
    up = _finger_up(finger)
    taper = THUMB_TAPER if finger == "Thumb" else TAPER
    prev = ring
    for k in range(3):
        a, c = pts[k], pts[k + 1]
        blend = FINGER_BLEND * np.linalg.norm(c - a)
        nxt = unit(dirs[k] + dirs[k + 1]) if k < 2 else dirs[k]
        prv = unit(dirs[k - 1] + dirs[k]) if k else dirs[0]
        mid = _phalanx_stations(rest, a, c, (prv, nxt), up, (r * taper[k], r * taper[k + 1]))
        if k < 2:
            prev = sweep(rest.b, names[k], prev, mid, end=Station(c, nxt, up, _finger_radii(rest, r * taper[k + 1])),
                         parent="lHand" if k == 0 else names[k - 1], j_part=a,
                         child=names[k + 1], j_child=c, blend=(blend, blend))
        else:
            tip = Station(c, dirs[k], up, _finger_radii(rest, r * taper[k + 1]))
            sweep(rest.b, names[k], prev, mid + [tip], cap=Cap(r * FINGERTIP, 2), parent=names[k - 1],
                  j_part=a, blend=(blend, 0))


def _phalanx_stations(rest: RestFigure, a, c, normals, up, radii):
    """Stations inside the phalanx a-c, tapering between the two radii, with a slight pad on the
    palmar side."""
    out = []
    for s in PHALANX_STATIONS:
        rr = radii[0] * (1 - s) + radii[1] * s
        bump = np.sin(np.pi * s)
        out.append(Station(a + (c - a) * s, slerp_dir(normals[0], normals[1], s), up,
                           rest.radii(rr * FLAT + PAD[0] * bump, rr * FLAT + PAD[1] * bump, rr * WIDE, rr * WIDE)))
    return out
