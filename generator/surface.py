"""Building blocks shared by the primitives: grid indexing, parametric surfaces, two-sided layers.

Conventions (every primitive follows them): right-handed, +Y up; a triangle is counter-clockwise
seen from the side its normals point to.  A grid has ``rows + 1`` by ``cols + 1`` vertices, vertex
``(r, c)`` at index ``r * (cols + 1) + c``, with the seam column duplicated so texture coordinates
can run from 0 to 1.

Texture layout ("readable", the default): seen from the side a face's normals point to, s grows
to the right and t upwards (t = 1 is the top row of the image), so no texture reads mirrored.
Side faces have t growing along +Y.  Flat faces follow the cube-map cross: a face looking up (+Y)
is seen from above with -Z at the top of the picture (s along +X, t along -Z), a face looking
down from below with +Z at the top (s along +X, t along +Z) -- :func:`flat_texcoords`.

    positions : (N, 3) float64; partial derivatives du, dv : (N, 3) float64
"""

from __future__ import annotations

import numpy as np

from engine.core.mesh import MeshData
from engine.core.normals import normalize


def grid_triangles(rows: int, cols: int, flip: bool = False, offset: int = 0,
                   wrap: bool = False, anti: bool = False, out: np.ndarray | None = None
                   ) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid.

    Unflipped, the triangles face the side ``d/dr x d/dc`` points to (r = row, c = column).
    Each cell is split along its diagonal from (r, c) to (r+1, c+1), or with ``anti`` from
    (r+1, c) to (r, c+1) (the direction shows in wireframe views).
    With ``wrap`` a row has only ``cols`` vertices and the last column joins the first (a closed
    ring whose seam needs no duplicate, e.g. when texcoords do not jump there).
    ``out``: a (2 * rows * cols, 3) int64 array to write into (a slice of a mesh's whole index
    array: no copy of a large grid); the corners are written straight into it, every first
    triangle of the cells, then every second.

    Returns:
        (2 * rows * cols, 3) int64 (``out`` when given)
    """
    width = cols if wrap else cols + 1
    if out is None:
        out = np.empty((2 * rows * cols, 3), np.int64)
    tris = out.reshape(2, rows, cols, 3)
    a = np.arange(rows, dtype=np.int64)[:, None] * width + np.arange(cols) + offset
    d = a + 1                                            # next column
    if wrap:
        d[:, -1] -= width
    first, second = ((a, a + width, d), (a + width, d + width, d)) if anti else \
        ((a, a + width, d + width), (a, d + width, d))
    for k, corners in enumerate((first, second)):
        for j, corner in enumerate(corners[::-1] if flip else corners):
            tris[k, :, :, j] = corner
    return out


def fan_triangles(centre: int, ring_start: int, count: int, flip: bool = False) -> np.ndarray:
    """Triangles (centre, ring[j], ring[j+1 mod count]) closing a disc; flipped: the reverse."""
    j = np.arange(count)
    tris = np.stack([np.full(count, centre), ring_start + j, ring_start + (j + 1) % count], axis=1)
    return tris[:, [0, 2, 1]] if flip else tris


def flat_texcoords(xz: np.ndarray, up: bool, size: float, centre_uv=(0.5, 0.5),
                   uv_size: float = 1.0) -> np.ndarray:
    """Texcoords of points ``xz`` (N, 2) on a horizontal face looking up (+Y) or down (-Y): the
    square of side ``size`` centred on the Y axis maps onto the square of side ``uv_size``
    around ``centre_uv``, s along +X and t along -Z (up) or +Z (down), so the picture reads
    unmirrored from the side the face looks to, its top edge towards -Z (up) or +Z (down)."""
    k = uv_size / size
    return np.stack([centre_uv[0] + k * xz[:, 0],
                     centre_uv[1] + (-k if up else k) * xz[:, 1]], axis=1)


def disc(radius: float, slices: int, y: float, up: bool, centre_uv=(0.5, 0.5),
         uv_radius: float = 0.5, layout: str = "readable") -> MeshData:
    """A flat disc in the plane at height ``y`` facing +Y (``up``) or -Y: the centre plus a ring
    of ``slices`` vertices at a = j*2pi/slices, (x, z) = (cos a, sin a).  The texture maps as a
    disc of ``uv_radius`` around ``centre_uv`` (:func:`flat_texcoords`; with ``layout``
    "original" t always runs along +Z, which mirrors an up-facing disc).  A disc has no texture
    seam, so no duplicate."""
    a = np.arange(slices) * 2 * np.pi / slices
    c, s = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    ring = np.stack([radius * c, np.full_like(c, y), radius * s], 1)
    positions = np.concatenate([[[0.0, y, 0.0]], ring])
    facing_up = up and layout == "readable"
    texcoords = flat_texcoords(positions[:, [0, 2]], facing_up, 2 * radius, centre_uv,
                               2 * uv_radius)
    normals = np.tile([0.0, 1.0 if up else -1.0, 0.0], (slices + 1, 1))
    # (centre, ring[j], ring[j+1]) is counter-clockwise seen from below; flip for the top.
    return MeshData(positions, fan_triangles(0, 1, slices, flip=up), normals, texcoords)


def surface_normals(du: np.ndarray, dv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit ``du x dv`` and a mask of where it is defined (both partials non-parallel)."""
    scale = float(max(np.abs(du).max(initial=0.0), np.abs(dv).max(initial=0.0), 1e-300))
    return normalize(np.cross(du, dv), scale=scale**2)


def two_sided(mesh: MeshData, mirror: int = 0) -> MeshData:
    """The mesh plus a copy with reversed normals and winding, so both sides draw and light
    correctly with back-face culling on (open or one-sided surfaces: Möbius, Klein, ring).

    The copy's texcoord ``mirror`` (0: s, 1: t) becomes 1 - itself, so that each layer's
    texture reads unmirrored from the side it faces.

    ``mesh`` is consumed: each of its arrays is let go once it is copied into the two-layer
    one, so that no more than one front array is held beside the result (the generator's
    peak memory; issue 16, part 5).  The caller keeps no other reference to them."""
    n, t = mesh.vertex_count, mesh.triangle_count
    positions = np.empty((2 * n, 3))
    positions[:n] = positions[n:] = mesh.positions
    mesh.positions = positions[:n]  # the front's own array freed (a view keeps n valid)
    normals = np.empty((2 * n, 3))
    normals[:n] = mesh.normals
    np.negative(mesh.normals, out=normals[n:])
    mesh.normals = None
    texcoords = None
    if mesh.texcoords is not None:
        texcoords = np.empty((2 * n, 2))
        texcoords[:n] = texcoords[n:] = mesh.texcoords
        np.subtract(1.0, mesh.texcoords[:, mirror], out=texcoords[n:, mirror])
        mesh.texcoords = None
    indices = np.empty((2 * t, 3), np.int64)
    indices[:t] = mesh.indices
    mesh.indices = None
    np.add(indices[:t, ::-1], n, out=indices[t:])
    return MeshData(positions, indices, normals=normals, texcoords=texcoords)


def snap_zero(values: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """``values`` with entries within 1e-12 * scale of zero set to exactly 0 (and no -0)."""
    return np.where(np.abs(values) <= 1e-12 * scale, 0.0, values) + 0.0
