"""``box LENGTH DIVISIONS [multi-textured]``: an axis-aligned cube centred at the origin.

Six separate face grids (sharp edges need their own normals).  Face (i, j) grid vertex is
``corner + ivec*i*L/N + jvec*j*L/N``.  Texture layouts follow the original generator:

* single texture: every face shows the whole image, u along ivec and v along jvec;
* ``multi-textured``: a 4x3 cross (middle row left, front, right, back; top face above the front,
  bottom face below it), face texcoord ``(s0 + i/(4N), t0 + j/(3N))``.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Flag, Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles

X, Y, Z = np.eye(3)
# name: (outward normal, ivec, jvec, multi-texture origin (s0, t0))
FACES = {
    "front": (Z, X, Y, (0.25, 1 / 3)),
    "back": (-Z, X, Y, (0.75, 1 / 3)),
    "right": (X, Y, Z, (0.5, 1 / 3)),
    "left": (-X, Y, Z, (0.0, 1 / 3)),
    "top": (Y, Z, X, (0.25, 2 / 3)),
    "bottom": (-Y, Z, X, (0.25, 0.0)),
}


def _face(length, n, normal, ivec, jvec, origin, multi):
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    corner = (normal - ivec - jvec) * length / 2
    positions = corner + np.outer(i * length / n, ivec) + np.outer(j * length / n, jvec)
    if multi:
        texcoords = np.stack([origin[0] + i / (4 * n), origin[1] + j / (3 * n)], axis=1)
    else:
        texcoords = np.stack([i / n, j / n], axis=1)
    # Triangles face ivec x jvec; flip where that is the inward side.
    flip = np.dot(np.cross(ivec, jvec), normal) < 0
    normals = np.tile(normal, (i.size, 1))
    return MeshData(positions, grid_triangles(n, n, flip=flip), normals, texcoords)


@primitive(
    "box", "axis-aligned cube centred at the origin (optionally with a 4x3 cross texture layout)",
    Float("length", "edge length"),
    Int("divisions", "cells along each edge"),
    Flag("multi-textured", "map the faces onto a 4x3 cross layout instead of the whole image"),
    estimate=lambda length, divisions, multi_textured: (6 * (divisions + 1) ** 2,
                                                        12 * divisions**2),
)
def box(length: float, divisions: int, multi_textured: bool = False) -> MeshData:
    return MeshData.concatenate(
        [_face(length, divisions, *face, multi_textured) for face in FACES.values()]
    )
