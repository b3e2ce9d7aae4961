"""Vector normalisation and automatic vertex normals that never produce NaN.

    vectors   : (N, 3) float64
    positions : (N, 3) float64; indices : (F, 3) int
"""

from __future__ import annotations

import numpy as np

from engine.core.tolerances import EPS_NORMAL2

#: A face whose edges e1, e2 from one corner have |e1 x e2| below this times |e1| |e2| (the sine
#: of the corner's angle) is degenerate: float64 rounding alone makes cross products that small.
SLIVER_SINE = 1e-14


def normalize(vectors: np.ndarray, fallback=(0.0, 1.0, 0.0), scale=1.0):
    """Unit vectors and a validity mask.

    Rows whose squared length is below ``EPS_NORMAL2 * scale**2`` cannot be normalised; they get
    ``fallback`` (a unit vector, or an (N, 3) array of them) and ``valid`` is False there.
    ``scale`` is a number or one per row (N,).

    Returns:
        unit : (N, 3) float64, every row of length 1
        valid : (N,) bool
    """
    v = np.asarray(vectors, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):
        length2 = np.einsum("ij,ij->i", v, v)
        valid = np.isfinite(length2) & (length2 > EPS_NORMAL2 * np.asarray(scale, np.float64) ** 2)
    if valid.all():  # the common case, in three numpy calls (this runs every frame)
        return v / np.sqrt(length2)[:, None], valid
    unit = np.empty_like(v)
    unit[valid] = v[valid] / np.sqrt(length2[valid])[:, None]
    fb = np.broadcast_to(np.asarray(fallback, dtype=np.float64), v.shape)
    unit[~valid] = fb[~valid]
    return unit, valid


def directions(vectors) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors of rows of any finite length, 1e-300 to 1e308, and a validity mask.

    Each row is divided by its largest component before its length is taken, so squaring
    neither overflows (a light's ``dir`` of 1e200 made an infinite length, and so a zero
    direction) nor underflows.  Zero or non-finite rows give (0, 0, 0) and valid False.

    Returns:
        unit : (N, 3) float64;  valid : (N,) bool
    """
    v = np.asarray(vectors, dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        big = np.abs(v).max(axis=1)
        valid = np.isfinite(v).all(axis=1) & (big > 0)
    scaled = np.zeros_like(v)
    np.divide(v, big[:, None], out=scaled, where=valid[:, None])
    length = np.sqrt(np.einsum("ij,ij->i", scaled, scaled))  # in [1, sqrt(3)] where valid
    unit = np.zeros_like(v)
    np.divide(scaled, length[:, None], out=unit, where=valid[:, None])
    return unit, valid


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (N, 3) arrays (np.cross costs ~5x more for small N)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Smooth normals: the sum of adjacent face normals weighted by triangle area.

    The weight comes for free from the cross product of two edges (its length is twice the area),
    which stays accurate for slivers where Heron's formula loses all precision.  Every test is
    relative to the triangle or vertex itself, never to the mesh's size, so a sliver or a small
    detail of a large mesh keeps its normal:

    * a face is degenerate (adds nothing) when |e1 x e2| <= SLIVER_SINE |e1| |e2|: there the cross
      product is float64 rounding noise (its error is about 1e-16 |e1| |e2|);
    * a vertex keeps the direction of its sum when that sum is not lost to cancellation: longer
      than 1e-12 of the summed lengths (EPS_NORMAL2), e.g. not for the shared corners of a
      two-sided sheet.  Otherwise, or with no usable face (isolated, unused, only degenerate
      faces), it gets +Y.

    Never returns NaN.

    Returns:
        normals : (N, 3) float64, unit length
    """
    p = np.asarray(positions, dtype=np.float64)
    f = np.asarray(indices, dtype=np.int64).reshape(-1, 3)
    with np.errstate(over="ignore", invalid="ignore"):  # coordinates near 1e308: inf, dropped
        e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
        face = cross(e1, e2)
        size2 = np.einsum("ij,ij->i", face, face)
        noise2 = SLIVER_SINE**2 * np.einsum("ij,ij->i", e1, e1) * np.einsum("ij,ij->i", e2, e2)
        usable = np.isfinite(size2) & np.isfinite(noise2) & (size2 > noise2)
    face[~usable] = 0.0
    size = np.sqrt(np.where(usable, size2, 0.0))
    # Scatter-add each face normal to its three corners (bincount is ~10x faster than add.at),
    # and the lengths added, which measure how much the sum may have cancelled.
    corners = f.ravel()
    acc = np.stack(
        [np.bincount(corners, np.repeat(face[:, k], 3), minlength=len(p)) for k in range(3)],
        axis=1,
    )
    total = np.bincount(corners, np.repeat(size, 3), minlength=len(p))
    unit, _ = normalize(acc, scale=total)
    return unit
