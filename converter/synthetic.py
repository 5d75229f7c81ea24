"""Synthetic, human-looking, Poser-named segmented figures with exactly known joints.

The generator builds a figure the way a modeller would build a low-poly human:

* a **skeleton** of joint centres (standard adult anthropometric ratios of the
  stature, e.g. shoulder at 0.81 H, hip joint at 0.53 H, knee at 0.29 H);
* per-bone **radius profiles** (asymmetric super-ellipse cross-sections, so a
  calf bulges at the back, a chest at the front, a sole is flat ...);
* every body part is a **tube swept along its bone** (rings of vertices), closed
  by a dome cap at terminal ends (finger tips, toe tips, skull top, mitten);
* the three branch points (hip -> waist + thighs, chest -> neck + collars,
  hand -> five fingers) are **junction lofts**: the distal boundary of the
  parent is one loop assembled from the children's seam rings plus small
  bridge strips (the crotch, the top of the shoulders, the finger webs), and the
  parent's surface is a Hermite loft from its proximal ring to that loop.

Seams: the seam between a part and its parent is a planar, centrally symmetric
ring of vertices whose centre *is* the truth joint centre (the centroid of the
seam ring's vertices equals the joint exactly).  With ``welded=True`` the ring's
vertices are shared by the faces of both parts; with ``welded=False`` every part
has its own, coincident copy.  Eyes (``lEye``/``rEye``) are closed spheres, not
welded to the head (as in Poser); their joint is the sphere centre.

Posing: the skeleton is posed by forward kinematics (``pose`` maps a part to a
rotation vector in radians, world frame of the rest pose, applied about the
part's joint and inherited by its descendants).  The geometry is then placed on
the posed skeleton ring by ring: rings inside a bone follow that bone, the seam
ring of a joint takes the half-way (geodesic mid) rotation of the two bones and
rings near a joint blend smoothly towards it, so welded seams stay welded and
bends look like bends.  Truth joints are the posed joint positions.  After
posing, the figure is dropped to the floor (lowest vertex on the ground plane).

Coordinates: Y up, the figure faces +Z, its left is +X, the feet stand on y=0
and the root (hip) is on x=0.  With ``up='z'`` the output is rotated to Z-up by
(x, y, z) -> (x, -z, y): the height axis becomes +Z and the figure faces -Y
(Blender's convention); ``truth['up']`` is then ``"+Z"``.

Representation of :class:`SyntheticFigure`:

* ``vertices``: (n, 3) float64 in output units;
* ``faces``: list with one int array per face (0-based vertex indices, 3 or 4
  corners, counter-clockwise seen from outside);
* ``groups``: list of (part, int array of indices into ``faces``) in file order;
* ``texcoords`` / ``normals``: (n, 2) / (n, 3) per-vertex arrays or None; when
  written, a face corner uses the same index for v, vt and vn (``f i/i/i``).

Named postures: :data:`POSES` / :func:`preset_pose` ('rest', 'arms_raised',
'seated', 'mid_stride', and 'sample_posed' used for the posed sample); pose
rotation vectors are relative to the chosen rest pose ('A' by default).

Rest proportions (fractions of the stature H): hip joint 0.53, knee 0.29,
ankle 0.046, L5/S1 (hip/waist) 0.57, T12/L1 (chest) 0.66, C7 (neck) 0.85,
skull base (head) 0.91, shoulder 0.80, upper arm 0.186, forearm 0.146, hand
about 0.11.  The mesh is scaled so that the rest T-pose extent is exactly
``height``.

API: :class:`SyntheticFigure`, :func:`make_figure`, :func:`write_obj`,
:func:`write_truth`, :func:`write_samples`, :func:`main`.
Command line: ``python -m converter.synthetic OUTDIR`` writes the bundled
samples (:data:`SAMPLES`): welded (pnu, vt+vn), unwelded (m), posed (cm) and
simple (no collars/fingers/eyes, T arms, m), each ``NAME.obj`` +
``NAME.truth.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation

from . import tables
from .units import METRES_PER_UNIT

__all__ = [
    "SyntheticFigure", "make_figure", "write_obj", "write_truth", "main",
    "write_samples", "POSER_PARENTS", "PART_ORDER", "POSES", "UNITS",
    "preset_pose", "present_parent",
]

# --------------------------------------------------------------------------
# names, hierarchy, units
# --------------------------------------------------------------------------

UNITS = {name: 1.0 / metres for name, metres in METRES_PER_UNIT.items()}  # output units per metre

FINGERS = ("Thumb", "Index", "Mid", "Ring", "Pinky")


def _build_order():
    order = ["hip", "waist", "abdomen", "chest", "neck", "head", "lEye", "rEye"]
    for s in "lr":
        order += [s + "Collar", s + "Shldr", s + "ForeArm", s + "Hand"]
        order += [f"{s}{f}{k}" for f in FINGERS for k in (1, 2, 3)]
    for s in "lr":
        order += [s + "Thigh", s + "Shin", s + "Foot", s + "Toe"]
    return order


PART_ORDER = _build_order()


def _build_parents():
    """The Poser hierarchy of the standard table, restricted to the parts this generator makes."""
    table = tables.poser_parts("1.0")
    parents = {}
    for part in PART_ORDER:
        parent = table[part].parent
        while parent is not None and parent not in PART_ORDER:
            parent = table[parent].parent
        parents[part] = parent
    return parents


POSER_PARENTS = _build_parents()


def present_parent(part, present):
    """Nearest ancestor of ``part`` (Poser hierarchy) that is in ``present``."""
    p = POSER_PARENTS[part]
    while p is not None and p not in present:
        p = POSER_PARENTS[p]
    return p


def _mirror_name(name):
    if name[0] == "l" and name[1:2].isupper():
        return "r" + name[1:]
    if name[0] == "r" and name[1:2].isupper():
        return "l" + name[1:]
    return name


# --------------------------------------------------------------------------
# small vector helpers
# --------------------------------------------------------------------------

def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _perp(v, t):
    """Component of v perpendicular to unit t, normalised."""
    v = np.asarray(v, float)
    return _unit(v - np.dot(v, t) * t)


def _slerp_dir(a, b, s):
    a, b = _unit(a), _unit(b)
    ang = np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))
    if ang < 1e-9:
        return a.copy()
    return _unit((np.sin((1 - s) * ang) * a + np.sin(s * ang) * b) / np.sin(ang))


def _rot(axis, ang):
    return Rotation.from_rotvec(_unit(axis) * ang)


def _smooth01(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


# --------------------------------------------------------------------------
# rings
# --------------------------------------------------------------------------

def _ring_points(c, t, e1, f1, radii, expo, phases):
    """Points of an asymmetric super-ellipse ring.

    (e1, e2 = t x e1) is the parametrisation frame (phase 0 near e1, phases
    increase counter-clockwise about t); (f1, f2 = t x f1) is the shape frame,
    radii = (along +f1, -f1, +f2, -f2); expo = super-ellipse exponent.
    """
    t = _unit(t)
    e1 = _perp(e1, t)
    e2 = np.cross(t, e1)
    f1 = _perp(f1, t)
    f2 = np.cross(t, f1)
    delta = np.arctan2(np.dot(f1, e2), np.dot(f1, e1))
    th = np.asarray(phases, float) - delta
    ct, st = np.cos(th), np.sin(th)
    p = 2.0 / expo
    ap, am, bp, bm = radii
    x = np.sign(ct) * np.abs(ct) ** p * np.where(ct >= 0, ap, am)
    y = np.sign(st) * np.abs(st) ** p * np.where(st >= 0, bp, bm)
    return np.asarray(c, float) + x[:, None] * f1 + y[:, None] * f2


@dataclass
class _Ring:
    ids: np.ndarray
    c: np.ndarray
    t: np.ndarray
    e1: np.ndarray
    f1: np.ndarray
    radii: tuple
    expo: float
    phases: np.ndarray

    def sample(self, phases):
        return _ring_points(self.c, self.t, self.e1, self.f1, self.radii,
                            self.expo, phases)

    def reversed(self):
        """Same vertices, ordered counter-clockwise about -t."""
        m = len(self.ids)
        order = (-np.arange(m)) % m
        ap, am, bp, bm = self.radii
        return _Ring(self.ids[order], self.c, -self.t, self.e1, self.f1,
                     (ap, am, bm, bp), self.expo, (-self.phases[order]) % (2 * np.pi))


# --------------------------------------------------------------------------
# mesh builder with per-vertex skinning tags
# --------------------------------------------------------------------------

class _Builder:
    def __init__(self, present):
        self.present = list(present)
        self.names = list(PART_ORDER)
        self.pidx = {p: i for i, p in enumerate(self.names)}
        self.P, self.T, self.W, self.UV = [], [], [], []
        self.n = 0
        self.faces = {p: [] for p in self.names}

    def add(self, pts, part, pivot=None, target=None, w=0.0, uv=None):
        pts = np.atleast_2d(np.asarray(pts, float))
        k = len(pts)
        ids = np.arange(self.n, self.n + k)
        self.n += k
        pivot = part if pivot is None else pivot
        target = part if target is None else target
        self.P.append(pts)
        tag = np.empty((k, 3), dtype=np.int64)
        tag[:, 0] = self.pidx[part]
        tag[:, 1] = self.pidx[pivot]
        tag[:, 2] = self.pidx[target]
        self.T.append(tag)
        self.W.append(np.broadcast_to(np.asarray(w, float), (k,)).copy())
        if uv is None:
            uv = np.full((k, 2), 0.5)
        uvt = np.empty((k, 3))
        uvt[:, 0] = self.pidx[part]
        uvt[:, 1:] = uv
        self.UV.append(uvt)
        return ids

    def face(self, part, arr):
        arr = np.asarray(arr, dtype=np.int64)
        if arr.size:
            self.faces[part].append(arr)

    def positions(self):
        return np.concatenate(self.P) if self.P else np.zeros((0, 3))

    def pos(self, ids):
        return self.positions()[ids]

    def consolidate(self):
        self.P = [self.positions()]
        self.T = [np.concatenate(self.T)]
        self.W = [np.concatenate(self.W)]
        self.UV = [np.concatenate(self.UV)]

    def mirror(self, parts, premap):
        """Mirror (x -> -x) all faces of ``parts`` into their l/r twins.

        ``premap`` maps already existing vertex ids (seam rings) to the ids of
        their mirror images; all other vertices are duplicated.
        """
        self.consolidate()
        P, T, W, UV = self.P[0], self.T[0], self.W[0], self.UV[0]
        used = []
        for p in parts:
            for f in self.faces[p]:
                used.append(f.ravel())
        used = np.unique(np.concatenate(used))
        mapping = np.full(self.n, -1, dtype=np.int64)
        pre_k = np.array(list(premap.keys()), dtype=np.int64)
        pre_v = np.array(list(premap.values()), dtype=np.int64)
        if len(pre_k):
            mapping[pre_k] = pre_v
        new = used[mapping[used] < 0]
        new_ids = np.arange(self.n, self.n + len(new))
        mapping[new] = new_ids
        mir_idx = np.array([self.pidx[_mirror_name(n)] for n in self.names])
        pts = P[new].copy()
        pts[:, 0] *= -1.0
        self.P.append(pts)
        self.T.append(mir_idx[T[new]])
        self.W.append(W[new].copy())
        uvt = UV[new].copy()
        uvt[:, 0] = mir_idx[uvt[:, 0].astype(int)]
        self.UV.append(uvt)
        self.n += len(new)
        for p in parts:
            q = _mirror_name(p)
            for f in self.faces[p]:
                self.faces[q].append(mapping[f[:, ::-1]])
        self.consolidate()


# --------------------------------------------------------------------------
# bands, caps
# --------------------------------------------------------------------------

def _quad_band(a, b):
    """Quads between two rings of equal size (a proximal, b distal)."""
    m = len(a)
    k = np.arange(m)
    k1 = (k + 1) % m
    return np.stack([a[k], a[k1], b[k1], b[k]], axis=1)


def _zip_band(a, pa, b, pb):
    """Triangles between rings of different sizes, merged by phase."""
    m, n = len(a), len(b)
    two = 2 * np.pi
    ra = np.mod(np.asarray(pa) - pa[0], two)
    ra = np.unwrap(ra)
    rb = np.mod(np.asarray(pb) - pa[0] + np.pi, two) - np.pi
    j0 = int(np.argmin(np.abs(rb)))
    order = (np.arange(n) + j0) % n
    b = np.asarray(b)[order]
    rb = np.unwrap(rb[order])
    rb = rb - (np.round((rb[0]) / two) * two)
    sa = np.concatenate([ra, [ra[0] + two]])
    sb = np.concatenate([rb, [rb[0] + two]])
    tris = []
    i = j = 0
    while i < m or j < n:
        adv_a = j >= n or (i < m and sa[i + 1] + sa[i] <= sb[j + 1] + sb[j])
        if adv_a:
            tris.append((a[i % m], a[(i + 1) % m], b[j % n]))
            i += 1
        else:
            tris.append((a[i % m], b[(j + 1) % n], b[j % n]))
            j += 1
    return np.array(tris, dtype=np.int64)


def _band(b, part, ra, rb):
    if len(ra.ids) == len(rb.ids) and np.allclose(
            np.mod(ra.phases - rb.phases + np.pi, 2 * np.pi) - np.pi, 0, atol=1e-6):
        b.face(part, _quad_band(ra.ids, rb.ids))
    else:
        b.face(part, _zip_band(ra.ids, ra.phases, rb.ids, rb.phases))


# --------------------------------------------------------------------------
# sweeps (tubes along bones)
# --------------------------------------------------------------------------

@dataclass
class _Station:
    c: np.ndarray
    t: np.ndarray
    f1: np.ndarray
    radii: tuple
    expo: float = 2.0
    m: int | None = None


def _interp_stations(c0, c1, t0, t1, f1, keys, n, expo=2.0, m=None):
    """``n`` stations strictly between s=0 and s=1 of the bone c0-c1.

    keys: list of (s, (ap, am, bp, bm)) radius key frames (PCHIP interpolated);
    the ring normal is slerped from t0 to t1.
    """
    ks = np.array([k[0] for k in keys])
    kr = np.array([k[1] for k in keys], float)
    fr = PchipInterpolator(ks, kr, axis=0)
    out = []
    for i in range(1, n + 1):
        s = i / (n + 1)
        c = (1 - s) * np.asarray(c0) + s * np.asarray(c1)
        t = _slerp_dir(t0, t1, s)
        out.append(_Station(np.asarray(c, float), t, np.asarray(f1, float),
                            tuple(fr(s)), expo, m))
    return out


def _blend_tags(c, part, j_part, parent, j_child, child, bl_prox, bl_dist):
    d0 = np.linalg.norm(c - j_part)
    d1 = np.linalg.norm(c - j_child) if j_child is not None else np.inf
    if d0 <= d1 and parent is not None and bl_prox > 0:
        return part, parent, 0.5 * (1.0 - _smooth01(d0 / bl_prox))
    if j_child is not None and child is not None and bl_dist > 0:
        return child, child, 0.5 * (1.0 - _smooth01(d1 / bl_dist))
    return part, part, 0.0


def _sweep(b, part, start, stations, end=None, cap=None, parent=None,
           j_part=None, child=None, j_child=None, blend=(0.0, 0.0),
           deform=None, vrange=(0.0, 1.0)):
    """Sweep a tube from ring ``start`` through ``stations``.

    end: _Station of the distal seam ring (centrally symmetric radii), created
    here and returned (tags: shared by this part and ``child``).
    cap: dict(length=..., n=...) closes the tube with a dome at the last
    station instead.
    """
    rings = [start]
    e1 = start.e1
    allst = list(stations) + ([end] if end is not None else [])
    nst = len(allst)
    for i, st in enumerate(allst):
        t = _unit(st.t)
        e1 = _perp(e1, t)
        m = st.m or len(start.ids)
        phases = 2 * np.pi * np.arange(m) / m
        pts = _ring_points(st.c, t, e1, st.f1, st.radii, st.expo, phases)
        is_end = end is not None and i == nst - 1
        if deform is not None and not is_end:
            pts = deform(pts)
        v = vrange[0] + (vrange[1] - vrange[0]) * (i + 1) / (nst + 1)
        uv = np.stack([np.arange(m) / m, np.full(m, v)], axis=1)
        if is_end:
            ids = b.add(pts, part, pivot=child, target=child, w=0.5, uv=uv)
        else:
            pv, tg, w = _blend_tags(st.c, part, j_part, parent, j_child, child,
                                    blend[0], blend[1])
            ids = b.add(pts, part, pivot=pv, target=tg, w=w, uv=uv)
        ring = _Ring(ids, np.asarray(st.c, float), t, e1, np.asarray(st.f1, float),
                     tuple(st.radii), st.expo, phases)
        _band(b, part, rings[-1], ring)
        rings.append(ring)
    if cap is not None:
        last = rings[-1]
        st = allst[-1]
        length, n = cap["length"], cap.get("n", 3)
        m = len(last.ids)
        prev = last
        for i in range(1, n + 1):
            th = 0.5 * np.pi * i / (n + 1)
            c = last.c + last.t * length * np.sin(th)
            rad = tuple(np.asarray(last.radii) * np.cos(th))
            pts = _ring_points(c, last.t, last.e1, last.f1, rad, last.expo, last.phases)
            if deform is not None:
                pts = deform(pts)
            pv, tg, w = _blend_tags(c, part, j_part, parent, None, None, blend[0], 0)
            uv = np.stack([np.arange(m) / m, np.full(m, vrange[1])], axis=1)
            ids = b.add(pts, part, pivot=pv, target=tg, w=w, uv=uv)
            ring = _Ring(ids, c, last.t, last.e1, last.f1, rad, last.expo, last.phases)
            b.face(part, _quad_band(prev.ids, ring.ids))
            prev = ring
        pole = last.c + last.t * length
        if deform is not None:
            pole = deform(pole[None])[0]
        pid = b.add(pole[None], part, uv=np.array([[0.5, vrange[1]]]))[0]
        k = np.arange(m)
        b.face(part, np.stack([prev.ids[k], prev.ids[(k + 1) % m], np.full(m, pid)], axis=1))
        return None
    return rings[-1] if end is not None else None


def _seam_ring(b, c, t, e1, f1, radii, m, owner, child, expo=2.0):
    """A standalone seam ring at joint ``c`` shared by ``owner`` and ``child``."""
    t = _unit(t)
    e1 = _perp(e1, t)
    phases = 2 * np.pi * np.arange(m) / m
    pts = _ring_points(c, t, e1, f1, radii, expo, phases)
    uv = np.stack([np.arange(m) / m, np.zeros(m)], axis=1)
    ids = b.add(pts, owner, pivot=child, target=child, w=0.5, uv=uv)
    return _Ring(ids, np.asarray(c, float), t, e1, np.asarray(f1, float),
                 tuple(radii), expo, phases)


# --------------------------------------------------------------------------
# junction lofts (branch points)
# --------------------------------------------------------------------------

def _junction(b, part, start, start_pivot, start_target, children, child_names,
              u_axis, bridge_k, stations=(), n_loft=4, alpha=(0.6, 0.6),
              shape=None, ridge_drop=None, start_blend=0.0):
    """Parent surface from ring ``start`` to the loop formed by ``children``.

    children: seam rings, ordered along ``u_axis``, each counter-clockwise
    about its own axis; the loop runs counter-clockwise about start.t, and
    w = start.t x u must be the side each ring reaches first after the vertex
    facing its +u neighbour.
    """
    tp = _unit(start.t)
    u = _unit(u_axis)
    wv = np.cross(tp, u)
    n = len(children)
    allP = b.positions()
    info = []
    for r in children:
        P = allP[r.ids]
        d = (P - r.c) @ u
        p, mm = int(np.argmax(d)), int(np.argmin(d))
        info.append((r, P, p, mm, len(r.ids)))
    for i, (r, P, p, mm, m) in enumerate(info):
        if i < n - 1:
            assert (P[(p + 1) % m] - P[(p - 1) % m]) @ wv > 0, (part, i, "orientation")
    loop, assoc = [], []  # assoc: child index (float for bridges)

    def arc(i, a0, count):
        r, P, p, mm, m = info[i]
        idx = [(a0 + k) % m for k in range(count)]
        loop.extend(r.ids[idx].tolist())
        assoc.extend([float(i)] * count)

    def ccw_count(a, z, m):  # number of vertices strictly between a and z going +1
        return (z - a - 1) % m

    # bridge vertices
    bridges = []
    for i in range(n - 1):
        ra, Pa, pa, _, ma = info[i]
        rb, Pb, _, mb, mbn = info[i + 1]
        ks = np.arange(1, bridge_k + 1) / (bridge_k + 1)
        ridge0, ridge1 = Pa[pa], Pb[mb]
        ridge = (1 - ks)[:, None] * ridge0 + ks[:, None] * ridge1
        if ridge_drop is not None and bridge_k:
            ridge = ridge + ridge_drop(ks)[:, None] * tp
        back = (1 - ks)[:, None] * Pa[(pa - 1) % ma] + ks[:, None] * Pb[(mb + 1) % mbn]
        front = (1 - ks)[:, None] * Pa[(pa + 1) % ma] + ks[:, None] * Pb[(mb - 1) % mbn]
        half = ks < 0.5
        ids_r, ids_b, ids_f = [], [], []
        for arr, lst in ((ridge, ids_r), (back, ids_b), (front, ids_f)):
            for kk in range(bridge_k):
                cn = child_names[i] if half[kk] else child_names[i + 1]
                lst.append(int(b.add(arr[kk][None], part, pivot=cn, target=cn, w=0.5,
                                     uv=np.array([[0.5, 1.0]]))[0]))
        ridge_row = [ra.ids[pa]] + ids_r + [rb.ids[mb]]
        back_row = [ra.ids[(pa - 1) % ma]] + ids_b + [rb.ids[(mb + 1) % mbn]]
        front_row = [ra.ids[(pa + 1) % ma]] + ids_f + [rb.ids[(mb - 1) % mbn]]
        fq = []
        for s in range(bridge_k + 1):
            fq.append((ridge_row[s], back_row[s], back_row[s + 1], ridge_row[s + 1]))
            fq.append((front_row[s], ridge_row[s], ridge_row[s + 1], front_row[s + 1]))
        b.face(part, np.array(fq))
        bridges.append((ids_b, ids_f, ks))

    # assemble loop
    r0, P0, p0, m0_, m0 = info[0]
    arc(0, p0 + 1, m0 - 1)
    for i in range(n - 1):
        ids_b, _, ks = bridges[i]
        loop.extend(ids_b)
        assoc.extend((i + ks).tolist())
        r, P, p, mm, m = info[i + 1]
        if i + 1 < n - 1:
            arc(i + 1, mm + 1, ccw_count(mm, p, m))
        else:
            arc(i + 1, mm + 1, m - 1)
    for i in range(n - 2, -1, -1):
        _, ids_f, ks = bridges[i]
        loop.extend(ids_f[::-1])
        assoc.extend((i + ks[::-1]).tolist())
        if i > 0:
            r, P, p, mm, m = info[i]
            arc(i, p + 1, ccw_count(p, mm, m))
    loop = np.array(loop, dtype=np.int64)
    assoc = np.array(assoc)
    S = len(loop)
    L = b.positions()[loop]

    # frame of the last explicit ring (or the start ring)
    e1 = start.e1
    for st in stations:
        e1 = _perp(e1, _unit(st.t))
    if stations:
        lst = stations[-1]
        cE, tE = np.asarray(lst.c, float), _unit(lst.t)
    else:
        cE, tE = start.c, tp
    e1 = _perp(e1, tE)
    e2 = np.cross(tE, e1)
    rel = L - cE
    ang = np.unwrap(np.arctan2(rel @ e2, rel @ e1))
    seg = np.linalg.norm(np.diff(np.vstack([L, L[:1]]), axis=0), axis=1)
    arcl = np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / seg.sum() * 2 * np.pi
    dlt = np.angle(np.mean(np.exp(1j * (ang - arcl))))
    phases = np.mod(arcl + dlt, 2 * np.pi)

    # explicit stations
    prev = start
    cur_e1 = start.e1
    for i, st in enumerate(stations):
        t = _unit(st.t)
        cur_e1 = _perp(cur_e1, t)
        pts = _ring_points(st.c, t, cur_e1, st.f1, st.radii, st.expo, phases)
        d0 = np.linalg.norm(np.asarray(st.c) - start.c)
        w = 0.5 * (1 - _smooth01(d0 / start_blend)) if start_blend > 0 else 0.0
        ids = b.add(pts, part, pivot=start_pivot, target=start_target, w=w,
                    uv=np.stack([np.arange(S) / S, np.full(S, 0.3 * (i + 1) / (len(stations) + 1))], 1))
        ring = _Ring(ids, np.asarray(st.c, float), t, cur_e1, np.asarray(st.f1, float),
                     tuple(st.radii), st.expo, phases)
        _band(b, part, prev, ring)
        prev = ring
    if stations:
        E = b.positions()[prev.ids]
    else:
        E = _ring_points(start.c, start.t, e1, start.f1, start.radii, start.expo, phases)

    # child tangents
    ci = np.clip(np.round(assoc).astype(int), 0, n - 1)
    lo = np.clip(np.floor(assoc).astype(int), 0, n - 1)
    hi = np.clip(lo + 1, 0, n - 1)
    fr = (assoc - lo)[:, None]
    tc = np.array([r.t for r in children])
    T1 = _unit((1 - fr) * tc[lo] + fr * tc[hi])
    D = np.linalg.norm(L - E, axis=1)[:, None]
    T0 = tE[None, :] * D * alpha[0]
    T1 = T1 * D * alpha[1]
    for i in range(1, n_loft + 1):
        s = i / (n_loft + 1)
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        pts = h00 * E + h10 * T0 + h01 * L + h11 * T1
        if shape is not None:
            pts = shape(s, pts, E, L)
        w = 0.5 * _smooth01(s) ** 1.5
        ids = np.empty(S, dtype=np.int64)
        for k in range(n):
            sel = np.nonzero(ci == k)[0]
            if len(sel):
                ids[sel] = b.add(pts[sel], part, pivot=child_names[k], target=child_names[k],
                                 w=w, uv=np.stack([sel / S, np.full(len(sel), 0.3 + 0.7 * s)], 1))
        ring = _Ring(ids, cE, tE, e1, np.zeros(3), (0, 0, 0, 0), 2.0, phases)
        _band(b, part, prev, ring)
        prev = ring
    b.face(part, _quad_band(prev.ids, loop))
    return loop


# --------------------------------------------------------------------------
# the figure (built in units of the stature, T-pose, then normalised)
# --------------------------------------------------------------------------

X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
Z = np.array([0.0, 0.0, 1.0])


def _skeleton(rng):
    """Rest (T-pose) joints of the left side + midline, in units of stature."""
    g = lambda s: 1.0 + (s * rng.standard_normal() if rng is not None else 0.0)  # noqa: E731
    legf, armf, shf, hipf, torf = g(0.012), g(0.015), g(0.02), g(0.02), g(0.01)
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
    # hand (palm down, fingers along +X, thumb towards +Z)
    W = J["lHand"]
    fl = {  # MCP offset from wrist, spread direction, phalanx lengths, radius
        "Index": (np.array([0.0575, -0.0010, 0.0172]), 0.06, (0.0215, 0.0125, 0.0105), 0.0048),
        "Mid": (np.array([0.0595, 0.0000, 0.0058]), 0.00, (0.0230, 0.0140, 0.0110), 0.0050),
        "Ring": (np.array([0.0575, -0.0008, -0.0056]), -0.05, (0.0220, 0.0135, 0.0108), 0.0047),
        "Pinky": (np.array([0.0530, -0.0018, -0.0163]), -0.11, (0.0175, 0.0105, 0.0098), 0.0041),
    }
    F = {}
    for f, (off, spread, lens, r) in fl.items():
        d = _unit(np.array([1.0, -0.02, spread]))
        p = W + off
        pts = [p]
        dirs = []
        for k, ln in enumerate(lens):
            dk = _rot(Z, -0.09 * (k + 1)).apply(d)   # gentle natural flexion
            dirs.append(dk)
            p = p + dk * ln * armf
            pts.append(p)
        F[f] = (pts, dirs, r)
    # thumb: base (CMC) near the wrist on the +Z side, pointing forward-out
    tb = W + np.array([0.0130, -0.0065, 0.0125])
    tdirs = [_unit(np.array([0.72, -0.42, 0.55])), _unit(np.array([0.84, -0.33, 0.43])),
             _unit(np.array([0.91, -0.25, 0.33]))]
    tl = (0.0220, 0.0165, 0.0140)
    pts = [tb]
    for dk, ln in zip(tdirs, tl):
        pts.append(pts[-1] + dk * ln * armf)
    F["Thumb"] = (pts, tdirs, 0.0074)
    for f, (pts, dirs, r) in F.items():
        for k in range(3):
            J[f"l{f}{k + 1}"] = pts[k]
    return J, F, armf


def _parts_present(collars, fingers, eyes):
    out = []
    for p in PART_ORDER:
        if not collars and p[1:] == "Collar":
            continue
        if not fingers and any(p[1:].startswith(f) for f in FINGERS):
            continue
        if not eyes and p[1:] == "Eye":
            continue
        out.append(p)
    return out


def _build_rest(segments, collars, fingers, eyes, rng):
    """Rest T-pose mesh in units of stature. Returns builder, joints, present."""
    M = segments
    MT = 2 * M                      # torso ring size
    MH = 2 * M                      # head ring size
    MF = max(6, (M // 2) // 2 * 2)  # finger ring size
    present = _parts_present(collars, fingers, eyes)
    J, F, armf = _skeleton(rng)
    gsc = 1.0 + (0.03 * rng.standard_normal() if rng is not None else 0.0)  # girth
    R = lambda *r: tuple(np.asarray(r, float) * gsc)  # noqa: E731
    b = _Builder(present)

    # ---------------------------------------------------------------- seam rings
    # thigh: oblique ring (groin crease in front, gluteal fold behind, the
    # outer side high on the hip)
    n_thigh = _unit(np.array([0.62, -1.0, 0.42]))
    lthigh = _seam_ring(b, J["lThigh"], n_thigh, Z, Z, R(0.058, 0.058, 0.052, 0.052), M,
                        "hip", "lThigh")
    rthigh_ids = b.add(np.array([[-1, 1, 1]]) * b.pos(lthigh.ids), "hip", "rThigh", "rThigh", 0.5)
    # shoulder girdle
    shoulder_part = "lCollar" if collars else "lShldr"
    if collars:
        n_col = _unit(np.array([np.cos(np.radians(22)), np.sin(np.radians(22)), 0.0]))
        lcol = _seam_ring(b, J["lCollar"], n_col, Y, Y, R(0.039, 0.039, 0.034, 0.034), M,
                          "chest", "lCollar")
    else:
        lcol = _seam_ring(b, J["lShldr"], X, Y, Y, R(0.031, 0.031, 0.030, 0.030), M,
                          "chest", "lShldr")
    rcol_ids = b.add(np.array([[-1, 1, 1]]) * b.pos(lcol.ids), "chest",
                     _mirror_name(shoulder_part), _mirror_name(shoulder_part), 0.5)

    def mirrored_ring(r, ids):
        m = len(ids)
        order = (-np.arange(m)) % m
        mx = np.array([-1.0, 1.0, 1.0])
        return _Ring(ids[order], r.c * mx, r.t * mx, r.e1 * mx, r.f1 * mx, r.radii, r.expo,
                     r.phases.copy())

    rthigh = mirrored_ring(lthigh, rthigh_ids)
    rcol = mirrored_ring(lcol, rcol_ids)

    # ---------------------------------------------------------------- torso
    r_waist = R(0.059, 0.059, 0.088, 0.088)
    r_abd = R(0.056, 0.056, 0.076, 0.076)
    r_chest = R(0.060, 0.060, 0.082, 0.082)
    waist_ring = _seam_ring(b, J["waist"], Y, Z, Z, r_waist, MT, "hip", "waist")

    def hip_shape(s, pts, E, L):
        # buttocks and belly: push the loft outwards in the middle
        c = np.array([0.0, pts[:, 1].mean(), J["hip"][2]])
        rel = pts - c
        rel[:, 1] = 0
        dirn = rel / np.maximum(np.linalg.norm(rel, axis=1, keepdims=True), 1e-9)
        back = np.clip(-dirn[:, 2], 0, None) ** 1.5
        amp = np.sin(np.pi * s) * (0.016 * back + 0.002)
        return pts + dirn * amp[:, None] * gsc

    _junction(b, "hip", waist_ring.reversed(), "waist", "waist", [rthigh, lthigh],
              ["rThigh", "lThigh"], X, 2, stations=(), n_loft=4, alpha=(0.5, 0.7),
              shape=hip_shape, ridge_drop=lambda ks: 0.014 * np.sin(np.pi * ks))

    # waist -> abdomen -> chest (f1 = front, f2 = left; radii front, back, left, right)
    tor = lambda fb, bk, lat: R(fb, bk, lat, lat)  # noqa: E731
    st = _interp_stations(J["waist"], J["abdomen"], Y, Y, Z,
                          [(0, r_waist), (0.5, tor(0.059, 0.053, 0.080)), (1, r_abd)], 2, m=MT)
    abd_ring = _sweep(b, "waist", waist_ring, st, end=_Station(J["abdomen"], Y, Z, r_abd, 2.0, MT),
                      parent="hip", j_part=J["waist"], child="abdomen", j_child=J["abdomen"],
                      blend=(0.02, 0.02))
    st = _interp_stations(J["abdomen"], J["chest"], Y, Y, Z,
                          [(0, r_abd), (0.5, tor(0.059, 0.055, 0.078)), (1, r_chest)], 2, m=MT)
    chest_ring = _sweep(b, "abdomen", abd_ring, st, end=_Station(J["chest"], Y, Z, r_chest, 2.0, MT),
                        parent="waist", j_part=J["abdomen"], child="chest", j_child=J["chest"],
                        blend=(0.025, 0.025))

    # chest junction: collars (or shoulders) + neck
    n_neck = _unit(np.array([0.0, np.cos(np.radians(20)), np.sin(np.radians(20))]))
    neck_ring = _seam_ring(b, J["neck"], n_neck, Z, Z, R(0.037, 0.037, 0.035, 0.035), M,
                           "chest", "neck")
    cy = J["chest"][1]
    chest_st = []
    for yy, fr_, bk, lat in ((cy + 0.026, 0.066, 0.062, 0.088), (cy + 0.052, 0.071, 0.064, 0.093),
                             (cy + 0.078, 0.072, 0.065, 0.095), (cy + 0.100, 0.067, 0.063, 0.093)):
        chest_st.append(_Station(np.array([0.0, yy, -0.003]), Y, Z, tor(fr_, bk, lat), 2.2))

    def chest_shape(s, pts, E, L):
        c = np.array([0.0, 0.0, -0.004])
        rel = pts - c
        rel[:, 1] = 0
        dirn = rel / np.maximum(np.linalg.norm(rel, axis=1, keepdims=True), 1e-9)
        amp = np.sin(np.pi * s) ** 1.5 * (0.004 + 0.006 * np.clip(-dirn[:, 2], 0, None))
        return pts + dirn * amp[:, None] * gsc

    sh_kids = [lcol, neck_ring, rcol]
    sh_names = [shoulder_part, "neck", _mirror_name(shoulder_part)]
    _junction(b, "chest", chest_ring, "chest", "abdomen", sh_kids, sh_names, -X,
              2 if collars else 3, stations=chest_st, n_loft=4, alpha=(0.5, 0.5),
              shape=chest_shape, start_blend=0.03)

    # neck and head
    n_head = _unit(np.array([0.0, np.cos(np.radians(33)), np.sin(np.radians(33))]))
    st = _interp_stations(J["neck"], J["head"], n_neck, n_head, Z,
                          [(0, R(0.037, 0.037, 0.035, 0.035)), (0.5, R(0.033, 0.034, 0.031, 0.031)),
                           (1, R(0.033, 0.033, 0.030, 0.030))], 2)
    head_ring = _sweep(b, "neck", neck_ring, st,
                       end=_Station(J["head"], n_head, Z, R(0.033, 0.033, 0.030, 0.030)),
                       parent="chest", j_part=J["neck"], child="head", j_child=J["head"],
                       blend=(0.02, 0.02))
    hj = J["head"]
    eyex, eyey = J["lEye"][0], J["lEye"][1]

    def face(pts):
        x, y, z = pts[:, 0], pts[:, 1], pts[:, 2] - hj[2]
        front = np.clip(z / 0.04, 0, 1)
        out = pts.copy()
        # nose (tip + bridge)
        out[:, 2] += front * (0.016 * np.exp(-(x / 0.0085) ** 2 - ((y - 0.925) / 0.009) ** 2)
                              + 0.006 * np.exp(-(x / 0.007) ** 2 - ((y - 0.939) / 0.010) ** 2))
        # eye sockets, brow, mouth
        for sx in (-1, 1):
            out[:, 2] -= front * 0.0075 * np.exp(-((x - sx * eyex) / 0.011) ** 2 - ((y - eyey) / 0.0085) ** 2)
        out[:, 2] += front * 0.003 * np.exp(-((y - 0.952) / 0.005) ** 2 - (x / 0.03) ** 2)
        out[:, 2] -= front * 0.0025 * np.exp(-((y - 0.910) / 0.004) ** 2 - (x / 0.014) ** 2)
        # ears
        side = np.clip((np.abs(x) - 0.030) / 0.012, 0, 1)
        out[:, 0] += np.sign(x) * side * 0.009 * np.exp(-((y - 0.936) / 0.013) ** 2 - ((z + 0.008) / 0.010) ** 2)
        return out

    # head stations in the sagittal plane: (front y, front z, back y, back z,
    # lateral radius); the ring is the ellipse through the front and back points
    hs = [(0.879, 0.042, 0.930, -0.046, 0.036),   # chin, jaw line
          (0.891, 0.049, 0.935, -0.053, 0.040),
          (0.903, 0.050, 0.939, -0.058, 0.043),   # mouth
          (0.915, 0.049, 0.943, -0.061, 0.045),
          (0.927, 0.049, 0.947, -0.063, 0.046),   # nose
          (0.938, 0.050, 0.951, -0.064, 0.047),   # eyes
          (0.950, 0.053, 0.957, -0.064, 0.047),   # brow
          (0.962, 0.051, 0.964, -0.062, 0.047),
          (0.973, 0.047, 0.971, -0.058, 0.045)]   # forehead
    head_st = []
    for fy, fz, by, bz, lat in hs:
        f_, b_ = np.array([0.0, fy, fz]), np.array([0.0, by, bz])
        c = 0.5 * (f_ + b_)
        d = f_ - b_
        t = _unit(np.array([0.0, d[2], -d[1]]))
        half = 0.5 * np.linalg.norm(d)
        head_st.append(_Station(c, t, Z, R(half, half, lat, lat), 2.1, MH))
    _sweep(b, "head", head_ring, head_st, cap=dict(length=0.028, n=5),
           parent="neck", j_part=hj, blend=(0.02, 0), deform=face)
    if eyes:
        # place the eye so its front just reaches the socket surface
        hv = np.concatenate([f.ravel() for f in b.faces["head"]])
        HP = b.positions()[np.unique(hv)]
        near = HP[(HP[:, 2] > hj[2]) & (np.hypot(HP[:, 0] - eyex, HP[:, 1] - eyey) < 0.012)]
        zs = np.median(near[:, 2]) if len(near) else J["lEye"][2] + 0.008
        re = 0.0068 * gsc
        J["lEye"] = np.array([eyex, eyey, zs - re * 0.9])
        ne, nl = max(8, M // 2 * 2), max(4, M // 4 + 2)
        th = np.pi * np.arange(1, nl) / nl
        ph = 2 * np.pi * np.arange(ne) / ne
        TH, PH = np.meshgrid(th, ph, indexing="ij")
        sph = np.stack([np.sin(TH) * np.cos(PH), np.cos(TH), np.sin(TH) * np.sin(PH)], -1).reshape(-1, 3)
        pts = np.vstack([sph, [[0, 1, 0], [0, -1, 0]]]) * re + J["lEye"]
        uv = np.stack([np.concatenate([(PH / (2 * np.pi)).ravel(), [0.5, 0.5]]),
                       np.concatenate([(1 - TH / np.pi).ravel(), [1.0, 0.0]])], 1)
        ids = b.add(pts, "lEye", uv=uv)
        grid = ids[: (nl - 1) * ne].reshape(nl - 1, ne)
        top, bot = ids[-2], ids[-1]
        fq = []
        for i in range(nl - 2):
            # rows go from top to bottom; ring order about +Y is -phi, so reverse
            a, c2 = grid[i][::-1], grid[i + 1][::-1]
            fq.append(_quad_band(c2, a))
        b.face("lEye", np.concatenate(fq))
        k = np.arange(ne)
        g0 = grid[0][::-1]
        gl = grid[-1][::-1]
        b.face("lEye", np.stack([g0[k], g0[(k + 1) % ne], np.full(ne, top)], 1))
        b.face("lEye", np.stack([gl[(k + 1) % ne], gl[k], np.full(ne, bot)], 1))

    # ---------------------------------------------------------------- left leg
    j0, j1, j2, j3 = J["lThigh"], J["lShin"], J["lFoot"], J["lToe"]
    dth = _unit(j1 - j0)
    dsh = _unit(j2 - j1)
    knee_n = _unit(dth + dsh)
    # thigh: f1 = front, f2 = t x f1 = medial (t points down)
    st = _interp_stations(j0, j1, n_thigh, knee_n, Z,
                          [(0, R(0.058, 0.058, 0.052, 0.052)), (0.10, R(0.057, 0.060, 0.047, 0.055)),
                           (0.30, R(0.052, 0.052, 0.045, 0.050)), (0.60, R(0.045, 0.044, 0.040, 0.042)),
                           (0.85, R(0.037, 0.035, 0.034, 0.034)), (1, R(0.032, 0.032, 0.031, 0.031))], 6)
    for k, s_ in enumerate(st):  # the oblique seam straightens quickly
        s = (k + 1) / 7
        s_.t = _slerp_dir(n_thigh, dth, min(1.0, s / 0.35)) if s < 0.5 else _slerp_dir(dth, knee_n, (s - 0.5) / 0.5 * 0.5)
        s_.c = j0 + (j1 - j0) * s
    knee = _sweep(b, "lThigh", lthigh, st,
                  end=_Station(j1, knee_n, Z, R(0.032, 0.032, 0.031, 0.031)),
                  parent="hip", j_part=j0, child="lShin", j_child=j1, blend=(0.05, 0.04))
    ank_n = _unit(dsh + Y * -1)
    st = _interp_stations(j1, j2, knee_n, ank_n, Z,
                          [(0, R(0.032, 0.032, 0.031, 0.031)), (0.12, R(0.032, 0.036, 0.031, 0.030)),
                           (0.30, R(0.027, 0.042, 0.033, 0.032)), (0.55, R(0.024, 0.031, 0.026, 0.025)),
                           (0.82, R(0.020, 0.021, 0.020, 0.019)), (1, R(0.021, 0.021, 0.019, 0.019))], 6)
    ankle = _sweep(b, "lShin", knee, st,
                   end=_Station(j2, ank_n, Z, R(0.021, 0.021, 0.019, 0.019)),
                   parent="lThigh", j_part=j1, child="lFoot", j_child=j2, blend=(0.04, 0.03))

    # foot: bent tube ankle -> heel corner -> ball; shape frame f1 = lateral (+X),
    # f2 = t x X (dorsal side), radii = (lateral, medial, dorsal, plantar)
    def sole(pts):
        out = pts.copy()
        out[:, 1] = np.maximum(out[:, 1], 0.0)
        return out

    toe_n = Z
    foot_st = [
        _Station(np.array([j2[0], 0.033, -0.004]), _unit(np.array([0, -0.85, 0.5])), X,
                 R(0.021, 0.022, 0.023, 0.033), 2.3),
        _Station(np.array([j2[0] + 0.0008, 0.027, 0.016]), _unit(np.array([0, -0.45, 1.0])), X,
                 R(0.023, 0.025, 0.021, 0.028), 2.5),
        _Station(np.array([j2[0] + 0.002, 0.021, 0.040]), _unit(np.array([0, -0.22, 1.0])), X,
                 R(0.025, 0.027, 0.017, 0.021), 2.6),
        _Station(np.array([j2[0] + 0.003, 0.017, 0.064]), _unit(np.array([0, -0.12, 1.0])), X,
                 R(0.027, 0.028, 0.013, 0.016), 2.6),
    ]
    ball = _sweep(b, "lFoot", ankle, foot_st,
                  end=_Station(j3, toe_n, X, R(0.028, 0.028, 0.0118, 0.0118), 2.6),
                  parent="lShin", j_part=j2, child="lToe", j_child=j3, blend=(0.03, 0.015),
                  deform=sole)
    toe_st = [_Station(j3 + np.array([-0.001, -0.001, 0.012]), Z, X, R(0.026, 0.027, 0.0105, 0.0110), 2.6),
              _Station(j3 + np.array([-0.002, -0.0015, 0.020]), Z, X, R(0.023, 0.025, 0.0090, 0.0100), 2.6)]
    _sweep(b, "lToe", ball, toe_st, cap=dict(length=0.010, n=3), parent="lFoot", j_part=j3,
           blend=(0.012, 0), deform=sole)

    # ---------------------------------------------------------------- left arm
    # arm rings: f1 = up (+Y), f2 = t x f1 = front (+Z); radii (up, down, front, back)
    jsh, jel, jwr = J["lShldr"], J["lForeArm"], J["lHand"]
    darm = _unit(jel - jsh)
    dfa = _unit(jwr - jel)
    el_n = _unit(darm + dfa)
    if collars:
        jc = J["lCollar"]
        sh_n = _unit(_unit(jsh - jc) + darm)
        st = _interp_stations(jc, jsh, n_col, sh_n, Y,
                              [(0, R(0.039, 0.039, 0.034, 0.034)), (0.5, R(0.036, 0.036, 0.033, 0.033)),
                               (1, R(0.031, 0.031, 0.030, 0.030))], 2)
        shoulder = _sweep(b, "lCollar", lcol, st,
                          end=_Station(jsh, sh_n, Y, R(0.031, 0.031, 0.030, 0.030)),
                          parent="chest", j_part=jc, child="lShldr", j_child=jsh, blend=(0.02, 0.02))
        sh_parent = "lCollar"
    else:
        shoulder = lcol
        sh_n = X
        sh_parent = "chest"
    st = _interp_stations(jsh, jel, sh_n, el_n, Y,
                          [(0, R(0.031, 0.031, 0.030, 0.030)), (0.12, R(0.033, 0.030, 0.032, 0.031)),
                           (0.35, R(0.028, 0.027, 0.029, 0.027)), (0.60, R(0.025, 0.027, 0.026, 0.025)),
                           (0.85, R(0.022, 0.023, 0.023, 0.022)), (1, R(0.021, 0.021, 0.022, 0.022))], 6)
    elbow = _sweep(b, "lShldr", shoulder, st,
                   end=_Station(jel, el_n, Y, R(0.021, 0.021, 0.022, 0.022)),
                   parent=sh_parent, j_part=jsh, child="lForeArm", j_child=jel, blend=(0.035, 0.03))
    st = _interp_stations(jel, jwr, el_n, dfa, Y,
                          [(0, R(0.021, 0.021, 0.022, 0.022)), (0.2, R(0.023, 0.022, 0.026, 0.025)),
                           (0.5, R(0.019, 0.018, 0.023, 0.022)), (0.85, R(0.0125, 0.0125, 0.0180, 0.0175)),
                           (1, R(0.0108, 0.0108, 0.0168, 0.0168))], 5)
    wrist = _sweep(b, "lForeArm", elbow, st,
                   end=_Station(jwr, dfa, Y, R(0.0108, 0.0108, 0.0168, 0.0168)),
                   parent="lShldr", j_part=jel, child="lHand", j_child=jwr, blend=(0.03, 0.02))

    if fingers:
        rings = {}
        for f in FINGERS:
            pts, dirs, r = F[f]
            names = [f"l{f}{k}" for k in (1, 2, 3)]
            ref = _unit(np.array([0.0, 1.0, -0.35])) if f == "Thumb" else Y
            t0 = dirs[0]
            rings[f] = _seam_ring(b, pts[0], t0, ref, ref, R(r * 0.95, r * 0.95, r * 1.08, r * 1.08),
                                  MF, "lHand", names[0])
        kids = [rings[f] for f in FINGERS]
        _junction(b, "lHand", wrist, "lHand", "lForeArm", kids, [f"l{f}1" for f in FINGERS], -Z, 1,
                  stations=(), n_loft=4, alpha=(0.35, 0.35), start_blend=0.0,
                  ridge_drop=None)
        for f in FINGERS:
            pts, dirs, r = F[f]
            names = [f"l{f}{k}" for k in (1, 2, 3)]
            ref = _unit(np.array([0.0, 1.0, -0.35])) if f == "Thumb" else Y
            prev = rings[f]
            tap = (1.0, 0.88, 0.78, 0.70) if f != "Thumb" else (1.0, 0.84, 0.78, 0.70)
            for k in range(3):
                a, c = pts[k], pts[k + 1]
                rk0, rk1 = r * tap[k], r * tap[k + 1]
                sym = lambda rr: R(rr * 0.95, rr * 0.95, rr * 1.08, rr * 1.08)  # noqa: E731
                nxt = _unit(dirs[k] + dirs[k + 1]) if k < 2 else dirs[k]
                prv = _unit(dirs[k - 1] + dirs[k]) if k else dirs[0]
                mid = []
                for s in (0.33, 0.67):  # slight pad on the palmar side
                    rr = rk0 * (1 - s) + rk1 * s
                    bump = np.sin(np.pi * s)
                    mid.append(_Station(a + (c - a) * s, _slerp_dir(prv, nxt, s), ref,
                                        R(rr * 0.95 + 0.0004 * bump, rr * 0.95 + 0.0007 * bump,
                                          rr * 1.08, rr * 1.08)))
                if k < 2:
                    prev = _sweep(b, names[k], prev, mid, end=_Station(c, nxt, ref, sym(rk1)),
                                  parent="lHand" if k == 0 else names[k - 1], j_part=a,
                                  child=names[k + 1], j_child=c,
                                  blend=(0.3 * np.linalg.norm(c - a), 0.3 * np.linalg.norm(c - a)))
                else:
                    _sweep(b, names[k], prev, mid + [_Station(c, dirs[k], ref, sym(rk1))],
                           cap=dict(length=r * 0.75, n=2), parent=names[k - 1], j_part=a,
                           blend=(0.3 * np.linalg.norm(c - a), 0))
    else:
        # mitten: flat palm and fingers-together, closed at the tip
        ln = 0.108 * armf
        st = [_Station(jwr + X * ln * s, X, Y, R(*rr), 2.4) for s, rr in
              ((0.15, (0.0125, 0.0110, 0.0200, 0.0190)), (0.40, (0.0120, 0.0100, 0.0235, 0.0215)),
               (0.62, (0.0085, 0.0080, 0.0225, 0.0205)), (0.82, (0.0068, 0.0063, 0.0200, 0.0180)))]
        _sweep(b, "lHand", wrist, st, cap=dict(length=0.14 * ln, n=3), parent="lForeArm",
               j_part=jwr, blend=(0.02, 0))

    # ---------------------------------------------------------------- mirror
    left = [p for p in present if p[0] == "l" and p[1].isupper()]
    premap = {int(a): int(c) for a, c in zip(lthigh.ids, rthigh_ids)}
    premap.update({int(a): int(c) for a, c in zip(lcol.ids, rcol_ids)})
    b.mirror(left, premap)
    for p in list(J):
        if p[0] == "l" and p[1].isupper():
            J["r" + p[1:]] = J[p] * np.array([-1.0, 1.0, 1.0])
    J = {p: J[p] for p in present}
    return b, J, present


# --------------------------------------------------------------------------
# posing
# --------------------------------------------------------------------------

def _fk(joints, present, rotvecs):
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
        # right arm raised forward, left knee bent, head turned a little
        down = _unit(np.array([-np.cos(a), -np.sin(a), 0.0]))
        fwd = _unit(np.array([-0.12, 0.30, 0.95]))
        ax = np.cross(down, fwd)
        ang = np.arccos(np.clip(down @ fwd, -1, 1))
        return {"rShldr": tuple(_unit(ax) * ang), "rForeArm": (-0.25, 0.0, 0.0),
                "lShldr": (0.15, 0, 0.10), "lForeArm": (-0.35, 0, 0),
                "lThigh": (-0.55, -0.06, 0), "lShin": (1.05, 0, 0), "lFoot": (0.25, 0, 0),
                "neck": (0.05, 0.12, 0), "head": (0.06, 0.35, 0.04),
                "chest": (0, -0.05, 0.03)}
    raise ValueError(f"unknown pose {name!r}; known: rest, arms_raised, seated, mid_stride, sample_posed")


POSES = {n: preset_pose(n, "A") for n in ("rest", "arms_raised", "seated", "mid_stride")}


def _apply_pose(b, J, present, base, user):
    X0 = b.positions()
    tag = b.T[0]
    w = b.W[0]
    names = b.names
    Jr = np.array([J.get(n, np.zeros(3)) for n in names])
    # two FK passes: rest-pose offsets (A arms), then the user pose
    W1, T1 = _fk(J, present, base)
    J1 = {p: W1[p].apply(J[p]) + T1[p] for p in present}
    W2, T2 = _fk(J1, present, user)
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


# --------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------

@dataclass
class SyntheticFigure:
    """A generated figure.  See the module docstring for the representation."""
    vertices: np.ndarray
    faces: list
    groups: list
    joints: dict
    height: float
    units: str
    up: str
    texcoords: np.ndarray | None = None
    normals: np.ndarray | None = None
    parents: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    @property
    def parts(self):
        return [g for g, _ in self.groups]

    def part_faces(self, part):
        for g, idx in self.groups:
            if g == part:
                return [self.faces[i] for i in idx]
        raise KeyError(part)

    def part_vertices(self, part):
        """Sorted unique vertex indices used by ``part``'s faces."""
        return np.unique(np.concatenate(self.part_faces(part)))

    def triangles(self):
        """(m, 3) triangles (quads split 0-1-2, 0-2-3) and their part per row."""
        tris, owner = [], []
        for g, idx in self.groups:
            for i in idx:
                f = self.faces[i]
                for k in range(1, len(f) - 1):
                    tris.append((f[0], f[k], f[k + 1]))
                    owner.append(g)
        return np.array(tris, dtype=np.int64), owner


def _vertex_normals(V, faces):
    N = np.zeros_like(V)
    by = {}
    for f in faces:
        by.setdefault(len(f), []).append(f)
    for k, fs in by.items():
        F = np.array(fs)
        for j in range(1, k - 1):
            a, b_, c = V[F[:, 0]], V[F[:, j]], V[F[:, j + 1]]
            n = np.cross(b_ - a, c - a)
            for col in (0, j, j + 1):
                np.add.at(N, F[:, col], n)
    ln = np.linalg.norm(N, axis=1, keepdims=True)
    return N / np.where(ln > 0, ln, 1.0)


def make_figure(height=1.75, units="m", welded=True, collars=True, fingers=True, eyes=True,
                arms="A", pose=None, segments=16, texcoords=False, normals=False, quads=True,
                seed=None, up="y"):
    """Generate a synthetic segmented figure.

    height: stature in metres (the rest figure's extent along the height axis);
    units: output units ('m', 'dm', 'cm', 'mm', 'in', 'pnu'; 1 pnu = 2.62128 m);
    welded: share seam vertices between neighbouring parts (else coincident
    duplicates); collars/fingers/eyes: include those parts (without fingers the
    hands are mittens, without collars the shoulders attach to the chest);
    arms: rest pose of the arms, 'A' (45 degrees down) or 'T' (horizontal);
    pose: dict part -> rotation vector (radians, world frame of the rest pose,
    about the part's joint, inherited by descendants) or a preset name
    ('rest', 'arms_raised', 'seated', 'mid_stride', 'sample_posed');
    segments: vertices around a limb ring (even, >= 8; torso and head use
    2x, fingers segments/2); texcoords/normals: also produce vt / vn;
    quads: tube faces as quads (else triangles); seed: None for the standard
    proportions, an int for a small deterministic variation; up: 'y' or 'z'.
    """
    if units not in UNITS:
        raise ValueError(f"units must be one of {sorted(UNITS)}")
    if arms not in ("A", "T"):
        raise ValueError("arms must be 'A' or 'T'")
    if up not in ("y", "z"):
        raise ValueError("up must be 'y' or 'z'")
    segments = max(8, int(segments) // 2 * 2)
    rng = np.random.default_rng(seed) if seed is not None else None
    b, J, present = _build_rest(segments, collars, fingers, eyes, rng)
    b.consolidate()
    # normalise the stature (rest T-pose extent, feet on the ground)
    P = b.positions()
    ymin, ymax = P[:, 1].min(), P[:, 1].max()
    sc = height / (ymax - ymin)
    off = np.array([0.0, -ymin, 0.0])
    b.P = [(P + off) * sc]
    J = {p: (v + off) * sc for p, v in J.items()}
    # rest-pose arms and the user pose
    base = {}
    if arms == "A":
        a0 = 0.10 if collars else 0.0
        sh = np.pi / 4 - a0
        if collars:
            base.update({"lCollar": (0, 0, -a0), "rCollar": (0, 0, a0)})
        base.update({"lShldr": (0, 0, -sh), "rShldr": (0, 0, sh)})
    if isinstance(pose, str) or pose is None:
        pose_name = pose or "rest"
        user = preset_pose(pose, arms)
    else:
        pose_name = "custom"
        user = {k: tuple(np.asarray(v, float)) for k, v in pose.items()}
        unknown = set(user) - set(PART_ORDER)
        if unknown:
            raise ValueError(f"unknown parts in pose: {sorted(unknown)}")
    Xp, Jp = _apply_pose(b, J, present, base, {k: v for k, v in user.items() if k in present})
    # drop to the floor
    dy = Xp[:, 1].min()
    Xp[:, 1] -= dy
    Jp = {p: v - np.array([0.0, dy, 0.0]) for p, v in Jp.items()}

    # faces in file order, vertices renumbered by first use
    order_parts = [p for p in PART_ORDER if p in present]
    face_list, owners = [], []
    for p in order_parts:
        for arr in b.faces[p]:
            if not quads and arr.shape[1] == 4:
                arr = np.stack([arr[:, [0, 1, 2]], arr[:, [0, 2, 3]]], 1).reshape(-1, 3)
            face_list.append(arr)
            owners.extend([p] * len(arr))
    # keep the fan/quad structure per part: flatten to a list of faces
    flat = [f for arr in face_list for f in arr]
    if welded:
        allv = np.concatenate([f for f in flat])
        _, first = np.unique(allv, return_index=True)
        used_sorted = allv[np.sort(first)]
        remap = np.full(b.n, -1, dtype=np.int64)
        remap[used_sorted] = np.arange(len(used_sorted))
        src = used_sorted
        faces = [remap[f] for f in flat]
    else:
        src_l, faces = [], []
        cnt = 0
        i0 = 0
        for p in order_parts:
            pf = []
            while i0 < len(flat) and owners[i0] == p:
                pf.append(flat[i0])
                i0 += 1
            allv = np.concatenate(pf)
            _, first = np.unique(allv, return_index=True)
            used = allv[np.sort(first)]
            remap = np.full(b.n, -1, dtype=np.int64)
            remap[used] = cnt + np.arange(len(used))
            cnt += len(used)
            src_l.append(used)
            faces.extend(remap[f] for f in pf)
        src = np.concatenate(src_l)
    counts = {p: 0 for p in order_parts}
    for o in owners:
        counts[o] += 1
    groups = []
    k = 0
    for p in order_parts:
        groups.append((p, np.arange(k, k + counts[p])))
        k += counts[p]

    f_units = UNITS[units]
    V = Xp * f_units
    Jo = {p: Jp[p] * f_units for p in order_parts}
    if up == "z":
        mz = lambda a: np.stack([a[..., 0], -a[..., 2], a[..., 1]], -1)  # noqa: E731
        V = mz(V)
        Jo = {p: mz(v) for p, v in Jo.items()}
    # normals on the welded mesh (smooth across seams), then gathered
    Nw = None
    if normals:
        Vw = Xp * f_units
        if up == "z":
            Vw = mz(Vw)
        Nw = _vertex_normals(Vw, flat)
    ax = 2 if up == "z" else 1
    Vout = V[src]
    fig = SyntheticFigure(
        vertices=np.ascontiguousarray(Vout),
        faces=faces,
        groups=groups,
        joints=Jo,
        height=float(Vout[:, ax].max() - Vout[:, ax].min()),
        units=units,
        up=up,
        texcoords=None,
        normals=Nw[src] if Nw is not None else None,
        parents={p: present_parent(p, present) for p in order_parts},
        options=dict(height=height, units=units, welded=welded, collars=collars,
                     fingers=fingers, eyes=eyes, arms=arms, pose=pose_name,
                     segments=segments, texcoords=texcoords, normals=normals,
                     quads=quads, seed=seed, up=up),
    )
    if texcoords:
        uvt = b.UV[0][src]
        tile = uvt[:, 0].astype(int)
        tu, tv = tile % 8, tile // 8
        fig.texcoords = np.stack([(tu + 0.05 + 0.9 * uvt[:, 1]) / 8.0,
                                  (tv + 0.05 + 0.9 * uvt[:, 2]) / 8.0], 1)
    return fig


def _fmt(arr, prefix, fmt):
    arr = np.round(np.asarray(arr, float), 6) + 0.0
    row = prefix + " " + " ".join([fmt] * arr.shape[1])
    return "\n".join(row % tuple(r) for r in arr.tolist())


def write_obj(fig, path):
    """Write a Poser-style OBJ: header, all v (vt, vn) lines, then one ``g``
    group per part with its ``f`` lines (1-based indices)."""
    lines = ["# poser2hanim synthetic figure (Poser-style segmented OBJ)",
             "# " + _options_text(fig),
             f"# {len(fig.vertices)} vertices, {len(fig.faces)} faces, {len(fig.groups)} parts, "
             f"units {fig.units}, up +{fig.up.upper()}"]
    out = ["\n".join(lines), _fmt(fig.vertices, "v", "%.6f")]
    has_vt = fig.texcoords is not None
    has_vn = fig.normals is not None
    if has_vt:
        out.append(_fmt(fig.texcoords, "vt", "%.6f"))
    if has_vn:
        out.append(_fmt(fig.normals, "vn", "%.6f"))
    for part, idx in fig.groups:
        gl = [f"g {part}"]
        for i in idx:
            f = fig.faces[i] + 1
            if has_vt and has_vn:
                gl.append("f " + " ".join(f"{k}/{k}/{k}" for k in f.tolist()))
            elif has_vt:
                gl.append("f " + " ".join(f"{k}/{k}" for k in f.tolist()))
            elif has_vn:
                gl.append("f " + " ".join(f"{k}//{k}" for k in f.tolist()))
            else:
                gl.append("f " + " ".join(str(k) for k in f.tolist()))
        out.append("\n".join(gl))
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(out) + "\n")


