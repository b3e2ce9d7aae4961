"""``torus MAJOR_RADIUS MINOR_RADIUS SLICES SIDES``: a ring lying in the XZ plane.

Slice i (theta = i*2pi/slices) goes around the main ring, side j (phi = j*2pi/sides) around the
tube: normal n = (cos theta cos phi, sin phi, sin theta cos phi), position
R (cos theta, 0, sin theta) + r n.

Texcoords ("readable"): (1 - i/slices, j/sides) -- s grows to the right seen from outside, t
round the tube starting at the outer equator, so on the outer half t grows upwards (on the inner
half, which faces the axis, downwards: a torus has no one "up").  ``--uv original``: the original
generator's (i/slices, j/sides), which mirrors every triangle.

A tube wider than its ring (r > R, a spindle torus) passes through itself around the Y axis:
still written, with a warning.
"""

import logging

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import grid_triangles, snap_zero


@primitive(
    "torus", "torus around the Y axis, lying in the XZ plane",
    Float("major-radius", "distance from the centre to the middle of the tube"),
    Float("minor-radius", "radius of the tube"),
    Int("slices", "divisions around the main ring", minimum=3),
    Int("sides", "divisions around the tube", minimum=3),
    estimate=lambda major_radius, minor_radius, slices, sides: ((slices + 1) * (sides + 1),
                                                                2 * slices * sides),
    original_uv=True,
)
def torus(major_radius: float, minor_radius: float, slices: int, sides: int,
          uv: str = "readable") -> MeshData:
    if minor_radius > major_radius:
        logging.getLogger("generator").warning(
            "torus: the tube (minor radius %g) is wider than the ring (major radius %g): the "
            "surface passes through itself", minor_radius, major_radius)
    i, j = (x.ravel() for x in np.meshgrid(np.arange(slices + 1), np.arange(sides + 1),
                                           indexing="ij"))
    theta, phi = i * 2 * np.pi / slices, j * 2 * np.pi / sides
    ct, st = snap_zero(np.cos(theta)), snap_zero(np.sin(theta))
    cp, sp = snap_zero(np.cos(phi)), snap_zero(np.sin(phi))
    normals = np.stack([ct * cp, sp, st * cp], 1)
    positions = major_radius * np.stack([ct, np.zeros_like(ct), st], 1) + minor_radius * normals
    around = i / slices if uv == "original" else 1 - i / slices
    texcoords = np.stack([around, j / sides], 1)
    # d/dtheta x d/dphi points into the tube, so flip.
    return MeshData(positions, grid_triangles(slices, sides, flip=True), normals, texcoords)
