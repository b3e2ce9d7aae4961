"""The depth strategy both backends share: reversed Z into a float32 depth buffer.

GL's perspective matrix puts clip z in [-w, w] and stores depth = (z / w + 1) / 2.  With near =
1e-3 and far = 1e7 that depth is 1 - 2 near / distance for all but the nearest objects: values
crowded next to 1, where float32 (or a 24-bit buffer) has steps of 6e-8, so two surfaces 1000
units away must be ~30 units apart to be told apart.

Both backends therefore draw with z' = (w - z) / 2 instead, written into the projection's third
row in float64 (``depth_projection``), so no float32 subtraction of nearly equal numbers ever
happens.  The clip volume becomes 0 <= z' <= w (the same volume: z' = w is the near plane,
z' = 0 the far plane) and depth = z' / w: **1 at the near plane, 0 at the far plane and where
nothing is drawn; nearer is larger, and a fragment passes if its depth is greater or equal**.
For far >> near, depth ~ near / distance, and float32 keeps ~7 significant digits of that at
every distance: surfaces 1e-6 of their distance apart stay ordered from 1e-3 to 1e7.

The gl backend gets the matching window mapping from glClipControl(GL_ZERO_TO_ONE) and a
DEPTH_COMPONENT32F buffer; the soft backend's depth buffer is float32.
"""

from __future__ import annotations

import numpy as np

#: Clip space (x, y, z, w) -> (x, y, (w - z) / 2, w).
REVERSED_Z = np.array([[1.0, 0.0, 0.0, 0.0],
                       [0.0, 1.0, 0.0, 0.0],
                       [0.0, 0.0, -0.5, 0.5],
                       [0.0, 0.0, 0.0, 1.0]])
#: The depth of "nothing drawn" (the far plane).
CLEAR_DEPTH = 0.0


def depth_projection(projection: np.ndarray, remap: np.ndarray = REVERSED_Z) -> np.ndarray:
    """An OpenGL-convention projection (engine.core.camera.perspective) turned into the
    reversed-Z one both backends draw with, in float64 (``remap``: a gl backend without
    glClipControl passes the identity and keeps GL's own depth)."""
    return remap @ np.asarray(projection, np.float64)
