"""``box LENGTH DIVISIONS [multi-textured]``: an axis-aligned cube centred at the origin.

Six separate face grids (sharp edges need their own normals).  Face (i, j) grid vertex is
``corner + ivec*i*L/N + jvec*j*L/N`` (the original generator's grids and diagonals).

Texcoords ("readable"): each face is seen from outside with s to the right and t up.  The four
sides have t along +Y; the top is seen from above with the front (+Z) at the bottom of the
picture, the bottom from below with the front at the top -- the rule of every flat face.  That is
how a cube-map cross folds, so the two layouts agree:

* single texture: every face shows the whole image so;
* ``multi-textured``: a 4x3 cross, the middle row left (-X), front (+Z), right (+X), back (-Z),
  the top above the front and the bottom below it; each face is its cell, edges shared across
  the net's folds meet at the same texcoords.

``--uv original``: the original generator's (i/N, j/N) along ivec and jvec (the -X, -Y and -Z
faces mirrored, +X, top and bottom turned), as the cells at ``(s0 + i/(4N), t0 + j/(3N))``.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Flag, Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles

X, Y, Z = np.eye(3)
# name: (outward normal, ivec, jvec, cross cell origin (s0, t0), readable s and t directions)
FACES = {
    "front": (Z, X, Y, (0.25, 1 / 3), X, Y),
    "back": (-Z, X, Y, (0.75, 1 / 3), -X, Y),
    "right": (X, Y, Z, (0.5, 1 / 3), -Z, Y),
    "left": (-X, Y, Z, (0.0, 1 / 3), Z, Y),
    "top": (Y, Z, X, (0.25, 2 / 3), X, -Z),
    "bottom": (-Y, Z, X, (0.25, 0.0), X, Z),
}


def _face(length, n, normal, ivec, jvec, origin, s_dir, t_dir, multi, uv):
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    corner = (normal - ivec - jvec) * length / 2
    positions = corner + np.outer(i * length / n, ivec) + np.outer(j * length / n, jvec)
    if uv == "original":
        st = np.stack([i / n, j / n], axis=1)
    else:  # exact 0 and 1 at the edges, so the net's shared edges meet exactly
        st = np.stack([np.where(s_dir @ ivec != 0, i, j), np.where(t_dir @ ivec != 0, i, j)], 1) / n
        st = np.where([s_dir.sum() < 0, t_dir.sum() < 0], 1.0 - st, st)
    texcoords = st * [0.25, 1 / 3] + origin if multi else st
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
    original_uv=True,
)
def box(length: float, divisions: int, multi_textured: bool = False,
        uv: str = "readable") -> MeshData:
    # one face at a time into the whole mesh's arrays (MeshData.concatenate would hold every
    # face and the joined copy at once: twice the mesh; issue 16, part 5)
    per_vertex, per_tri = (divisions + 1) ** 2, 2 * divisions**2
    count = len(FACES)
    positions, normals = np.empty((count * per_vertex, 3)), np.empty((count * per_vertex, 3))
    texcoords = np.empty((count * per_vertex, 2))
    indices = np.empty((count * per_tri, 3), np.int64)
    for k, face in enumerate(FACES.values()):
        part = _face(length, divisions, *face, multi_textured, uv)
        v, t = slice(k * per_vertex, (k + 1) * per_vertex), slice(k * per_tri, (k + 1) * per_tri)
        positions[v], normals[v], texcoords[v] = part.positions, part.normals, part.texcoords
        np.add(part.indices, k * per_vertex, out=indices[t])
        del part
    return MeshData(positions, indices, normals, texcoords)
