"""How far a level of detail lies from its mesh, measured on both surfaces.

A vertex-clustering level (simplify.py) comes with a bound: the largest distance any vertex
moved.  It holds, but it is about a cluster cell's size even where the surface barely changed
-- a vertex that slides along a sphere moves far and changes nothing -- so it kept the 960
triangles of a unit sphere on screen where 252 are within the same half pixel (bound 0.33,
measured 0.028).  This measures the surfaces instead, as Metro does: the distance from samples
of each to the other -- the mesh's vertices and triangle centroids, the level's vertices, edge
midpoints and centroids -- and the largest of them, a two-sided Hausdorff distance.

Each sample is measured against the triangles of the other surface that touch its clusters only
(its own cluster's for a vertex, its corners' for the rest), so every sample's distance is at
least its distance to the whole other surface: no sample is under-measured.  Between the
samples the distance can still be larger, by up to the spacing of the samples, so the result is
an estimate; engine.ecs.frame uses it only for frames drawn while the camera moves, and a view
at rest keeps the bound.  A sample with no triangle to measure against (a cluster whose surface
collapsed) gives inf: the level keeps its bound.

The work is cut into slices of about a given number of point-triangle pairs (:meth:`step`), so a
window spreads it over frames: a 2000-triangle mesh's five levels are about 10^6 pairs.
"""

from __future__ import annotations

import numpy as np

from engine.core.mesh import MeshData


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.stack([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                     u[0] * v[1] - u[1] * v[0]])


def _segment2(pu: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Squared distance from points (p - u) to the segments u -> u + uv (zero-length too)."""
    t = np.clip(_dot(pu, uv) / np.maximum(_dot(uv, uv), 1e-300), 0.0, 1.0)
    q = pu - t * uv
    return _dot(q, q)


def _distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`point_triangle_distance` on coordinate-first (3, n) arrays: rows of contiguous
    coordinates make every step one plain array operation (twice as fast as (n, 3) rows)."""
    ab, bc, ca = b - a, c - b, a - c
    pa, pb, pc = p - a, p - b, p - c
    edges = np.minimum(np.minimum(_segment2(pa, ab), _segment2(pb, bc)), _segment2(pc, ca))
    n = _cross(ab, bc)
    nn = _dot(n, n)
    flat = nn > 0
    inside = (flat & (_dot(_cross(ab, pa), n) >= 0) & (_dot(_cross(bc, pb), n) >= 0)
              & (_dot(_cross(ca, pc), n) >= 0))
    h = _dot(pa, n)
    plane = h * h / np.where(flat, nn, 1.0)
    return np.sqrt(np.where(inside, np.minimum(plane, edges), edges))


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray,
                            c: np.ndarray) -> np.ndarray:
    """(n,) distance from each point p to the triangle (a, b, c) of its row, all (n, 3).

    The distance to the plane where the point projects inside the triangle, else to the nearest
    of its three edges; a triangle of no area (collinear or coincident corners) is its edges,
    so the answer is finite for every finite input."""
    return _distance(*(np.ascontiguousarray(np.asarray(x, np.float64).T) for x in (p, a, b, c)))


