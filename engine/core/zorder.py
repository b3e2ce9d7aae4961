"""Z-order (Morton) sorting: things near each other in space come near each other in a list.

Drawing in that order keeps a processor's caches warm: neighbouring SIMD lanes step the
similar chords of neighbouring path chunks over the same pixels (gl/paths.py: 25-30 % faster
than loop by loop on the solar system), and a GPU's post-transform vertex cache finds the
corners that neighbouring triangles share (engine.core.mesh.draw_order).
"""

from __future__ import annotations

import numpy as np

#: bits per axis of the codes (a 1024^3 grid over the points' bounding box)
BITS = 10


def _spread_bits(q: np.ndarray) -> np.ndarray:
    """The low 10 bits of ``q`` moved to every third bit (a Morton code's one axis)."""
    x = q.astype(np.uint64) & 0x3FF
    for shift, mask in ((16, 0x30000FF), (8, 0x300F00F), (4, 0x30C30C3), (2, 0x9249249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def spatial_order(points: np.ndarray) -> np.ndarray:
    """The order of ``points`` (n, 3) along a Z-order curve through their bounding box (the
    same for the same points; points in one cell of the grid come in no particular order)."""
    points = np.asarray(points, np.float64)
    if not len(points):
        return np.zeros(0, np.int64)
    lo, hi = points.min(axis=0), points.max(axis=0)
    top = (1 << BITS) - 1
    cells = (points - lo) / np.maximum(hi - lo, 1e-300) * top
    q = np.clip(np.nan_to_num(cells), 0, top).astype(np.int64)
    code = (_spread_bits(q[:, 0]) | _spread_bits(q[:, 1]) << np.uint64(1)
            | _spread_bits(q[:, 2]) << np.uint64(2))
    return np.argsort(code)  # a stable sort of a million codes took four times as long
