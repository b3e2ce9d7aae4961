"""``gear MAJOR MINOR TOOTH_HEIGHT HEIGHT TEETH STACKS``: a spur gear from y = 0 to HEIGHT.

The outer profile has 4 vertices per tooth at angles a_j = j*2pi/(4*teeth), (x, z) = (cos, sin):
radius MAJOR + TOOTH_HEIGHT for j % 4 in {0, 1} (the tooth top), MAJOR otherwise, so the flanks
are slanted -- the original generator's profile, which the original left without normals or
texcoords.

Here the outer wall is a prism: every profile segment is a flat facet with its own normal (its
vertices are duplicated per facet so edges stay sharp).  The bore (radius MINOR) is a smooth
cylinder whose normals point at the axis; the top and bottom annuli face +Y and -Y.

Texcoords, readable from the side each face looks to: walls t = y/HEIGHT (up) and s growing to
the right (1 - j/slices outside, j/slices on the bore, seen from the axis); the annuli follow
the rule of flat faces (the top seen from above with -Z at the top of the picture, the bottom from
below with +Z there), the square of side 2 (MAJOR + TOOTH_HEIGHT) mapped onto the whole image.
The original left the gear without texcoords, so ``--uv original`` writes the same.
"""

import numpy as np

from engine.core.errors import UsageError
from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import flat_texcoords, grid_triangles, snap_zero


def _check(major, minor, tooth_height, height, teeth, stacks):
    if minor >= major:
        raise UsageError(f"gear: minor radius ({minor:g}) must be smaller than the major "
                         f"radius ({major:g})")


def _estimate(major, minor, tooth_height, height, teeth, stacks):
    slices = 4 * teeth
    vertices = 2 * slices * (stacks + 1) + (stacks + 1) * (slices + 1) + 4 * slices
    return vertices, 4 * slices * stacks + 4 * slices


def _profile(major, tooth_height, slices):
    j = np.arange(slices + 1)
    a = j * 2 * np.pi / slices
    r = np.where(j % 4 < 2, major + tooth_height, major)
    return np.stack([r * snap_zero(np.cos(a)), r * snap_zero(np.sin(a))], 1), j / slices


def _outer_wall(xz, s, height, stacks):
    """One flat strip (2 columns x stacks+1 rows) per profile segment, all built at once."""
    slices = len(xz) - 1
    y = np.arange(stacks + 1) * height / stacks
    d = xz[1:] - xz[:-1]
    normals = np.stack([d[:, 1], np.zeros(slices), -d[:, 0]], 1)  # right of the direction: out
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # Vertex (facet k, row r, column c) sits at profile point k + c and height y[r].
    k, r, c = (a.ravel() for a in np.meshgrid(np.arange(slices), np.arange(stacks + 1),
                                              np.arange(2), indexing="ij"))
    ends = xz[k + c]
    positions = np.stack([ends[:, 0], y[r], ends[:, 1]], 1)
    texcoords = np.stack([1 - s[k + c], y[r] / height], 1)
    per_facet = 2 * (stacks + 1)
    tris = grid_triangles(stacks, 1)[None] + per_facet * np.arange(slices)[:, None, None]
    return MeshData(positions, tris.reshape(-1, 3), normals[k], texcoords)


@primitive(
    "gear", "spur gear with slanted teeth and a bore, standing from y = 0 to y = height",
    Float("major", "root radius of the teeth"),
    Float("minor", "radius of the bore"),
    Float("tooth-height", "how far the teeth stand out beyond the major radius"),
    Float("height", "thickness along Y"),
    Int("teeth", "number of teeth"),
    Int("stacks", "divisions along the height"),
    estimate=_estimate, check=_check,
)
def gear(major, minor, tooth_height, height, teeth, stacks) -> MeshData:
    slices = 4 * teeth
    xz, s = _profile(major, tooth_height, slices)
    outer = _outer_wall(xz, s, height, stacks)

    i, j = (x.ravel() for x in np.meshgrid(np.arange(stacks + 1), np.arange(slices + 1),
                                           indexing="ij"))
    a = j * 2 * np.pi / slices
    c, sn = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    bore = MeshData(np.stack([minor * c, i * height / stacks, minor * sn], 1),
                    grid_triangles(stacks, slices, flip=True),  # faces the axis
                    np.stack([-c, np.zeros_like(c), -sn], 1),
                    np.stack([s[j], i / stacks], 1))

    outer_r = major + tooth_height
    inner_xz = minor * np.stack([c[:slices], sn[:slices]], 1)
    caps = []
    for y, up in ((0.0, False), (height, True)):
        ring_xz = np.concatenate([inner_xz, xz[:slices]])  # row 0: bore edge, row 1: teeth
        pos = np.stack([ring_xz[:, 0], np.full(len(ring_xz), y), ring_xz[:, 1]], 1)
        uv = flat_texcoords(ring_xz, up, 2 * outer_r)
        # d/drow (outwards) x d/dcol (round towards +Z) points down: flip for the top.
        tris = grid_triangles(1, slices, flip=up, wrap=True)
        caps.append(MeshData(pos, tris, np.tile([0.0, 1.0 if up else -1.0, 0.0], (len(pos), 1)), uv))
    return MeshData.concatenate([outer, bore, *caps])
