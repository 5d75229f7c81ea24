"""A mesh under construction: vertices tagged for skinning, and faces per part.

Each vertex carries its part, the part whose joint it pivots about, the part whose rotation it
blends towards, the blend weight, and its part's texture tile and (u, v).
"""

from __future__ import annotations

import numpy as np

from .names import PART_ORDER, mirror_name

NO_UV = 0.5  # (u, v) of a vertex given no texture coordinates


class Builder:
    """Vertices, skinning tags and per-part faces, added piece by piece."""

    def __init__(self, present):
        self.present = list(present)
        self.names = list(PART_ORDER)
        self.pidx = {p: i for i, p in enumerate(self.names)}
        self.P, self.T, self.W, self.UV = [], [], [], []
        self.n = 0
        self.faces = {p: [] for p in self.names}

    def add(self, pts, part, pivot=None, target=None, w=0.0, uv=None):
        """Add vertices of ``part`` (pivot and target default to the part); returns their ids."""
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
            uv = np.full((k, 2), NO_UV)
        uvt = np.empty((k, 3))
        uvt[:, 0] = self.pidx[part]
        uvt[:, 1:] = uv
        self.UV.append(uvt)
        return ids

    def face(self, part, arr):
        """Add faces (rows of vertex ids) to ``part``."""
        arr = np.asarray(arr, dtype=np.int64)
        if arr.size:
            self.faces[part].append(arr)

    def positions(self):
        """All vertex positions so far, (n, 3)."""
        return np.concatenate(self.P) if self.P else np.zeros((0, 3))

    def pos(self, ids):
        """The positions of the vertices ``ids``."""
        return self.positions()[ids]

    def consolidate(self):
        """Join the pieces added so far into one array each."""
        self.P = [self.positions()]
        self.T = [np.concatenate(self.T)]
        self.W = [np.concatenate(self.W)]
        self.UV = [np.concatenate(self.UV)]

    def mirror(self, parts, premap):
        """Mirror (x -> -x) all faces of ``parts`` into their l/r twins.

        ``premap`` maps already existing vertex ids (seam rings) to the ids of their mirror
        images; all other vertices are duplicated.
        """
        self.consolidate()
        mapping, new = self._mirror_mapping(parts, premap)
        mirrored_part = np.array([self.pidx[mirror_name(n)] for n in self.names])
        pts = self.P[0][new].copy()
        pts[:, 0] *= -1.0
        self.P.append(pts)
        self.T.append(mirrored_part[self.T[0][new]])
        self.W.append(self.W[0][new].copy())
        uvt = self.UV[0][new].copy()
        uvt[:, 0] = mirrored_part[uvt[:, 0].astype(int)]
        self.UV.append(uvt)
        self.n += len(new)
        for p in parts:
            twin = mirror_name(p)
            for f in self.faces[p]:
                self.faces[twin].append(mapping[f[:, ::-1]])
        self.consolidate()

    def _mirror_mapping(self, parts, premap):
        """Vertex id -> its mirror image's id (-1 where unused), and the vertices to copy."""
        used = np.unique(np.concatenate([f.ravel() for p in parts for f in self.faces[p]]))
        mapping = np.full(self.n, -1, dtype=np.int64)
        pre_k = np.array(list(premap.keys()), dtype=np.int64)
        pre_v = np.array(list(premap.values()), dtype=np.int64)
        if len(pre_k):
            mapping[pre_k] = pre_v
        new = used[mapping[used] < 0]
        mapping[new] = np.arange(self.n, self.n + len(new))
        return mapping, new
