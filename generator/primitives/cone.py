"""``cone RADIUS HEIGHT SLICES STACKS``: base disc at y = 0, apex at (0, HEIGHT, 0).

Angles a = j*2pi/slices with (x, z) = (cos a, sin a), as in the original.  The side is smooth:
the analytic normal of the cone is normalize(cos a, r/h, sin a).  The apex is ``slices`` vertices,
one per top triangle, each with the normal and texcoord s of the middle of its slice (the original
left a degenerate triangle there and one normal per column).

Texcoords ("readable"): the side's t = y/HEIGHT (up) and s = 1 - j/slices, growing to the right
as seen from outside; the base (a flat face looking down) is the whole image as a disc, seen from
below with +Z at the top.  ``--uv original``: the side's s = j/slices, which mirrors it.
"""

import numpy as np

from engine.core.mesh import MeshData
from generator.params import Float, Int
from generator.registry import primitive
from generator.surface import disc, grid_triangles, snap_zero


@primitive(
    "cone", "cone with its base disc at y = 0 and its apex at (0, height, 0)",
    Float("radius", "base radius"),
    Float("height", "height of the apex"),
    Int("slices", "divisions around the Y axis", minimum=3),
    Int("stacks", "divisions from base to apex"),
    estimate=lambda radius, height, slices, stacks: (
        slices + 1 + stacks * (slices + 1) + slices, slices + slices * (2 * stacks - 1)),
    original_uv=True,
)
def cone(radius: float, height: float, slices: int, stacks: int,
         uv: str = "readable") -> MeshData:
    base = disc(radius, slices, 0.0, up=False)

    i, j = (x.ravel() for x in np.meshgrid(np.arange(stacks), np.arange(slices + 1), indexing="ij"))
    a = j * 2 * np.pi / slices
    rho = radius * (1 - i / stacks)
    c, s = snap_zero(np.cos(a)), snap_zero(np.sin(a))
    side_pos = np.stack([rho * c, i * height / stacks, rho * s], 1)
    around = (lambda s: s) if uv == "original" else (lambda s: 1 - s)
    side_uv = np.stack([around(j / slices), i / stacks], 1)
    side_n = np.stack([c, np.full_like(c, radius / height), s], 1)

    mid = (np.arange(slices) + 0.5) * 2 * np.pi / slices
    apex_pos = np.tile([0.0, height, 0.0], (slices, 1))
    apex_uv = np.stack([around((np.arange(slices) + 0.5) / slices), np.ones(slices)], 1)
    apex_n = np.stack([np.cos(mid), np.full(slices, radius / height), np.sin(mid)], 1)

    normals = np.concatenate([side_n, apex_n])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # Rows go up (d/dy) and round (d/da): their cross product points outwards.
    top_row, apex = (stacks - 1) * (slices + 1), stacks * (slices + 1)
    k = np.arange(slices)
    tris = np.concatenate([grid_triangles(stacks - 1, slices),
                           np.stack([top_row + k, apex + k, top_row + k + 1], 1)])
    side = MeshData(np.concatenate([side_pos, apex_pos]), tris, normals,
                    np.concatenate([side_uv, apex_uv]))
    return MeshData.concatenate([base, side])