def _options_text(fig):
    o = fig.options
    keys = ("height", "units", "welded", "collars", "fingers", "eyes", "arms", "pose",
            "segments", "texcoords", "normals", "quads", "seed", "up")
    return ", ".join(f"{k}={o[k]}" for k in keys if k in o)


def write_truth(fig, path):
    """Write the truth JSON (same layout as shared/models/*/truth.json)."""
    d = {
        "units": fig.units,
        "height": round(float(fig.height), 6),
        "up": "+" + fig.up.upper(),
        "joints": {p: [round(float(c), 6) + 0.0 for c in v] for p, v in fig.joints.items()},
        "skip": ["hip"],
        "source": f"poser2hanim synthetic generator ({_options_text(fig)})",
    }
    with open(path, "w", newline="\n") as fh:
        json.dump(d, fh, indent=1)
        fh.write("\n")


SAMPLES = {  # name -> make_figure options of the bundled samples
    "welded": dict(welded=True, units="pnu", texcoords=True, normals=True, segments=14),
    "unwelded": dict(welded=False, units="m", segments=14),
    "posed": dict(welded=True, units="cm", pose="sample_posed", segments=20, seed=2),
    "simple": dict(welded=True, units="m", collars=False, fingers=False, eyes=False, arms="T",
                   segments=20, seed=3),
}


def write_samples(outdir):
    os.makedirs(outdir, exist_ok=True)
    out = []
    for name, opts in SAMPLES.items():
        fig = make_figure(**opts)
        write_obj(fig, os.path.join(outdir, name + ".obj"))
        write_truth(fig, os.path.join(outdir, name + ".truth.json"))
        out.append((name, len(fig.vertices), len(fig.faces)))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m converter.synthetic",
                                 description="Write the synthetic sample figures (OBJ + truth JSON).")
    ap.add_argument("outdir", help="output directory, e.g. samples/")
    args = ap.parse_args(argv)
    for name, nv, nf in write_samples(args.outdir):
        print(f"{name}: {nv} vertices, {nf} faces")
    return 0


if __name__ == "__main__":
    sys.exit(main())
