"""Level-of-detail meshes by vertex clustering, with a bound of their geometric error.

The mesh's bounding box is cut into ``cells`` cubes along its longest side; all vertices in one
cube merge into one (where the planes of its triangles meet best, else the mean position; the
normalised mean normal, the mean texcoord), and the triangles whose corners fall into fewer than
three cubes vanish.  The error reported is the
largest distance any original vertex moved, so a renderer can choose, per entity, the coarsest
level whose error covers less than half a pixel on screen.  That bound holds but is about a
cell's size even where the surface barely changed; each level also keeps which cluster every
vertex went into, from which engine.core.surface_error measures the surfaces' real distance.

    MeshData in and out; error in the mesh's own units.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from engine.core.mesh import MeshData
from engine.core.normals import normalize


class Level(NamedTuple):
    """A coarser level of a mesh: its mesh, its error bound, per vertex of the mesh the
    level's vertex it went into, and the cells it was made with (``clusters(mesh, cells)``
    gives ``cluster`` again, for whoever does not keep it)."""

    mesh: MeshData
    error: float
    cluster: np.ndarray
    cells: int


def clusters(mesh: MeshData, cells: int) -> np.ndarray:
    """Per vertex of ``mesh``, its cluster on a grid of ``cells`` (the level's vertex)."""
    return _clustered(mesh, cells)[0]


def cluster_simplify(mesh: MeshData, cells: int) -> tuple[MeshData, float]:
    """The mesh clustered on a grid of ``cells`` along its longest side, and its error."""
    level = cluster_level(mesh, cells)
    return level.mesh, level.error


def cluster_level(mesh: MeshData, cells: int) -> Level:
    """:func:`cluster_simplify` with the vertices' clusters."""
    return _level(mesh, *_clustered(mesh, cells), cells)


def _clustered(mesh: MeshData, cells: int) -> tuple[np.ndarray, np.ndarray]:
    """(per vertex its cluster, the level's triangles): all the level's topology, cheap, so
    that a level too close to the one before is skipped before its vertices are made."""
    p = mesh.positions
    lo = p.min(axis=0)
    size = float(np.ptp(p, axis=0).max()) or 1.0
    step = size / cells
    key3 = np.minimum(((p - lo) / step).astype(np.int64), cells - 1)
    key = (key3[:, 0] * (cells + 1) + key3[:, 1]) * (cells + 1) + key3[:, 2]
    cluster = np.unique(key, return_inverse=True)[1].reshape(-1)
    tri = cluster[mesh.indices]
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[keep]
    if len(tri):  # drop triangles that became duplicates of one another
        canonical = np.sort(tri, axis=1)
        _, first = np.unique(canonical, axis=0, return_index=True)
        tri = tri[np.sort(first)]
    return cluster, tri


def _level(mesh: MeshData, cluster: np.ndarray, tri: np.ndarray, cells: int) -> Level:
    p = mesh.positions
    count = np.bincount(cluster).astype(np.float64)

    def mean(values):
        return np.stack([np.bincount(cluster, values[:, k]) for k in range(values.shape[1])],
                        axis=1) / count[:, None]

    positions = _quadric_positions(p, mesh.indices, cluster, mean(p))
    normals = normalize(mean(mesh.normals))[0] if mesh.normals is not None else None
    texcoords = mean(mesh.texcoords) if mesh.texcoords is not None else None
    scale = float(np.abs(p).max(initial=0.0))
    scale = scale if 0.0 < scale < np.inf else 1.0  # lengths in its units: no overflow
    error = float(np.linalg.norm((p - positions[cluster]) / scale, axis=1).max()) * scale
    return Level(MeshData(positions, tri, normals, texcoords), error, cluster, cells)


def _quadric_positions(p: np.ndarray, indices: np.ndarray, cluster: np.ndarray,
                       mean: np.ndarray) -> np.ndarray:
    """Each cluster's vertex where the planes of its triangles meet best (the least sum of
    squared distances to them, weighted by area: Garland and Heckbert's quadric, as
    Lindstrom's clustering uses it), instead of the mean of its vertices, which sinks below a
    curved surface (a sphere's levels lie 2-3x closer to it).  Directions the planes leave
    free (a flat or a cylindrical patch) stay at the mean (eigenvalues under 1e-3 of the
    largest are dropped); a cluster whose point falls outside its vertices' box keeps the
    mean, so no vertex moves further than the cell it is in."""
    k = len(mean)
    scale = float(np.abs(p).max(initial=0.0))
    if not len(indices) or not 0.0 < scale < np.inf:
        return mean
    # in units of the mesh's reach from the origin: no product below overflows or vanishes
    p, centre = p / scale, mean / scale
    a, b, c = p[indices[:, 0]], p[indices[:, 1]], p[indices[:, 2]]
    n = np.cross(b - a, c - a)                       # |n|: twice the area, the weight
    area2 = np.sqrt(np.einsum("ij,ij->i", n, n))
    unit = n / np.maximum(area2, 1e-300)[:, None]
    d = -np.einsum("ij,ij->i", unit, a)
    pairs = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    values = [area2 * unit[:, i] * unit[:, j] for i, j in pairs]
    values += [area2 * d * unit[:, i] for i in range(3)]
    owner = cluster[indices].ravel()                 # each triangle at each of its corners
    sums = [np.bincount(owner, np.repeat(v, 3), minlength=k) for v in values]
    q = np.empty((k, 3, 3))
    for (i, j), total in zip(pairs, sums):
        q[:, i, j] = q[:, j, i] = total
    rhs = -(np.einsum("kij,kj->ki", q, centre) + np.stack(sums[6:], axis=1))
    vals, vecs = np.linalg.eigh(q)
    keep = vals > 1e-3 * vals[:, -1:]
    inverse = np.where(keep, 1.0 / np.where(keep, vals, 1.0), 0.0)
    x = centre + np.einsum("kij,kj->ki", vecs, inverse * np.einsum("kji,kj->ki", vecs, rhs))
    order = np.argsort(cluster, kind="stable")   # every cluster has a vertex: none empty
    starts = np.searchsorted(cluster[order], np.arange(k))
    lo, hi = np.minimum.reduceat(p[order], starts), np.maximum.reduceat(p[order], starts)
    inside = np.isfinite(x).all(axis=1) & ((x >= lo) & (x <= hi)).all(axis=1)
    return np.where(inside[:, None], np.clip(x, lo, hi) * scale, mean)


def lod_chain(mesh: MeshData, cells=(16, 8, 6, 4, 2), min_ratio: float = 0.6) -> list[Level]:
    """Coarser versions of ``mesh``, finest first, each keeping fewer than ``min_ratio`` of the
    previous level's triangles (levels that save little are skipped)."""
    out, previous = [], mesh.triangle_count
    for c in cells:
        cluster, tri = _clustered(mesh, c)
        if 0 < len(tri) <= min_ratio * previous:
            out.append(_level(mesh, cluster, tri, c))
            previous = len(tri)
    return out
