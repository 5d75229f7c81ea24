"""The midline of the rest mesh: the seam rings of the hips and shoulders, the hip, waist,
abdomen and chest, the neck, the head with its face, and the eyes."""

from __future__ import annotations

from functools import partial
from typing import NamedTuple

import numpy as np

from converter.constants import tol
from converter.geometry import unit

from .junctions import junction
from .names import mirror_name
from .rings import Ring, fan, quad_band, ring_phases
from .skeleton import X, Y, Z, RestFigure
from .sweeps import SEAM_WEIGHT, Cap, Station, bone_tube, seam_ring, sweep

MIRROR = np.array([[-1, 1, 1]])  # x -> -x, for a row of points
THIGH_NORMAL = (0.62, -1.0, 0.42)  # oblique thigh seam: groin crease in front, gluteal fold behind
THIGH_SEAM = (0.058, 0.058, 0.052, 0.052)  # radii of the thigh's seam ring
COLLAR_TILT = 22  # the collar seam's normal above the horizontal, degrees
COLLAR_SEAM = (0.039, 0.039, 0.034, 0.034)  # radii of the collar's seam ring
SHOULDER_SEAM = (0.031, 0.031, 0.030, 0.030)  # radii of the shoulder's seam ring
WAIST, ABDOMEN, CHEST = (0.059, 0.059, 0.088, 0.088), (0.056, 0.056, 0.076, 0.076), (0.060, 0.060, 0.082, 0.082)
WAIST_MID, ABDOMEN_MID = (0.059, 0.053, 0.080), (0.059, 0.055, 0.078)  # (front, back, lateral) mid-bone
# chest stations above the chest joint: (height, front, back, lateral radius)
CHEST_STATIONS = ((0.026, 0.066, 0.062, 0.088), (0.052, 0.071, 0.064, 0.093),
                  (0.078, 0.072, 0.065, 0.095), (0.100, 0.067, 0.063, 0.093))
NECK_TILT, HEAD_TILT = 20, 33  # the neck and head seams' normals forward of vertical, degrees
NECK_KEYS = ((0, (0.037, 0.037, 0.035, 0.035)), (0.5, (0.033, 0.034, 0.031, 0.031)),
             (1, (0.033, 0.033, 0.030, 0.030)))
# head stations in the sagittal plane: (front y, front z, back y, back z, lateral radius);
# the ring is the ellipse through the front and back points; chin to forehead
HEAD_STATIONS = ((0.879, 0.042, 0.930, -0.046, 0.036), (0.891, 0.049, 0.935, -0.053, 0.040),
                 (0.903, 0.050, 0.939, -0.058, 0.043), (0.915, 0.049, 0.943, -0.061, 0.045),
                 (0.927, 0.049, 0.947, -0.063, 0.046), (0.938, 0.050, 0.951, -0.064, 0.047),
                 (0.950, 0.053, 0.957, -0.064, 0.047), (0.962, 0.051, 0.964, -0.062, 0.047),
                 (0.973, 0.047, 0.971, -0.058, 0.045))
SKULL_CAP = Cap(0.028, 5)  # the dome over the forehead
EYE_RADIUS = 0.0068  # in units of stature
EYE_SOCKET = 0.012  # head vertices this near the eye's axis make its socket
EYE_SINK = 0.9  # the eye's centre sits this many radii behind the socket surface


class Girdles(NamedTuple):
    """The left seam rings of the thigh and of the shoulder girdle (collar, or shoulder without
    collars), their right twins, the left rings' normals, and each left seam vertex's twin."""
    thigh: Ring
    thigh_twin: Ring
    shoulder: Ring
    shoulder_twin: Ring
    thigh_normal: np.ndarray
    shoulder_normal: np.ndarray
    twins: dict


def girdles(rest: RestFigure) -> Girdles:
    """Make the seam rings where the legs meet the hip and the arms meet the chest."""
    b, J, M = rest.b, rest.joints, rest.segments
    n_thigh = unit(np.array(THIGH_NORMAL))
    lthigh = seam_ring(b, J["lThigh"], n_thigh, Z, Z, rest.radii(*THIGH_SEAM), M, "hip", "lThigh")
    rthigh_ids = b.add(MIRROR * b.pos(lthigh.ids), "hip", "rThigh", "rThigh", SEAM_WEIGHT)
    shoulder_part = "lCollar" if rest.collars else "lShldr"
    if rest.collars:
        n_col = unit(np.array([np.cos(np.radians(COLLAR_TILT)), np.sin(np.radians(COLLAR_TILT)), 0.0]))
        lcol = seam_ring(b, J["lCollar"], n_col, Y, Y, rest.radii(*COLLAR_SEAM), M, "chest", "lCollar")
    else:
        n_col = X
        lcol = seam_ring(b, J["lShldr"], X, Y, Y, rest.radii(*SHOULDER_SEAM), M, "chest", "lShldr")
    twin = mirror_name(shoulder_part)
    rcol_ids = b.add(MIRROR * b.pos(lcol.ids), "chest", twin, twin, SEAM_WEIGHT)
    twins = {int(a): int(c) for a, c in zip(lthigh.ids, rthigh_ids)}
    twins.update({int(a): int(c) for a, c in zip(lcol.ids, rcol_ids)})
    return Girdles(lthigh, lthigh.mirrored(rthigh_ids), lcol, lcol.mirrored(rcol_ids), n_thigh, n_col, twins)


