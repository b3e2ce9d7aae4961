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
from generator.surface import grid_triangles, snap_zero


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
    i, j = (a.ravel() for a in np.meshgrid(np.arange(1, stacks), np.arange(slices + 1),
                                           indexing="ij"))
    theta, phi = i * np.pi / stacks, j * 2 * np.pi / slices
    ring = snap_zero(np.stack([np.sin(theta) * np.sin(phi), np.cos(theta),
                               np.sin(theta) * np.cos(phi)], axis=1))
    ring_uv = np.stack([j / slices, 1 - i / stacks], axis=1)

    mid_s = (np.arange(slices) + 0.5) / slices
    north = np.tile([0.0, 1.0, 0.0], (slices, 1))
    units = np.concatenate([north, ring, -north])
    texcoords = np.concatenate([np.stack([mid_s, np.ones(slices)], 1), ring_uv,
                                np.stack([mid_s, np.zeros(slices)], 1)])

    n_ring = len(ring)
    first, last_row = slices, slices + (rows - 1) * (slices + 1)
    south = slices + n_ring
    k = np.arange(slices)
    # The grid runs down the rings (d/dtheta) and round them (d/dphi): their cross product points
    # outwards, so the grid and the caps need no flip.
    tris = [
        np.stack([k, first + k, first + k + 1], 1),
        grid_triangles(rows - 1, slices, offset=first),
        np.stack([south + k, last_row + k + 1, last_row + k], 1),
    ]
    return MeshData(radius * units, np.concatenate(tris), units, texcoords)
