"""``sphere RADIUS SLICES STACKS``: a UV sphere centred at the origin.

Vertex at polar angle theta = i*pi/stacks (from +Y) and azimuth phi = j*2pi/slices:
``r (sin theta sin phi, cos theta, sin theta cos phi)`` -- phi = 0 at +Z, increasing towards +X,
as in the original.  Texcoord (j/slices, 1 - i/stacks): seen from outside s grows to the right
and t upwards (north up), the readable layout, which is also the original's.

Each pole is ``slices`` vertices, one per cap triangle, with s at the triangle's middle
((j + 0.5)/slices).  Fixed against the original: the south cap used texcoords one slice off and a
single pole texcoord; ``stacks`` = 1 (which wrote invalid indices) is refused.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles


@primitive(
    "sphere", "UV sphere centred at the origin, poles on the Y axis",
    Float("radius", "sphere radius"),
    Int("slices", "divisions around the Y axis", minimum=3),
    Int("stacks", "divisions from pole to pole", minimum=2),
    estimate=lambda radius, slices, stacks: ((stacks - 1) * (slices + 1) + 2 * slices,
                                             2 * slices * (stacks - 1)),
)
def sphere(radius: float, slices: int, stacks: int) -> MeshData:
    rows = stacks - 1  # rings strictly between the poles
    n_ring = rows * (slices + 1)
    first, last_row = slices, slices + (rows - 1) * (slices + 1)
    south = slices + n_ring
    # every array written in place, ring by ring: the generator's peak memory stays near the
    # mesh's own size (issue 16, part 5)
    units = np.empty((south + slices, 3))
    texcoords = np.empty((south + slices, 2))
    mid_s = (np.arange(slices) + 0.5) / slices
    units[:first] = (0.0, 1.0, 0.0)
    units[south:] = (0.0, -1.0, 0.0)
    texcoords[:first, 0], texcoords[:first, 1] = mid_s, 1.0
    texcoords[south:, 0], texcoords[south:, 1] = mid_s, 0.0
    phi = np.arange(slices + 1) * 2 * np.pi / slices
    sin_phi, cos_phi, s = np.sin(phi), np.cos(phi), np.arange(slices + 1) / slices
    ring = units[first:south].reshape(rows, slices + 1, 3)
    ring_uv = texcoords[first:south].reshape(rows, slices + 1, 2)
    theta = np.arange(1, stacks)[:, None] * np.pi / stacks
    ring[:, :, 0] = np.sin(theta) * sin_phi
    ring[:, :, 1] = np.cos(theta)
    ring[:, :, 2] = np.sin(theta) * cos_phi
    ring_uv[:, :, 0] = s
    ring_uv[:, :, 1] = 1 - np.arange(1, stacks)[:, None] / stacks
    ring[np.abs(ring) <= 1e-12] = 0.0  # snap_zero, in place
    ring += 0.0                        # and no -0
    k = np.arange(slices)
    # The grid runs down the rings (d/dtheta) and round them (d/dphi): their cross product points
    # outwards, so the grid and the caps need no flip.
    indices = np.empty((2 * slices * rows, 3), np.int64)
    indices[:slices] = np.stack([k, first + k, first + k + 1], 1)
    grid_triangles(rows - 1, slices, offset=first, out=indices[slices:-slices])
    indices[-slices:] = np.stack([south + k, last_row + k + 1, last_row + k], 1)
    return MeshData(radius * units, indices, units, texcoords)
