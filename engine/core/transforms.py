"""4x4 transform matrices, single and batched.

    matrices : (4, 4) or (N, 4, 4) float64, column-vector convention (p' = M @ p), so a chain of
               steps is ``M = S0 @ S1 @ ...`` and world = parent @ local.
    angles   : radians; rotations are counter-clockwise about the axis (right-hand rule).
"""

from __future__ import annotations

import numpy as np

from engine.core.normals import cross, normalize
from engine.core.steps import Rotate, Scale, Translate


def identities(n: int) -> np.ndarray:
    """(n, 4, 4) identity matrices."""
    out = np.zeros((n, 4, 4))
    out[:, [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    return out


def translations(offsets: np.ndarray) -> np.ndarray:
    """(N, 4, 4) translations by offsets (N, 3)."""
    v = np.asarray(offsets, dtype=np.float64).reshape(-1, 3)
    out = identities(len(v))
    out[:, :3, 3] = v
    return out


def scalings(factors: np.ndarray) -> np.ndarray:
    """(N, 4, 4) scalings by factors (N, 3); zero or negative factors are allowed."""
    s = np.asarray(factors, dtype=np.float64).reshape(-1, 3)
    out = np.zeros((len(s), 4, 4))
    out[:, 0, 0], out[:, 1, 1], out[:, 2, 2], out[:, 3, 3] = s[:, 0], s[:, 1], s[:, 2], 1.0
    return out


def rotations(angles: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """(N, 4, 4) rotations by angles (N,) radians about axes (N, 3) (normalised here; a zero axis
    falls back to +Y).  Rodrigues: R = c I + s [k]x + (1 - c) k k^T."""
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    k, _ = normalize(np.asarray(axes, dtype=np.float64).reshape(-1, 3))
    c, s = np.cos(a), np.sin(a)
    x, y, z = k[:, 0], k[:, 1], k[:, 2]
    t = 1.0 - c
    out = identities(len(a))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    return out


def static_step_matrices(steps: list) -> np.ndarray:
    """(N, 4, 4) the matrices of static Translate, Rotate or Scale steps, each kind made in
    one batch (the same values as ``static_step_matrix`` one step at a time)."""
    where: dict = {Translate: [], Rotate: [], Scale: []}
    for i, step in enumerate(steps):
        kind = next((k for k in where if isinstance(step, k)), None)
        if kind is None:
            raise TypeError(f"not a static step: {step!r}")
        where[kind].append(i)
    out = np.empty((len(steps), 4, 4))
    if where[Translate]:
        out[where[Translate]] = translations([steps[i].offset for i in where[Translate]])
    if where[Rotate]:
        out[where[Rotate]] = rotations(np.radians([steps[i].angle_deg for i in where[Rotate]]),
                                       [steps[i].axis for i in where[Rotate]])
    if where[Scale]:
        out[where[Scale]] = scalings([steps[i].factors for i in where[Scale]])
    return out


def static_step_matrix(step) -> np.ndarray:
    """The (4, 4) matrix of a static Translate, Rotate or Scale step."""
    if isinstance(step, Translate):
        return translations(step.offset)[0]
    if isinstance(step, Rotate):
        return rotations(np.radians(step.angle_deg), step.axis)[0]
    if isinstance(step, Scale):
        return scalings(step.factors)[0]
    raise TypeError(f"not a static step: {step!r}")


def cofactor3(m: np.ndarray) -> np.ndarray:
    """(n, 3, 3) normal matrices of (n, 3, 3) ``m``: the cofactor matrices, which transform normals
    like inverse(transpose(m)) * det(m) but stay finite for singular m (a zero scale gives zero
    normals, which the shading's normalisation handles) and flip with a negative determinant.

    Normals only need their direction (the backends normalise them per pixel), so each result
    is scaled to unit size (Frobenius norm), and m first where its products could over- or
    underflow: the plain cofactor grows as scale**2, so a model scaled by 1e-6 or 1e20 had
    normals that float32 cannot hold (1e-12: under the shading's zero-length threshold; 1e40:
    inf) and went unlit."""
    m = np.asarray(m, dtype=np.float64)
    size = _magnitude(m)
    if not ((size > 1e-100) & (size < 1e100)).all():  # the products could over- or underflow
        m = m / size
    c = np.empty_like(m)
    c0, c1, c2 = m[:, :, 0], m[:, :, 1], m[:, :, 2]
    c[:, :, 0], c[:, :, 1], c[:, :, 2] = cross(c1, c2), cross(c2, c0), cross(c0, c1)
    c /= _magnitude(c)
    return c


def _magnitude(m: np.ndarray) -> np.ndarray:
    """(n, 1, 1) Frobenius norm of each (3, 3) matrix (its largest |entry| where squaring would
    overflow or underflow), 1 where the matrix is zero or not finite."""
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        size = np.einsum("nij,nij->n", m, m)
    ok = np.isfinite(size) & (size > 1e-280)
    np.sqrt(size, out=size, where=ok)
    if not ok.all():
        big = np.abs(m[~ok].reshape(-1, 9)).max(axis=1, initial=0.0)
        size[~ok] = np.where((big > 0) & np.isfinite(big), big, 1.0)
    return size[:, None, None]


def max_axis_scale(matrices: np.ndarray) -> np.ndarray:
    """Largest column length of each upper-left 3x3: how much a unit sphere can grow.  (N,)"""
    m = np.asarray(matrices)[..., :3, :3]
    return np.sqrt(np.einsum("...ij,...ij->...j", m, m).max(axis=-1))


def transform_points(matrices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply (N, 4, 4) matrices to (N, 3) points, one each: (N, 3)."""
    m = np.asarray(matrices)
    return np.einsum("nij,nj->ni", m[:, :3, :3], points) + m[:, :3, 3]