def _outward(pts, centre):
    """Unit directions from the vertical axis through ``centre`` out to each point."""
    rel = pts - centre
    rel[:, 1] = 0
    return rel / np.maximum(np.linalg.norm(rel, axis=1, keepdims=True), tol.parallel)


def _hip_bulge(s, pts, E, L, hip_z, girth):
    """Buttocks and belly: the hip's loft pushed outwards in the middle."""
    dirn = _outward(pts, np.array([0.0, pts[:, 1].mean(), hip_z]))
    back = np.clip(-dirn[:, 2], 0, None) ** 1.5
    amp = np.sin(np.pi * s) * (0.016 * back + 0.002)
    return pts + dirn * amp[:, None] * girth


def _chest_bulge(s, pts, E, L, girth):
    """The chest's loft pushed outwards in the middle, most at the back."""
    dirn = _outward(pts, np.array([0.0, 0.0, -0.004]))
    amp = np.sin(np.pi * s) ** 1.5 * (0.004 + 0.006 * np.clip(-dirn[:, 2], 0, None))
    return pts + dirn * amp[:, None] * girth


def hips_and_belly(rest: RestFigure, seams: Girdles) -> Ring:
    """Make the hip (waist ring down to both thighs), the waist and the abdomen; returns the
    chest's seam ring."""
    b, J, MT = rest.b, rest.joints, rest.torso_ring
    r_waist, r_abd, r_chest = rest.radii(*WAIST), rest.radii(*ABDOMEN), rest.radii(*CHEST)
    waist_ring = seam_ring(b, J["waist"], Y, Z, Z, r_waist, MT, "hip", "waist")
    junction(b, "hip", waist_ring.reversed(), "waist", "waist", [seams.thigh_twin, seams.thigh],
             ["rThigh", "lThigh"], X, 2, stations=(), n_loft=4, alpha=(0.5, 0.7),
             shape=partial(_hip_bulge, hip_z=J["hip"][2], girth=rest.girth),
             ridge_drop=lambda ks: 0.014 * np.sin(np.pi * ks))
    # f1 = front, f2 = left; radii front, back, left, right
    front, back, lateral = WAIST_MID
    keys = [(0, r_waist), (0.5, rest.radii(front, back, lateral, lateral)), (1, r_abd)]
    abd_ring = bone_tube(b, "waist", waist_ring, (J["waist"], J["abdomen"]), (Y, Y), Z, keys, 2,
                         "hip", "abdomen", (0.02, 0.02), m=MT)
    front, back, lateral = ABDOMEN_MID
    keys = [(0, r_abd), (0.5, rest.radii(front, back, lateral, lateral)), (1, r_chest)]
    return bone_tube(b, "abdomen", abd_ring, (J["abdomen"], J["chest"]), (Y, Y), Z, keys, 2,
                     "waist", "chest", (0.025, 0.025), m=MT)


def chest(rest: RestFigure, chest_ring: Ring, seams: Girdles) -> tuple[Ring, np.ndarray]:
    """Make the chest, from its seam ring to the shoulders and the neck; returns the neck's seam
    ring and its normal."""
    b, J = rest.b, rest.joints
    n_neck = unit(np.array([0.0, np.cos(np.radians(NECK_TILT)), np.sin(np.radians(NECK_TILT))]))
    neck_ring = seam_ring(b, J["neck"], n_neck, Z, Z, rest.radii(*NECK_KEYS[0][1]), rest.segments,
                          "chest", "neck")
    cy = J["chest"][1]
    stations = [Station(np.array([0.0, cy + dy, -0.003]), Y, Z, rest.radii(front, back, lateral, lateral), 2.2)
                for dy, front, back, lateral in CHEST_STATIONS]
    shoulder_part = "lCollar" if rest.collars else "lShldr"
    junction(b, "chest", chest_ring, "chest", "abdomen", [seams.shoulder, neck_ring, seams.shoulder_twin],
             [shoulder_part, "neck", mirror_name(shoulder_part)], -X, 2 if rest.collars else 3,
             stations=stations, n_loft=4, alpha=(0.5, 0.5),
             shape=partial(_chest_bulge, girth=rest.girth), start_blend=0.03)
    return neck_ring, n_neck


