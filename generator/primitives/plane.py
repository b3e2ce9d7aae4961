"""``plane LENGTH DIVISIONS``: a square in the XZ plane, centred, facing +Y.

Grid vertex (i, j): x = i*L/N - L/2 (i along X), z = j*L/N - L/2; texcoord (j/N, i/N), so s runs
along +Z and t along +X, as in the original generator.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles


@primitive(
    "plane", "square in the XZ plane, centred at the origin, facing +Y",
    Float("length", "side length"),
    Int("divisions", "cells along each side"),
    estimate=lambda length, divisions: ((divisions + 1) ** 2, 2 * divisions**2),
)
def plane(length: float, divisions: int) -> MeshData:
    n = divisions
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    positions = np.stack([i * length / n - length / 2, np.zeros(i.size), j * length / n - length / 2], 1)
    normals = np.tile([0.0, 1.0, 0.0], (i.size, 1))
    texcoords = np.stack([j / n, i / n], axis=1)
    # d/di x d/dj = X x Z = -Y, so flip to face +Y.
    return MeshData(positions, grid_triangles(n, n, flip=True), normals, texcoords)
