"""``cone RADIUS HEIGHT SLICES STACKS``: base disc at y = 0, apex at (0, HEIGHT, 0).

Angles a = j*2pi/slices with (x, z) = (cos a, sin a), as in the original.  The side is smooth:
the analytic normal of the cone is normalize(cos a, r/h, sin a).  The apex is ``slices`` vertices,
one per top triangle, each with the normal and texcoord s of the middle of its slice (the original
left a degenerate triangle there and one normal per column).

Texcoords ("readable"): the side's t = y/HEIGHT (up) and s = 1 - j/slices, growing to the right
as seen from outside; the base (a flat face looking down) is the whole image as a disc, seen from
below with +Z at the top.  ``--uv original``: the side's s = j/slices, which mirrors it.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import disc, grid_triangles, snap_zero


@primitive(
    "cone", "cone with its base disc at y = 0 and its apex at (0, height, 0)",
    Float("radius", "base radius"),
    Float("height", "height of the apex"),
    Int("slices", "divisions around the Y axis", minimum=3),
    Int("stacks", "divisions from base to apex"),
    estimate=lambda radius, height, slices, stacks: (
        slices + 1 + stacks * (slices + 1) + slices, slices + slices * (2 * stacks - 1)),
    original_uv=True,
)
def cone(radius: float, height: float, slices: int, stacks: int,
         uv: str = "readable") -> MeshData:
    base = disc(radius, slices, 0.0, up=False)
    around = (lambda s: s) if uv == "original" else (lambda s: 1 - s)
    # the base, then the side and the apex ring, written in place into the whole mesh's arrays
    # (no joined copy: the generator's peak memory stays near the mesh's size; issue 16 part 5)
    nb, ring = base.vertex_count, slices + 1
    side_count, apex = stacks * ring, nb + stacks * ring
    n = apex + slices
    positions, normals, texcoords = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2))
    positions[:nb], normals[:nb], texcoords[:nb] = base.positions, base.normals, base.texcoords
    i = np.arange(stacks)[:, None]
    j = np.arange(slices + 1)
    a = j * 2 * np.pi / slices
    rho = radius * (1 - i / stacks)
    c, s = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    grid_p = positions[nb:apex].reshape(stacks, ring, 3)
    grid_p[:, :, 0], grid_p[:, :, 1], grid_p[:, :, 2] = rho * c, i * height / stacks, rho * s
    grid_t = texcoords[nb:apex].reshape(stacks, ring, 2)
    grid_t[:, :, 0], grid_t[:, :, 1] = around(j / slices), i / stacks
    grid_n = normals[nb:apex].reshape(stacks, ring, 3)
    grid_n[:, :, 0], grid_n[:, :, 1], grid_n[:, :, 2] = c, radius / height, s

    mid = (np.arange(slices) + 0.5) * 2 * np.pi / slices
    positions[apex:] = (0.0, height, 0.0)
    texcoords[apex:, 0], texcoords[apex:, 1] = around((np.arange(slices) + 0.5) / slices), 1.0
    normals[apex:, 0], normals[apex:, 1], normals[apex:, 2] = np.cos(mid), radius / height, \
        np.sin(mid)
    side_n = normals[nb:]
    side_n /= np.linalg.norm(side_n, axis=1, keepdims=True)
    # Rows go up (d/dy) and round (d/da): their cross product points outwards.
    top_row = nb + (stacks - 1) * ring
    k = np.arange(slices)
    tb, grid = base.triangle_count, 2 * (stacks - 1) * slices
    indices = np.empty((tb + grid + slices, 3), np.int64)
    indices[:tb] = base.indices
    grid_triangles(stacks - 1, slices, offset=nb, out=indices[tb:tb + grid])
    indices[tb + grid:] = np.stack([top_row + k, apex + k, top_row + k + 1], 1)
    return MeshData(positions, indices, normals, texcoords)