def _face(pts, head_joint, eye_x, eye_y):
    """The head's rings given a nose, eye sockets, brow, mouth and ears."""
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2] - head_joint[2]
    front = np.clip(z / 0.04, 0, 1)
    out = pts.copy()
    # nose (tip + bridge)
    out[:, 2] += front * (0.016 * np.exp(-(x / 0.0085) ** 2 - ((y - 0.925) / 0.009) ** 2)
                          + 0.006 * np.exp(-(x / 0.007) ** 2 - ((y - 0.939) / 0.010) ** 2))
    # eye sockets, brow, mouth
    for sx in (-1, 1):
        out[:, 2] -= front * 0.0075 * np.exp(-((x - sx * eye_x) / 0.011) ** 2 - ((y - eye_y) / 0.0085) ** 2)
    out[:, 2] += front * 0.003 * np.exp(-((y - 0.952) / 0.005) ** 2 - (x / 0.03) ** 2)
    out[:, 2] -= front * 0.0025 * np.exp(-((y - 0.910) / 0.004) ** 2 - (x / 0.014) ** 2)
    # ears
    side = np.clip((np.abs(x) - 0.030) / 0.012, 0, 1)
    out[:, 0] += np.sign(x) * side * 0.009 * np.exp(-((y - 0.936) / 0.013) ** 2 - ((z + 0.008) / 0.010) ** 2)
    return out


def head(rest: RestFigure, neck_ring: Ring, n_neck: np.ndarray) -> None:
    """Make the neck and the head, capped over the forehead."""
    b, J = rest.b, rest.joints
    n_head = unit(np.array([0.0, np.cos(np.radians(HEAD_TILT)), np.sin(np.radians(HEAD_TILT))]))
    head_ring = bone_tube(b, "neck", neck_ring, (J["neck"], J["head"]), (n_neck, n_head), Z,
                          rest.keys(NECK_KEYS), 2, "chest", "head", (0.02, 0.02))
    stations = []
    for fy, fz, by, bz, lat in HEAD_STATIONS:
        front, back = np.array([0.0, fy, fz]), np.array([0.0, by, bz])
        d = front - back
        half = 0.5 * np.linalg.norm(d)
        stations.append(Station(0.5 * (front + back), unit(np.array([0.0, d[2], -d[1]])), Z,
                                rest.radii(half, half, lat, lat), 2.1, rest.head_ring))
    face = partial(_face, head_joint=J["head"], eye_x=J["lEye"][0], eye_y=J["lEye"][1])
    sweep(b, "head", head_ring, stations, cap=SKULL_CAP, parent="neck", j_part=J["head"],
          blend=(0.02, 0), deform=face)


def eye(rest: RestFigure) -> None:
    """Make the left eye, a sphere whose front just reaches the socket's surface (moving its
    joint there)."""
    b, J = rest.b, rest.joints
    head_joint, (eye_x, eye_y) = J["head"], J["lEye"][:2]
    used = np.concatenate([f.ravel() for f in b.faces["head"]])
    HP = b.positions()[np.unique(used)]
    near = HP[(HP[:, 2] > head_joint[2]) & (np.hypot(HP[:, 0] - eye_x, HP[:, 1] - eye_y) < EYE_SOCKET)]
    surface = np.median(near[:, 2]) if len(near) else J["lEye"][2] + 0.008
    radius = EYE_RADIUS * rest.girth
    J["lEye"] = np.array([eye_x, eye_y, surface - radius * EYE_SINK])
    M = rest.segments
    _sphere(b, "lEye", J["lEye"], radius, max(8, M // 2 * 2), max(4, M // 4 + 2))


def _sphere(b, part, centre, radius, around, rows):
    """A closed UV sphere of ``part``: ``around`` vertices per latitude, ``rows`` bands from
    pole to pole, faces outwards."""
    th = np.pi * np.arange(1, rows) / rows
    ph = ring_phases(around)
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    sph = np.stack([np.sin(TH) * np.cos(PH), np.cos(TH), np.sin(TH) * np.sin(PH)], -1).reshape(-1, 3)
    pts = np.vstack([sph, [[0, 1, 0], [0, -1, 0]]]) * radius + centre
    uv = np.stack([np.concatenate([(PH / (2 * np.pi)).ravel(), [0.5, 0.5]]),
                   np.concatenate([(1 - TH / np.pi).ravel(), [1.0, 0.0]])], 1)
    ids = b.add(pts, part, uv=uv)
    # rows go from top to bottom; ring order about +Y is -phi, so reverse
    grid = ids[: (rows - 1) * around].reshape(rows - 1, around)[:, ::-1]
    top, bottom = ids[-2], ids[-1]
    b.face(part, np.concatenate([quad_band(grid[i + 1], grid[i]) for i in range(rows - 2)]))
    b.face(part, fan(grid[0], top))
    k = np.arange(around)
    last = grid[-1]
    b.face(part, np.stack([last[(k + 1) % around], last[k], np.full(around, bottom)], 1))
