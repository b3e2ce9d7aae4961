"""``mobiusStrip RADIUS WIDTH TWISTS SLICES STACKS``: a twisted band around the Y axis.

At t = i*2pi/slices around the ring and v = -1 + 2j/stacks across it, with twist angle
tw = TWISTS * t / 2 (TWISTS counts half-twists: 1 is the Moebius strip):
``((R + v W/2 cos tw) cos t, v W/2 sin tw, (R + v W/2 cos tw) sin t)``.

Fixed against the original: v ran over [-1, 2pi - 1] (2pi/stacks instead of 2/stacks), making the
strip off-centre and too wide, and the twist angle was doubled (TWISTS = 1 gave a full twist).
The strip has no outside, so it is written two-sided: each side its own layer with its own
normals (analytic, from the exact partial derivatives) and winding.

Texcoords: (i/slices, j/stacks) on the first layer, (1 - i/slices, j/stacks) on the second, so
each layer reads unmirrored from the side it faces, s along the band and t across it.  With an
odd number of half-twists the band has one side, so a texture cannot also be continuous: after
one trip round, the first layer runs on into the second and at the seam (t = 0) the picture
meets its own mirror image.  The original wrote no texcoords.
"""

import numpy as np

from engine.core.errors import UsageError
from engine.core.mesh import MeshData
from generator import dual
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles, snap_zero, surface_normals, two_sided


def _check(radius, width, twists, slices, stacks):
    if width >= 2 * radius:
        raise UsageError(f"mobiusStrip: width ({width:g}) must be less than twice the radius "
                         f"({radius:g}), or the strip crosses its own axis")


@primitive(
    "mobiusStrip", "twisted band around the Y axis (1 half-twist = Moebius strip), two-sided",
    Float("radius", "radius of the centre line"),
    Float("width", "width of the band"),
    Int("twists", "number of half-twists (0 = a plain band)", minimum=0),
    Int("slices", "divisions around the ring", minimum=3),
    Int("stacks", "divisions across the band"),
    estimate=lambda radius, width, twists, slices, stacks: (2 * (slices + 1) * (stacks + 1),
                                                            4 * slices * stacks),
    check=_check,
)
def mobius_strip(radius, width, twists, slices, stacks) -> MeshData:
    return two_sided(_front(radius, width, twists, slices, stacks))


def _front(radius, width, twists, slices, stacks) -> MeshData:
    """The first layer; its intermediates (the dual numbers, the partials) are gone when it
    returns, before two_sided doubles it."""
    i, j = (x.ravel() for x in np.meshgrid(np.arange(slices + 1), np.arange(stacks + 1),
                                           indexing="ij"))
    t, v = dual.parameters(i * 2 * np.pi / slices, -1.0 + 2.0 * j / stacks)
    tw = t * (twists / 2)
    rho = radius + v * (width / 2) * dual.cos(tw)
    pos, du, dv = dual.evaluate((rho * dual.cos(t), v * (width / 2) * dual.sin(tw),
                                 rho * dual.sin(t)))
    del t, v, tw, rho
    normals, _ = surface_normals(du, dv)  # never degenerate: |d/dv| = W/2 and rho > 0
    del du, dv
    texcoords = np.stack([i / slices, j / stacks], 1)
    del i, j
    return MeshData(snap_zero(pos, radius), grid_triangles(slices, stacks), normals, texcoords)
