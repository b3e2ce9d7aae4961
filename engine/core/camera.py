"""Camera matrices with OpenGL conventions (right-handed eye space looking down -Z, clip z in
[-w, w]), equal to pyglm's ``lookAt`` and ``perspective`` but in float64 and degenerate-safe.

    view, projection : (4, 4) float64
"""

from __future__ import annotations

import math

import numpy as np


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """View matrix.  Degenerate input is defined, not NaN: ``target == eye`` looks down -Z, and an
    ``up`` parallel to the view direction is replaced by the world axis least parallel to it."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    length = np.linalg.norm(forward)
    f = forward / length if length > 1e-300 else np.array([0.0, 0.0, -1.0])
    u = np.asarray(up, dtype=np.float64)
    side = np.cross(f, u)
    if np.linalg.norm(side) <= 1e-12 * max(np.linalg.norm(u), 1e-300):
        u = np.eye(3)[int(np.argmin(np.abs(f)))]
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
    proj[2, 3] = 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj
