"""``plane LENGTH DIVISIONS``: a square in the XZ plane, centred, facing +Y.

Grid vertex (i, j): x = i*L/N - L/2 (i along X), z = j*L/N - L/2, as in the original generator.

Texcoords ("readable", the rule of every flat face looking up): seen from above with -Z at the
top, the whole image upright -- s = x/L + 1/2, t = 1/2 - z/L.  That is also the mapping the
teacher's screenshots show (docs/REFERENCES.md).  ``--uv original``: the original generator's
(j/N, i/N), s along +Z and t along +X, which turns the picture a quarter turn.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import flat_texcoords, grid_triangles


@primitive(
    "plane", "square in the XZ plane, centred at the origin, facing +Y",
    Float("length", "side length"),
    Int("divisions", "cells along each side"),
    estimate=lambda length, divisions: ((divisions + 1) ** 2, 2 * divisions**2),
    original_uv=True,
)
def plane(length: float, divisions: int, uv: str = "readable") -> MeshData:
    n = divisions
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    positions = np.stack([i * length / n - length / 2, np.zeros(i.size), j * length / n - length / 2], 1)
    normals = np.tile([0.0, 1.0, 0.0], (i.size, 1))
    if uv == "original":
        texcoords = np.stack([j / n, i / n], axis=1)
    else:
        texcoords = flat_texcoords(positions[:, [0, 2]], True, length)
    # d/di x d/dj = X x Z = -Y, so flip to face +Y.
    return MeshData(positions, grid_triangles(n, n, flip=True), normals, texcoords)
