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
                   wrap: bool = False, anti: bool = False) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid.

    Unflipped, the triangles face the side ``d/dr x d/dc`` points to (r = row, c = column).
    Each cell is split along its diagonal from (r, c) to (r+1, c+1), or with ``anti`` from
    (r+1, c) to (r, c+1) (the direction shows in wireframe views).
    With ``wrap`` a row has only ``cols`` vertices and the last column joins the first (a closed
    ring whose seam needs no duplicate, e.g. when texcoords do not jump there).

    Returns:
        (2 * rows * cols, 3) int64
    """
    width = cols if wrap else cols + 1
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = (r * width + c).ravel() + offset
    d = (r * width + (c + 1) % width).ravel() + offset  # next column
    b, e = a + width, d + width                          # next row
    if anti:
        tris = np.concatenate([np.stack([a, b, d], 1), np.stack([b, e, d], 1)])
    else:
        tris = np.concatenate([np.stack([a, b, e], 1), np.stack([a, e, d], 1)])
    return tris[:, ::-1].copy() if flip else tris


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
    texture reads unmirrored from the side it faces."""
    texcoords = mesh.texcoords
    if texcoords is not None:
        texcoords = texcoords.copy()
        texcoords[:, mirror] = 1.0 - texcoords[:, mirror]
    back = MeshData(mesh.positions, mesh.indices[:, ::-1],
                    normals=-mesh.normals, texcoords=texcoords)
    return MeshData.concatenate([mesh, back])


def snap_zero(values: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """``values`` with entries within 1e-12 * scale of zero set to exactly 0 (and no -0)."""
    return np.where(np.abs(values) <= 1e-12 * scale, 0.0, values) + 0.0
