"""Level-of-detail meshes by vertex clustering, with a measured geometric error.

The mesh's bounding box is cut into ``cells`` cubes along its longest side; all vertices in one
cube merge into one (the mean position, the normalised mean normal, the mean texcoord), and the
triangles whose corners fall into fewer than three cubes vanish.  The error reported is the
largest distance any original vertex moved, so a renderer can choose, per entity, the coarsest
level whose error covers less than half a pixel on screen.

    MeshData in and out; error in the mesh's own units.
"""

from __future__ import annotations

import numpy as np

from engine.core.mesh import MeshData
from engine.core.normals import normalize


def cluster_simplify(mesh: MeshData, cells: int) -> tuple[MeshData, float]:
    """The mesh clustered on a grid of ``cells`` along its longest side, and its error."""
    p = mesh.positions
    lo = p.min(axis=0)
    size = float(np.ptp(p, axis=0).max()) or 1.0
    step = size / cells
    key3 = np.minimum(((p - lo) / step).astype(np.int64), cells - 1)
    key = (key3[:, 0] * (cells + 1) + key3[:, 1]) * (cells + 1) + key3[:, 2]
    cluster_keys, cluster = np.unique(key, return_inverse=True)
    count = np.bincount(cluster).astype(np.float64)

    def mean(values):
        return np.stack([np.bincount(cluster, values[:, k]) for k in range(values.shape[1])],
                        axis=1) / count[:, None]

    positions = mean(p)
    normals = normalize(mean(mesh.normals))[0] if mesh.normals is not None else None
    texcoords = mean(mesh.texcoords) if mesh.texcoords is not None else None
    tri = cluster[mesh.indices]
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[keep]
    if len(tri):  # drop triangles that became duplicates of one another
        canonical = np.sort(tri, axis=1)
        _, first = np.unique(canonical, axis=0, return_index=True)
        tri = tri[np.sort(first)]
    error = float(np.linalg.norm(p - positions[cluster], axis=1).max())
    return MeshData(positions, tri, normals, texcoords), error


def lod_chain(mesh: MeshData, cells=(16, 8, 4, 2), min_ratio: float = 0.6):
    """Coarser versions of ``mesh``: [(MeshData, error), ...], finest first, each keeping fewer
    than ``min_ratio`` of the previous level's triangles (levels that save little are skipped)."""
    out, previous = [], mesh.triangle_count
    for c in cells:
        simple, error = cluster_simplify(mesh, c)
        if 0 < simple.triangle_count <= min_ratio * previous:
            out.append((simple, error))
            previous = simple.triangle_count
    return out
