"""Camera matrices with OpenGL conventions (right-handed eye space looking down -Z, clip z in
[-w, w]), equal to pyglm's ``lookAt`` and ``perspective`` but in float64 and degenerate-safe.

    view, projection : (4, 4) float64
"""

from __future__ import annotations

import math

import numpy as np

from engine.core.normals import directions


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
    forward = np.asarray(target, dtype=np.float64) - eye
    (f,), (aimed,) = directions(forward)  # of any length: no overflow in the norm
    if not aimed:
        f = np.array([0.0, 0.0, -1.0])
    (u,), (upright,) = directions(up)
    if not upright:
        u = np.array([0.0, 1.0, 0.0])
    side = np.cross(f, u)
    if np.linalg.norm(side) <= PARALLEL:
        # Moving the eye by e d turns f by about -e d, so side ~ -e d x u and the screen's up
        # (side x f) tends to sign(u . f) times the part of d across f.
        d = np.array([1.0, 0.0, 0.0]) if abs(f[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
        u = d if u @ f >= 0 else -d
        side = np.cross(f, u)
    s = side / np.linalg.norm(side)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    return view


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
