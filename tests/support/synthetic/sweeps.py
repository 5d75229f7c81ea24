"""Tubes swept along bones: stations (ring key frames) between two joints, the seam rings that
two parts share, and dome caps that close a tube's end."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from converter.geometry import unit

from .rings import Ring, band, fan, perp, quad_band, ring_phases, ring_points, ring_uv, slerp_dir, smooth01

SEAM_WEIGHT = 0.5  # a seam vertex turns half-way between its two parts' rotations
POLE_UV = (0.5, 1.0)  # (u, v) of a cap's pole vertex


@dataclass
class Station:
    """A ring to be made: centre c, normal t, shape direction f1, radii (+f1, -f1, +f2, -f2),
    super-ellipse exponent, and vertex count (None: the tube's own)."""
    c: np.ndarray
    t: np.ndarray
    f1: np.ndarray
    radii: tuple
    expo: float = 2.0
    m: int | None = None


@dataclass(frozen=True)
class Cap:
    """A dome closing a tube: its length beyond the last ring, and the rings it is made of."""
    length: float
    rings: int = 3


def interp_stations(c0, c1, t0, t1, f1, keys, n, expo=2.0, m=None):
    """``n`` stations strictly between s=0 and s=1 of the bone c0-c1.

    keys: list of (s, (ap, am, bp, bm)) radius key frames (PCHIP interpolated); the ring
    normal is slerped from t0 to t1.
    """
    key_s = np.array([k[0] for k in keys])
    key_radii = np.array([k[1] for k in keys], float)
    radii_at = PchipInterpolator(key_s, key_radii, axis=0)
    out = []
    for i in range(1, n + 1):
        s = i / (n + 1)
        c = (1 - s) * np.asarray(c0) + s * np.asarray(c1)
        t = slerp_dir(t0, t1, s)
        out.append(Station(np.asarray(c, float), t, np.asarray(f1, float), tuple(radii_at(s)), expo, m))
    return out


def blend_tags(c, part, j_part, parent, j_child, child, bl_prox, bl_dist):
    """(pivot, target, weight) of a ring at c: near a joint, blending towards the other part's
    rotation, half-way at the joint and none beyond the blend distance."""
    d0 = np.linalg.norm(c - j_part)
    d1 = np.linalg.norm(c - j_child) if j_child is not None else np.inf
    if d0 <= d1 and parent is not None and bl_prox > 0:
        return part, parent, SEAM_WEIGHT * (1.0 - smooth01(d0 / bl_prox))
    if j_child is not None and child is not None and bl_dist > 0:
        return child, child, SEAM_WEIGHT * (1.0 - smooth01(d1 / bl_dist))
    return part, part, 0.0


def sweep(b, part, start, stations, end=None, cap=None, parent=None,
          j_part=None, child=None, j_child=None, blend=(0.0, 0.0), deform=None):
    """Sweep a tube from ring ``start`` through ``stations``; returns the end ring, or None.

    end: Station of the distal seam ring (centrally symmetric radii), created here and returned
    (tags: shared by this part and ``child``). cap: a Cap closing the tube at the last station.
    """
    every = list(stations) + ([end] if end is not None else [])
    last = start
    for i, st in enumerate(every):
        is_end = end is not None and i == len(every) - 1
        t = unit(st.t)
        e1 = perp(last.e1, t)
        m = st.m or len(start.ids)
        phases = ring_phases(m)
        pts = ring_points(st.c, t, e1, st.f1, st.radii, st.expo, phases)
        if deform is not None and not is_end:
            pts = deform(pts)
        if is_end:
            pivot, target, w = child, child, SEAM_WEIGHT
        else:
            pivot, target, w = blend_tags(st.c, part, j_part, parent, j_child, child, blend[0], blend[1])
        ids = b.add(pts, part, pivot=pivot, target=target, w=w, uv=ring_uv(m, (i + 1) / (len(every) + 1)))
        ring = Ring(ids, np.asarray(st.c, float), t, e1, np.asarray(st.f1, float),
                    tuple(st.radii), st.expo, phases)
        band(b, part, last, ring)
        last = ring
    if cap is not None:
        _dome(b, part, last, cap, j_part, parent, blend[0], deform)
        return None
    return last if end is not None else None


def _dome(b, part, last, cap, j_part, parent, blend_prox, deform):
    """Close the tube at ring ``last`` with shrinking rings and a pole vertex."""
    m = len(last.ids)
    prev = last
    for i in range(1, cap.rings + 1):
        angle = 0.5 * np.pi * i / (cap.rings + 1)
        c = last.c + last.t * cap.length * np.sin(angle)
        radii = tuple(np.asarray(last.radii) * np.cos(angle))
        pts = ring_points(c, last.t, last.e1, last.f1, radii, last.expo, last.phases)
        if deform is not None:
            pts = deform(pts)
        pivot, target, w = blend_tags(c, part, j_part, parent, None, None, blend_prox, 0)
        ids = b.add(pts, part, pivot=pivot, target=target, w=w, uv=ring_uv(m, 1.0))
        ring = Ring(ids, c, last.t, last.e1, last.f1, radii, last.expo, last.phases)
        b.face(part, quad_band(prev.ids, ring.ids))
        prev = ring
    pole = last.c + last.t * cap.length
    if deform is not None:
        pole = deform(pole[None])[0]
    pole_id = b.add(pole[None], part, uv=np.array([POLE_UV]))[0]
    b.face(part, fan(prev.ids, pole_id))


def seam_ring(b, c, t, e1, f1, radii, m, owner, child, expo=2.0):
    """A standalone seam ring at joint ``c`` shared by ``owner`` and ``child``."""
    t = unit(t)
    e1 = perp(e1, t)
    phases = ring_phases(m)
    pts = ring_points(c, t, e1, f1, radii, expo, phases)
    ids = b.add(pts, owner, pivot=child, target=child, w=SEAM_WEIGHT, uv=ring_uv(m, 0.0))
    return Ring(ids, np.asarray(c, float), t, e1, np.asarray(f1, float), tuple(radii), expo, phases)


def bone_tube(b, part, start, bone, normals, f1, keys, n, parent, child, blend, m=None):
    """Sweep ``part`` along bone (j0, j1) from ring ``start`` through n stations interpolated
    from the radius keys, to a seam ring at j1 shared with ``child``; returns that ring."""
    j0, j1 = bone
    stations = interp_stations(j0, j1, normals[0], normals[1], f1, keys, n, m=m)
    end = Station(j1, normals[1], f1, keys[-1][1], 2.0, m)
    return sweep(b, part, start, stations, end=end, parent=parent, j_part=j0, child=child,
                 j_child=j1, blend=blend)
