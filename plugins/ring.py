"""``ring INNER_RADIUS OUTER_RADIUS SLICES``: a flat annulus in the XZ plane (planetary rings).

Angles a = j*2pi/slices with (x, z) = (cos a, sin a).  Texcoord s runs radially (0 at the inner
edge, 1 at the outer) and t around the ring, so a horizontal strip of bands maps onto the rings.
Rings are seen from both sides, so it is two-sided: a +Y layer and a -Y layer, each readable
(unmirrored) from the side it faces -- t = 1 - j/slices on the upper one, j/slices on the lower.
"""

import numpy as np

from engine.core.errors import UsageError
from engine.core.mesh import MeshData
from generator import Float, Int, primitive
from generator.surface import grid_triangles, snap_zero, two_sided


def _check(inner_radius, outer_radius, slices):
    if inner_radius >= outer_radius:
        raise UsageError(f"ring: inner radius ({inner_radius:g}) must be smaller than the outer "
                         f"radius ({outer_radius:g})")


@primitive(
    "ring", "flat annulus in the XZ plane, two-sided (planetary rings)",
    Float("inner-radius", "radius of the hole", positive=False, minimum=0.0),
    Float("outer-radius", "outer radius"),
    Int("slices", "divisions around the Y axis", minimum=3),
    estimate=lambda inner_radius, outer_radius, slices: (4 * (slices + 1), 4 * slices),
    check=_check,
)
def ring(inner_radius: float, outer_radius: float, slices: int) -> MeshData:
    k, j = (x.ravel() for x in np.meshgrid(np.arange(2), np.arange(slices + 1), indexing="ij"))
    a = j * 2 * np.pi / slices
    r = np.where(k == 0, inner_radius, outer_radius)
    positions = np.stack([r * snap_zero(np.cos(a)), np.zeros(len(a)), r * snap_zero(np.sin(a))], 1)
    texcoords = np.stack([k.astype(np.float64), 1 - j / slices], 1)
    # d/dradius x d/dangle = X x Z = -Y at a = 0: flip so the first layer faces +Y.
    top = MeshData(positions, grid_triangles(1, slices, flip=True),
                   np.tile([0.0, 1.0, 0.0], (len(a), 1)), texcoords)
    return two_sided(top, mirror=1)
