"""Camera matrices with OpenGL conventions (right-handed eye space looking down -Z, clip z in
[-w, w]), equal to pyglm's ``lookAt`` and ``perspective`` but in float64 and degenerate-safe.

    view, projection : (4, 4) float64
"""

from __future__ import annotations

import math

import numpy as np



#: An up vector within this (relative) of the view direction counts as parallel to it.
PARALLEL = 1e-12


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """View matrix.  Degenerate input is defined, not NaN:

    * ``target == eye`` looks down -Z (OpenGL's default view);
    * ``up`` parallel to the view direction (a camera straight above or below its target)
      gives the limit of the view as the eye moves a vanishing step towards +Z (towards +X when
      the view is within 25 degrees of the Z axis): the picture of its neighbours, e.g. a camera
      straight above its target with up +Y has -Z at the top, as with the eye at z = 0.001;
    * a zero ``up`` (the XML refuses it) counts as +Y.
    """
    eye = np.asarray(eye, dtype=np.float64)
    ex, ey, ez = (float(v) for v in eye)
    tx, ty, tz = (float(v) for v in np.asarray(target, dtype=np.float64).reshape(3))
    f = _unit((tx - ex, ty - ey, tz - ez))  # of any length: no overflow in the norm
    if f is None:
        f = (0.0, 0.0, -1.0)
    u = _unit(tuple(float(v) for v in np.asarray(up, dtype=np.float64).reshape(3)))
    if u is None:
        u = (0.0, 1.0, 0.0)
    side = _cross(f, u)
    if math.sqrt(_dot(side, side)) <= PARALLEL:
        # Moving the eye by e d turns f by about -e d, so side ~ -e d x u and the screen's up
        # (side x f) tends to sign(u . f) times the part of d across f.
        d = (1.0, 0.0, 0.0) if abs(f[2]) > 0.9 else (0.0, 0.0, 1.0)
        u = d if _dot(u, f) >= 0 else tuple(-c for c in d)
        side = _cross(f, u)
    length = math.sqrt(_dot(side, side))
    s = tuple(c / length for c in side)
    u = _cross(s, f)
    view = np.array([[s[0], s[1], s[2], 0.0], [u[0], u[1], u[2], 0.0],
                     [-f[0], -f[1], -f[2], 0.0], [0.0, 0.0, 0.0, 1.0]])
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def _unit(v: tuple) -> tuple | None:
    """``v`` scaled to unit length (divided by its largest component first, so squaring
    neither overflows nor underflows: engine.core.normals.directions for one vector, in
    scalar arithmetic -- a view matrix is made every frame); None for a zero or non-finite v."""
    big = max(abs(c) for c in v)
    if not (big > 0 and math.isfinite(big)) or not all(math.isfinite(c) for c in v):
        return None
    scaled = tuple(c / big for c in v)
    length = math.sqrt(_dot(scaled, scaled))
    return tuple(c / length for c in scaled)


def _dot(a: tuple, b: tuple) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL projection matrix (``gluPerspective``)."""
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0] = f / aspect
    proj[1, 1] = f
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2.0 * near * (far / (near - far))  # 2 far near first overflows at far = 1e308
    proj[3, 2] = -1.0
    return proj


#: float32 can hold depths between these (the raster stage and the GPU work in float32)
_F32_TINY, _F32_HUGE = 1e-30, 1e30


def camera_problem(eye, target, up, fov_deg: float, near: float, far: float) -> str:
    """Why a camera cannot make an image ('' when it can): its view or projection matrix, or
    the frustum planes culling derives from them, overflow in float64, or its near and far
    planes are beyond what float32 depth holds.  Huge but finite numbers (1e308) are valid
    XML; they must not become a silent black picture."""
    if not (_F32_TINY <= near and far <= _F32_HUGE):
        return f"near {near:g} and far {far:g} are beyond what float32 depth holds " \
               f"({_F32_TINY:g} to {_F32_HUGE:g})"
    with np.errstate(all="ignore"):
        view = look_at(eye, target, up)
        try:
            clip = perspective(fov_deg, 1.0, near, far) @ view
        except (ZeroDivisionError, OverflowError):  # a fov of 5e-324 degrees: 1 / tan(0)
            return f"a field of view of {fov_deg:g} degrees is too narrow"
        planes = np.array([clip[3] + clip[i // 2] * (1 - 2 * (i % 2)) for i in range(6)])
        finite = np.isfinite(view).all() and np.isfinite(planes).all()
        if finite:  # camera-relative rendering subtracts the eye: the rest must fit float32
            finite = bool((np.abs(clip[:, :3]) < 3e38).all())
    return "" if finite else "its view or projection overflows float64"
