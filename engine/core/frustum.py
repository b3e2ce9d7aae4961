"""View-frustum planes and the sphere test used for culling.

    planes : (6, 4) float64, rows (a, b, c, d) with unit (a, b, c) pointing into the frustum, so
             a point p is inside a plane when a p.x + b p.y + c p.z + d >= 0.
"""

from __future__ import annotations

import numpy as np


_AXES = np.array([0, 0, 1, 1, 2, 2])
_SIGNS = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])[:, None]


def frustum_planes(clip_from_world: np.ndarray) -> np.ndarray:
    """The six planes (left, right, bottom, top, near, far) of ``P @ V`` (Gribb & Hartmann:
    each is the sum or difference of the matrix's last row and one of the others)."""
    m = np.asarray(clip_from_world, dtype=np.float64)
    rows = m[3] + _SIGNS * m[_AXES]  # m3 + m0, m3 - m0, m3 + m1, ... (x -1: exactly m3 - mi)
    norms = np.linalg.norm(rows[:, :3], axis=1, keepdims=True)
    return rows / np.where(norms > 0, norms, 1.0)


def spheres_in_frustum(planes: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(N,) bool: the sphere is at least partly inside every plane.  Empty spheres (r < 0) are
    outside; NaN never counts as inside."""
    dist = centers @ planes[:, :3].T + planes[:, 3]  # (N, 6) signed distances
    return (radii >= 0) & (dist >= -radii[:, None]).all(axis=1)
