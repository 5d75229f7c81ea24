"""Junction lofts at branch points: a parent's surface from its proximal ring to one loop made
of its children's seam rings and bridge strips between them (the crotch, the top of the
shoulders, the finger webs)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from converter.geometry import unit, units

from .rings import Ring, band, perp, quad_band, ring_points, ring_uv, smooth01
from .sweeps import POLE_UV, SEAM_WEIGHT

STATION_V = 0.3  # texture v reached by a junction's explicit stations; the loft takes the rest


class _Child(NamedTuple):
    """A child's seam ring, its vertices' positions, and the indices of its vertices furthest
    along +u (towards the next child) and -u (towards the previous one)."""
    ring: Ring
    points: np.ndarray
    plus: int
    minus: int
    size: int


class _Bridge(NamedTuple):
    """The back and front rows of a bridge strip between two children, and their fractions."""
    back: list
    front: list
    fractions: np.ndarray


def junction(b, part, start, start_pivot, start_target, children, child_names,
             u_axis, bridge_k, stations=(), n_loft=4, alpha=(0.6, 0.6),
             shape=None, ridge_drop=None, start_blend=0.0):
    """Parent surface from ring ``start`` to the loop formed by ``children``; returns the loop.

    children: seam rings, ordered along ``u_axis``, each counter-clockwise about its own axis;
    the loop runs counter-clockwise about start.t, and w = start.t x u must be the side each ring
    reaches first after the vertex facing its +u neighbour.
    """
    tp = unit(start.t)
    info = _children(b, part, children, unit(u_axis), np.cross(tp, unit(u_axis)))
    bridges = [_bridge(b, part, info[i], info[i + 1], child_names[i:i + 2], bridge_k, ridge_drop, tp)
               for i in range(len(children) - 1)]
    loop, assoc = _loop(info, bridges)
    L = b.positions()[loop]
    cE, tE, e1 = _end_frame(start, stations, tp)
    phases = _loop_phases(L, cE, tE, e1)
    prev = _station_rings(b, part, start, stations, phases, (start_pivot, start_target), start_blend)
    if stations:
        E = b.positions()[prev.ids]
    else:
        E = ring_points(start.c, start.t, e1, start.f1, start.radii, start.expo, phases)
    T0, T1 = _loft_tangents(assoc, children, E, L, tE, alpha)
    owner = np.clip(np.round(assoc).astype(int), 0, len(children) - 1)
    for i in range(1, n_loft + 1):
        s = i / (n_loft + 1)
        pts = _hermite(s, E, T0, L, T1)
        if shape is not None:
            pts = shape(s, pts, E, L)
        ids = _loft_ring(b, part, pts, owner, child_names, s)
        ring = Ring(ids, cE, tE, e1, np.zeros(3), (0, 0, 0, 0), 2.0, phases)
        band(b, part, prev, ring)
        prev = ring
    b.face(part, quad_band(prev.ids, loop))
    return loop


def _children(b, part, children, u, w):
    """Each child's ring with its +u and -u extreme vertices, checking each ring's orientation."""
    positions = b.positions()
    info = []
    for ring in children:
        P = positions[ring.ids]
        d = (P - ring.c) @ u
        info.append(_Child(ring, P, int(np.argmax(d)), int(np.argmin(d)), len(ring.ids)))
    for i, child in enumerate(info[:-1]):
        P, p, m = child.points, child.plus, child.size
        assert (P[(p + 1) % m] - P[(p - 1) % m]) @ w > 0, (part, i, "orientation")
    return info


def _bridge(b, part, a, c, names, bridge_k, ridge_drop, tp):
    """A strip of quads joining child a's +u side to child c's -u side, over a ridge (dropped
    along tp by ridge_drop); its vertices follow the nearer child."""
    ks = np.arange(1, bridge_k + 1) / (bridge_k + 1)
    ends = {"ridge": (a.plus, c.minus), "back": ((a.plus - 1) % a.size, (c.minus + 1) % c.size),
            "front": ((a.plus + 1) % a.size, (c.minus - 1) % c.size)}
    rows = {}
    for row, (ia, ic) in ends.items():
        pts = (1 - ks)[:, None] * a.points[ia] + ks[:, None] * c.points[ic]
        if row == "ridge" and ridge_drop is not None and bridge_k:
            pts = pts + ridge_drop(ks)[:, None] * tp
        ids = []
        for kk in range(bridge_k):
            name = names[0] if ks[kk] < 0.5 else names[1]
            ids.append(int(b.add(pts[kk][None], part, pivot=name, target=name, w=SEAM_WEIGHT,
                                 uv=np.array([POLE_UV]))[0]))
        rows[row] = [a.ring.ids[ia]] + ids + [c.ring.ids[ic]]
    ridge, back, front = rows["ridge"], rows["back"], rows["front"]
    quads = []
    for s in range(bridge_k + 1):
        quads.append((ridge[s], back[s], back[s + 1], ridge[s + 1]))
        quads.append((front[s], ridge[s], ridge[s + 1], front[s + 1]))
    b.face(part, np.array(quads))
    return _Bridge(back[1:-1], front[1:-1], ks)


def _loop(info, bridges):
    """The loop's vertex ids, and each one's child (fractional along a bridge): out along the
    back rows, back along the front rows."""
    loop, assoc = [], []

    def arc(i, first, count):
        child = info[i]
        loop.extend(child.ring.ids[[(first + k) % child.size for k in range(count)]].tolist())
        assoc.extend([float(i)] * count)

    n = len(info)
    arc(0, info[0].plus + 1, info[0].size - 1)
    for i, bridge in enumerate(bridges):
        loop.extend(bridge.back)
        assoc.extend((i + bridge.fractions).tolist())
        child = info[i + 1]
        last = i + 1 == n - 1
        arc(i + 1, child.minus + 1, child.size - 1 if last else (child.plus - child.minus - 1) % child.size)
    for i in range(n - 2, -1, -1):
        bridge = bridges[i]
        loop.extend(bridge.front[::-1])
        assoc.extend((i + bridge.fractions[::-1]).tolist())
        if i > 0:
            child = info[i]
            arc(i, child.plus + 1, (child.minus - child.plus - 1) % child.size)
    return np.array(loop, dtype=np.int64), np.array(assoc)


def _end_frame(start, stations, tp):
    """Centre, normal and phase-0 direction of the last explicit ring (or of the start ring)."""
    e1 = start.e1
    for st in stations:
        e1 = perp(e1, unit(st.t))
    if stations:
        cE, tE = np.asarray(stations[-1].c, float), unit(stations[-1].t)
    else:
        cE, tE = start.c, tp
    return cE, tE, perp(e1, tE)


def _loop_phases(L, cE, tE, e1):
    """Phases for the loop's vertices: by arc length around it, turned to match their angles."""
    e2 = np.cross(tE, e1)
    rel = L - cE
    angle = np.unwrap(np.arctan2(rel @ e2, rel @ e1))
    seg = np.linalg.norm(np.diff(np.vstack([L, L[:1]]), axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum() * 2 * np.pi
    turn = np.angle(np.mean(np.exp(1j * (angle - arc))))
    return np.mod(arc + turn, 2 * np.pi)


def _station_rings(b, part, start, stations, phases, tags, start_blend):
    """Rings at the explicit stations, with the loop's phases; returns the last ring (or start)."""
    prev = start
    e1 = start.e1
    S = len(phases)
    for i, st in enumerate(stations):
        t = unit(st.t)
        e1 = perp(e1, t)
        pts = ring_points(st.c, t, e1, st.f1, st.radii, st.expo, phases)
        d0 = np.linalg.norm(np.asarray(st.c) - start.c)
        w = SEAM_WEIGHT * (1 - smooth01(d0 / start_blend)) if start_blend > 0 else 0.0
        ids = b.add(pts, part, pivot=tags[0], target=tags[1], w=w,
                    uv=ring_uv(S, STATION_V * (i + 1) / (len(stations) + 1)))
        ring = Ring(ids, np.asarray(st.c, float), t, e1, np.asarray(st.f1, float),
                    tuple(st.radii), st.expo, phases)
        band(b, part, prev, ring)
        prev = ring
    return prev


def _loft_tangents(assoc, children, E, L, tE, alpha):
    """Hermite tangents: along tE at the start ring, along the children's axes at the loop."""
    n = len(children)
    lo = np.clip(np.floor(assoc).astype(int), 0, n - 1)
    hi = np.clip(lo + 1, 0, n - 1)
    fr = (assoc - lo)[:, None]
    axes = np.array([r.t for r in children])
    T1 = units((1 - fr) * axes[lo] + fr * axes[hi])
    D = np.linalg.norm(L - E, axis=1)[:, None]
    return tE[None, :] * D * alpha[0], T1 * D * alpha[1]


def _hermite(s, E, T0, L, T1):
    """The cubic Hermite curve from E (tangent T0) to L (tangent T1), at s."""
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * E + h10 * T0 + h01 * L + h11 * T1


def _loft_ring(b, part, pts, owner, child_names, s):
    """Add one loft ring at s; each vertex blends towards its child. Returns its ids."""
    S = len(pts)
    w = SEAM_WEIGHT * smooth01(s) ** 1.5
    ids = np.empty(S, dtype=np.int64)
    for k, name in enumerate(child_names):
        sel = np.nonzero(owner == k)[0]
        if len(sel):
            ids[sel] = b.add(pts[sel], part, pivot=name, target=name, w=w,
                             uv=np.stack([sel / S, np.full(len(sel), STATION_V + (1 - STATION_V) * s)], 1))
    return ids
