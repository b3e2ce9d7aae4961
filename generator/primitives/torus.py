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
    # per slice and per side, then written in place on the (slices + 1, sides + 1) grid: the
    # generator's peak memory stays near the mesh's own size (issue 16, part 5)
    i, j = np.arange(slices + 1), np.arange(sides + 1)
    theta, phi = i * 2 * np.pi / slices, j * 2 * np.pi / sides
    ct, st = snap_zero(np.cos(theta))[:, None], snap_zero(np.sin(theta))[:, None]
    cp, sp = snap_zero(np.cos(phi)), snap_zero(np.sin(phi))
    n = (slices + 1) * (sides + 1)
    normals, positions = np.empty((n, 3)), np.empty((n, 3))
    grid_n = normals.reshape(slices + 1, sides + 1, 3)
    grid_p = positions.reshape(slices + 1, sides + 1, 3)
    grid_n[:, :, 0] = ct * cp
    grid_n[:, :, 1] = sp
    grid_n[:, :, 2] = st * cp
    grid_p[:, :, 0] = major_radius * ct + minor_radius * grid_n[:, :, 0]
    grid_p[:, :, 1] = major_radius * 0.0 + minor_radius * grid_n[:, :, 1]
    grid_p[:, :, 2] = major_radius * st + minor_radius * grid_n[:, :, 2]
    texcoords = np.empty((n, 2))
    grid_t = texcoords.reshape(slices + 1, sides + 1, 2)
    grid_t[:, :, 0] = (i / slices if uv == "original" else 1 - i / slices)[:, None]
    grid_t[:, :, 1] = j / sides
    # d/dtheta x d/dphi points into the tube, so flip.
    return MeshData(positions, grid_triangles(slices, sides, flip=True), normals, texcoords)