def _by_key(keys: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR of ``keys`` (m,) in [0, count): (start (count + 1,), positions sorted by key)."""
    order = np.argsort(keys, kind="stable")
    return np.searchsorted(keys[order], np.arange(count + 1)), order


class _Side:
    """Samples of one surface with the triangles of the other each is measured against:
    ``owner`` (e,) sample of each (sample, cluster) entry, ascending; ``group`` its cluster;
    ``start``/``members``: per cluster, the other surface's triangles touching it."""

    def __init__(self, points, owner, group, start, members, triangles):
        self.count = len(points)
        self.points = np.ascontiguousarray(points.T)                      # (3, n)
        self.triangles = np.ascontiguousarray(triangles.transpose(1, 2, 0))  # (corner, 3, t)
        self.owner, self.group, self.start, self.members = owner, group, start, members
        counts = start[group + 1] - start[group]
        self.counts = counts
        # entries per sample, and the pairs before each sample (to cut slices between samples)
        self.first_entry = np.searchsorted(owner, np.arange(self.count + 1))
        self.pairs_before = np.concatenate([[0], np.cumsum(counts)])[self.first_entry]

    def measure(self, lo: int, hi: int) -> float:
        """The largest, over samples lo..hi-1, of each one's distance (inf: one with none)."""
        e0, e1 = self.first_entry[lo], self.first_entry[hi]
        owner, group, counts = self.owner[e0:e1], self.group[e0:e1], self.counts[e0:e1]
        total = int(counts.sum())
        if total == 0:
            return np.inf if hi > lo else 0.0
        sample = np.repeat(owner, counts)
        offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        tri = self.triangles[:, :, self.members[np.repeat(self.start[group], counts) + offset]]
        d = _distance(self.points[:, sample], tri[0], tri[1], tri[2])
        heads = np.flatnonzero(np.concatenate([[True], sample[1:] != sample[:-1]]))
        nearest = np.minimum.reduceat(d, heads)
        if len(heads) < hi - lo:  # a sample whose clusters touch no triangle of the other
            return np.inf
        return float(nearest.max())


class SurfaceDistance:
    """The measurement of ``level`` against ``mesh``, whose vertex i went into the level's
    vertex ``cluster[i]``; :meth:`step` it until :attr:`done`, then read :attr:`value`."""

    def __init__(self, mesh: MeshData, level: MeshData, cluster: np.ndarray):
        pos, idx = mesh.positions, mesh.indices
        spos, sidx = level.positions, level.indices
        scale = float(np.abs(pos).max(initial=0.0))
        self._scale = scale if 0.0 < scale < np.inf else 1.0
        pos, spos = pos / self._scale, spos / self._scale  # no square below overflows
        k = len(spos)
        corners = cluster[idx]                                  # (t, 3) clusters
        level_start, level_tris = _by_key(sidx.ravel(), k)
        mesh_start, mesh_tris = _by_key(corners.ravel(), k)
        level_tris //= 3   # a flat corner position -> its triangle
        mesh_tris //= 3
        used = np.flatnonzero(np.bincount(idx.ravel(), minlength=len(pos)))
        nt = len(idx)
        # the mesh's vertices (their own cluster) and centroids (their corners' clusters)
        self._sides = [_Side(
            np.concatenate([pos[used], pos[idx].mean(axis=1)]),
            np.concatenate([np.arange(len(used)), np.repeat(np.arange(nt) + len(used), 3)]),
            np.concatenate([cluster[used], corners.ravel()]),
            level_start, level_tris, spos[sidx])]
        if len(sidx):
            lused = np.flatnonzero(np.bincount(sidx.ravel(), minlength=k))
            tri = spos[sidx]
            mids = ((tri + tri[:, [1, 2, 0]]) / 2).reshape(-1, 3)
            ends = np.stack([sidx, sidx[:, [1, 2, 0]]], axis=-1).reshape(-1)
            m, n = len(lused), len(sidx)
            self._sides.append(_Side(
                np.concatenate([spos[lused], mids, tri.mean(axis=1)]),
                np.concatenate([np.arange(m), np.repeat(np.arange(3 * n) + m, 2),
                                np.repeat(np.arange(n) + m + 3 * n, 3)]),
                np.concatenate([lused, ends, sidx.ravel()]),
                mesh_start, mesh_tris, pos[idx]))
        self._value = 0.0 if len(sidx) else np.inf  # a level with no triangles: nothing kept
        self._side, self._next = 0, 0
        #: point-triangle pairs in all, and measured so far
        self.pairs = int(sum(side.pairs_before[-1] for side in self._sides))
        self.pairs_done = 0

    @property
    def value(self) -> float:
        """The largest distance measured so far (in the mesh's units; inf: not measurable)."""
        return self._value * self._scale

    @property
    def done(self) -> bool:
        return self._side >= len(self._sides) or not np.isfinite(self._value)

    def step(self, pairs: int) -> bool:
        """Measure about ``pairs`` more point-triangle pairs (whole samples, at least one);
        True once the measurement is complete."""
        while not self.done and pairs > 0:
            side = self._sides[self._side]
            lo = self._next
            limit = side.pairs_before[lo] + pairs
            hi = max(lo + 1, int(np.searchsorted(side.pairs_before, limit, side="right")) - 1)
            hi = min(hi, side.count)
            self._value = max(self._value, side.measure(lo, hi))
            done = int(side.pairs_before[hi] - side.pairs_before[lo])
            self.pairs_done += done
            pairs -= max(done, 1)
            self._next = hi
            if hi >= side.count:
                self._side, self._next = self._side + 1, 0
        return self.done

    def measure(self) -> float:
        """The whole measurement at once."""
        while not self.step(1 << 20):
            pass
        return self.value
