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
    i, j = (x.ravel() for x in np.meshgrid(np.arange(stacks + 1), np.arange(slices + 1),
                                           indexing="ij"))
    a = j * 2 * np.pi / slices
    c, s = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    side = MeshData(
        np.stack([radius * c, i * height / stacks, radius * s], 1),
        grid_triangles(stacks, slices),  # up x round points outwards
        np.stack([c, np.zeros_like(c), s], 1),
        np.stack([1 - j / slices, t0 + t_span * i / stacks], 1),
    )
    return MeshData.concatenate([
        disc(radius, slices, 0.0, False, bottom_uv, uv_r, uv),
        side,
        disc(radius, slices, height, True, top_uv, uv_r, uv),
    ])
