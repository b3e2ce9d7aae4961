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
    forward = np.asarray(target, dtype=np.float64) - eye
    length = np.linalg.norm(forward)
    f = forward / length if length > 1e-300 else np.array([0.0, 0.0, -1.0])
    u = np.asarray(up, dtype=np.float64)
    if not np.any(u):
        u = np.array([0.0, 1.0, 0.0])
    side = np.cross(f, u)
    if np.linalg.norm(side) <= PARALLEL * np.linalg.norm(u):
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
    proj[2, 3] = 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj
