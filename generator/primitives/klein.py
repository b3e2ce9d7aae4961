"""``kleinBottle RADIUS SLICES STACKS``: the classic "bottle" immersion of the Klein bottle.

With u = i*pi/stacks (rows) and v = j*2pi/slices (columns), scaled by RADIUS, the standard
parametrisation (x and y below, z = 2/15 (3 + 5 cos u sin u) sin v) -- the same surface as the
original generator, which left it without normals or texcoords.

A Klein bottle has no inside or outside, so it is written two-sided (see
:func:`generator.surface.two_sided`) with analytic normals from the exact partial derivatives.
Texcoord (1 - j/slices, i/stacks) on the first layer, (j/slices, i/stacks) on the second: each
layer reads unmirrored from the side it faces.  What a one-sided surface cannot have is a texture
that is also continuous: along the tube the surface comes back through itself onto the other
layer, so at u = pi the picture meets its own mirror image.  The original wrote no texcoords.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator import dual
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles, snap_zero, surface_normals, two_sided


def _bottle(u, v):
    cu, su, cv, sv = dual.cos(u), dual.sin(u), dual.cos(v), dual.sin(v)
    x = -2 / 15 * cu * (3 * cv - 30 * su + 90 * cu**4 * su - 60 * cu**6 * su + 5 * cu * cv * su)
    y = -1 / 15 * su * (3 * cv - 3 * cu**2 * cv - 48 * cu**4 * cv + 48 * cu**6 * cv - 60 * su
                        + 5 * cu * cv * su - 5 * cu**3 * cv * su - 80 * cu**5 * cv * su
                        + 80 * cu**7 * cv * su)
    z = 2 / 15 * (3 + 5 * cu * su) * sv
    return x, y, z


@primitive(
    "kleinBottle", "Klein bottle (the classic bottle immersion, about 4.2 r tall), two-sided",
    Float("radius", "scale factor"),
    Int("slices", "divisions around the tube", minimum=3),
    Int("stacks", "divisions along the tube", minimum=2),
    estimate=lambda radius, slices, stacks: (2 * (slices + 1) * (stacks + 1), 4 * slices * stacks),
)
def klein_bottle(radius, slices, stacks) -> MeshData:
    return two_sided(_front(radius, slices, stacks))


def _front(radius, slices, stacks) -> MeshData:
    """The first layer; its intermediates are gone when it returns (as mobius._front)."""
    i, j = (x.ravel() for x in np.meshgrid(np.arange(stacks + 1), np.arange(slices + 1),
                                           indexing="ij"))
    u, v = dual.parameters(i * np.pi / stacks, j * 2 * np.pi / slices)
    pos, du, dv = dual.evaluate(_bottle(u, v))
    del u, v
    normals, valid = surface_normals(du, dv)
    del du, dv
    if not valid.all():  # not reached for this immersion; kept finite whatever happens
        normals[~valid] = [0.0, 1.0, 0.0]
    texcoords = np.stack([1 - j / slices, i / stacks], 1)
    del i, j
    return MeshData(snap_zero(radius * pos, radius), grid_triangles(stacks, slices), normals,
                    texcoords)
