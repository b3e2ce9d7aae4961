"""Reversed Z in OpenGL (engine.core.depth): a float32 depth buffer and the [0, 1] depth range.

moderngl creates 24-bit depth textures and does not expose glClipControl, so the two GL calls
that make reversed Z work are made here through the system's OpenGL library (``system.py``):

- glTexImage2D(..., GL_DEPTH_COMPONENT32F, ...) re-specifies a depth texture as float32;
- glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE) makes window depth = z / w (no (z + 1) / 2,
  which would round every far depth to the float32 steps next to 0.5).

Both are core OpenGL 4.5 (Mesa llvmpipe has them).  Where they cannot be had (macOS's OpenGL
4.1, or no libOpenGL to call them through), ``convention()`` answers GL's standard depth instead:
24-bit, [-1, 1] clip z, less-or-equal, read back as 1 - depth so the buffer means the same.
"""

from __future__ import annotations

import logging

import numpy as np

from engine.backends.gl.system import library
from engine.core.depth import REVERSED_Z

log = logging.getLogger("engine.backends")

GL_TEXTURE_2D = 0x0DE1
GL_DEPTH_COMPONENT = 0x1902
GL_DEPTH_COMPONENT32F = 0x8CAC
GL_FLOAT = 0x1406
GL_LOWER_LEFT = 0x8CA1
GL_NEGATIVE_ONE_TO_ONE = 0x935E
GL_ZERO_TO_ONE = 0x935F

def make_float(depth_texture, width: int, height: int) -> None:
    """Re-specify a moderngl depth texture as DEPTH_COMPONENT32F (its context current)."""
    gl = library()
    gl.glBindTexture(GL_TEXTURE_2D, depth_texture.glo)
    gl.glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, width, height, 0,
                    GL_DEPTH_COMPONENT, GL_FLOAT, None)
    gl.glBindTexture(GL_TEXTURE_2D, 0)


def zero_to_one(enabled: bool) -> None:
    """Window depth = z / w (enabled) or GL's default (z / w + 1) / 2, for the current context."""
    library().glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE if enabled else GL_NEGATIVE_ONE_TO_ONE)


class Reversed:
    """Reversed Z (engine.core.depth): float32, z' in [0, w], greater-or-equal, cleared to 0."""

    matrix = REVERSED_Z
    clear, func, empty = 0.0, ">=", "d <= 0.0"

    def prepare(self, depth_texture, width: int, height: int) -> None:
        make_float(depth_texture, width, height)

    def begin(self) -> None:
        zero_to_one(True)

    def end(self) -> None:
        zero_to_one(False)

    @staticmethod
    def to_reversed(depth: np.ndarray) -> np.ndarray:
        return depth


class Standard:
    """GL's own depth, for drivers without glClipControl: less precise far away."""

    matrix = np.eye(4)
    clear, func, empty = 1.0, "<=", "d >= 1.0"

    def prepare(self, depth_texture, width: int, height: int) -> None:
        pass

    def begin(self) -> None:
        pass

    def end(self) -> None:
        pass

    @staticmethod
    def to_reversed(depth: np.ndarray) -> np.ndarray:
        return 1.0 - depth


def convention(ctx):
    """Reversed Z where it can be set up, else GL's standard depth (said, as a warning)."""
    try:
        if ctx.version_code < 450 and "GL_ARB_clip_control" not in ctx.extensions:
            raise RuntimeError(f"OpenGL {ctx.version_code} without ARB_clip_control")
        library()
        return Reversed()
    except RuntimeError as exc:
        log.warning("gl backend: standard depth buffer, less precise far away (%s)", exc)
        return Standard()
