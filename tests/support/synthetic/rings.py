"""Rings of vertices around a bone, and the faces that join two rings.

A ring is an asymmetric super-ellipse about a centre, in the plane normal to a direction t;
its vertices sit at given phases (angles about t).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from converter.constants import tol
from converter.geometry import unit

TURN = 2 * np.pi  # a full turn, radians


def perp(v, t):
    """The component of v perpendicular to the unit direction t, normalised."""
    v = np.asarray(v, float)
    return unit(v - np.dot(v, t) * t)


def slerp_dir(a, b, s):
    """The unit direction a fraction s of the way from a to b along the great circle."""
    a, b = unit(a), unit(b)
    angle = np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))
    if angle < tol.parallel:
        return a.copy()
    return unit((np.sin((1 - s) * angle) * a + np.sin(s * angle) * b) / np.sin(angle))


def rotation_about(axis, angle) -> Rotation:
    """The rotation by ``angle`` radians about ``axis``."""
    return Rotation.from_rotvec(unit(axis) * angle)


def smooth01(x):
    """Smoothstep: 0 at x <= 0, 1 at x >= 1, with zero slope at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def ring_points(c, t, e1, f1, radii, expo, phases):
    """Points of an asymmetric super-ellipse ring.

    (e1, e2 = t x e1) is the parametrisation frame (phase 0 near e1, phases increase
    counter-clockwise about t); (f1, f2 = t x f1) is the shape frame, radii = (along +f1, -f1,
    +f2, -f2); expo = super-ellipse exponent.
    """
    t = unit(t)
    e1 = perp(e1, t)
    e2 = np.cross(t, e1)
    f1 = perp(f1, t)
    f2 = np.cross(t, f1)
    delta = np.arctan2(np.dot(f1, e2), np.dot(f1, e1))
    theta = np.asarray(phases, float) - delta
    cos, sin = np.cos(theta), np.sin(theta)
    power = 2.0 / expo
    ap, am, bp, bm = radii
    x = np.sign(cos) * np.abs(cos) ** power * np.where(cos >= 0, ap, am)
    y = np.sign(sin) * np.abs(sin) ** power * np.where(sin >= 0, bp, bm)
    return np.asarray(c, float) + x[:, None] * f1 + y[:, None] * f2


def ring_phases(m):
    """The phases of m vertices evenly spaced around a ring."""
    return TURN * np.arange(m) / m


def ring_uv(m, v):
    """Texture coordinates of a ring of m vertices: u around it, v given."""
    return np.stack([np.arange(m) / m, np.full(m, v)], axis=1)


@dataclass
class Ring:
    """A ring of vertices (ids) and the super-ellipse they were sampled from."""
    ids: np.ndarray
    c: np.ndarray
    t: np.ndarray
    e1: np.ndarray
    f1: np.ndarray
    radii: tuple
    expo: float
    phases: np.ndarray

    def sample(self, phases):
        """Points of this ring's super-ellipse at other phases."""
        return ring_points(self.c, self.t, self.e1, self.f1, self.radii, self.expo, phases)

    def reversed(self):
        """Same vertices, ordered counter-clockwise about -t."""
        m = len(self.ids)
        order = (-np.arange(m)) % m
        ap, am, bp, bm = self.radii
        return Ring(self.ids[order], self.c, -self.t, self.e1, self.f1,
                    (ap, am, bm, bp), self.expo, (-self.phases[order]) % TURN)

    def mirrored(self, ids):
        """The x -> -x twin of this ring, made of the vertices ``ids`` (this ring's, mirrored)."""
        m = len(ids)
        order = (-np.arange(m)) % m
        flip = np.array([-1.0, 1.0, 1.0])
        return Ring(ids[order], self.c * flip, self.t * flip, self.e1 * flip, self.f1 * flip,
                    self.radii, self.expo, self.phases.copy())


def quad_band(a, b):
    """Quads between two rings of equal size (a proximal, b distal)."""
    m = len(a)
    k = np.arange(m)
    k1 = (k + 1) % m
    return np.stack([a[k], a[k1], b[k1], b[k]], axis=1)


def fan(ring_ids, pole):
    """Triangles closing a ring onto one pole vertex."""
    m = len(ring_ids)
    k = np.arange(m)
    return np.stack([ring_ids[k], ring_ids[(k + 1) % m], np.full(m, pole)], axis=1)


def _aligned_phases(pa, pb):
    """Both rings' relative phases, unwrapped and closed with a full turn, and the order of b
    that starts nearest a's first vertex."""
    ra = np.unwrap(np.mod(np.asarray(pa) - pa[0], TURN))
    rb = np.mod(np.asarray(pb) - pa[0] + np.pi, TURN) - np.pi
    start = int(np.argmin(np.abs(rb)))
    order = (np.arange(len(rb)) + start) % len(rb)
    rb = np.unwrap(rb[order])
    rb = rb - (np.round((rb[0]) / TURN) * TURN)
    return np.concatenate([ra, [ra[0] + TURN]]), np.concatenate([rb, [rb[0] + TURN]]), order


def zip_band(a, pa, b, pb):
    """Triangles between rings of different sizes, merged by phase."""
    m, n = len(a), len(b)
    sa, sb, order = _aligned_phases(pa, pb)
    b = np.asarray(b)[order]
    tris = []
    i = j = 0
    while i < m or j < n:
        advance_a = j >= n or (i < m and sa[i + 1] + sa[i] <= sb[j + 1] + sb[j])
        if advance_a:
            tris.append((a[i % m], a[(i + 1) % m], b[j % n]))
            i += 1
        else:
            tris.append((a[i % m], b[(j + 1) % n], b[j % n]))
            j += 1
    return np.array(tris, dtype=np.int64)


def band(builder, part, ra, rb):
    """Faces of ``part`` between rings ra and rb: quads when their vertices pair up, else
    triangles."""
    if len(ra.ids) == len(rb.ids) and np.allclose(
            np.mod(ra.phases - rb.phases + np.pi, TURN) - np.pi, 0, atol=tol.direction):
        builder.face(part, quad_band(ra.ids, rb.ids))
    else:
        builder.face(part, zip_band(ra.ids, ra.phases, rb.ids, rb.phases))
