"""``cylinder RADIUS HEIGHT SLICES STACKS [multi-textured]``: y from 0 to HEIGHT (not centred).

Angles a = j*2pi/slices with (x, z) = (cos a, sin a).  Texture layouts, the original's places:

* single: caps show the whole image as a disc, the side s = 1 - j/slices, t = i/stacks;
* ``multi-textured`` (the barrel layout): side t in [0.375, 1], bottom disc centred at
  (0.8125, 0.1875) and top disc at (0.4375, 0.1875), both of radius 0.175.

Readable from outside (the default): the side's s grows to the right and t up; each cap follows
the rule of flat faces -- the top seen from above with -Z at the top of its disc, the bottom seen
from below with +Z at the top.  ``--uv original``: the original's caps, both with t along +Z,
which mirrors the top one.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Flag, Float, Int
from generator.registry import primitive
from generator.surface import disc, grid_triangles, snap_zero


@primitive(
    "cylinder", "cylinder standing on the XZ plane from y = 0 to y = height",
    Float("radius", "radius"),
    Float("height", "height"),
    Int("slices", "divisions around the Y axis", minimum=3),
    Int("stacks", "divisions along the height"),
    Flag("multi-textured", "use the barrel layout (side band plus two cap discs in one image)"),
    estimate=lambda radius, height, slices, stacks, multi_textured: (
        2 * (slices + 1) + (stacks + 1) * (slices + 1), 2 * slices + 2 * slices * stacks),
    original_uv=True,
)
def cylinder(radius: float, height: float, slices: int, stacks: int,
             multi_textured: bool = False, uv: str = "readable") -> MeshData:
    if multi_textured:
        bottom_uv, top_uv, uv_r, t0, t_span = (0.8125, 0.1875), (0.4375, 0.1875), 0.175, 0.375, 0.625
    else:
        bottom_uv, top_uv, uv_r, t0, t_span = (0.5, 0.5), (0.5, 0.5), 0.5, 0.0, 1.0
    bottom = disc(radius, slices, 0.0, False, bottom_uv, uv_r, uv)
    top = disc(radius, slices, height, True, top_uv, uv_r, uv)
    # bottom disc, side, top disc, written in place into the whole mesh's arrays (no joined
    # copy: the generator's peak memory stays near the mesh's size; issue 16, part 5)
    ring = slices + 1
    nb, ns = bottom.vertex_count, (stacks + 1) * ring
    n = nb + ns + top.vertex_count
    positions, normals, texcoords = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2))
    i = np.arange(stacks + 1)[:, None]
    j = np.arange(slices + 1)
    a = j * 2 * np.pi / slices
    c, s = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    grid_p = positions[nb:nb + ns].reshape(stacks + 1, ring, 3)
    grid_p[:, :, 0], grid_p[:, :, 1], grid_p[:, :, 2] = radius * c, i * height / stacks, radius * s
    grid_n = normals[nb:nb + ns].reshape(stacks + 1, ring, 3)
    grid_n[:, :, 0], grid_n[:, :, 1], grid_n[:, :, 2] = c, 0.0, s
    grid_t = texcoords[nb:nb + ns].reshape(stacks + 1, ring, 2)
    grid_t[:, :, 0], grid_t[:, :, 1] = 1 - j / slices, t0 + t_span * i / stacks
    tb, grid = bottom.triangle_count, 2 * stacks * slices
    indices = np.empty((tb + grid + top.triangle_count, 3), np.int64)
    for part, v, t in ((bottom, 0, 0), (top, nb + ns, tb + grid)):
        positions[v:v + part.vertex_count] = part.positions
        normals[v:v + part.vertex_count] = part.normals
        texcoords[v:v + part.vertex_count] = part.texcoords
        np.add(part.indices, v, out=indices[t:t + part.triangle_count])
    grid_triangles(stacks, slices, offset=nb, out=indices[tb:tb + grid])  # up x round: outwards
    return MeshData(positions, indices, normals, texcoords)
