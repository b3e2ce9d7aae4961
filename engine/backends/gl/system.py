"""The GL calls moderngl does not offer, made through the system's OpenGL library.

libglvnd's libOpenGL (or libGL) dispatches each call to whichever context is current: the EGL one
or a window's.  Used for reversed Z (``depth.py``: a float32 depth texture, glClipControl) and
for uploading a texture's mip levels made on the CPU (``upload_levels``): moderngl can only
write levels that glGenerateMipmap allocated first.
"""

from __future__ import annotations

import ctypes

import numpy as np

GL_TEXTURE_2D = 0x0DE1
GL_RGB = 0x1907
GL_RGBA = 0x1908
GL_RGBA8 = 0x8058
GL_UNSIGNED_BYTE = 0x1401
GL_UNPACK_ALIGNMENT = 0x0CF5
GL_TEXTURE_MAX_LEVEL = 0x813D

_LIBRARIES = ("libOpenGL.so.0", "libGL.so.1")
_gl = None


def library():
    """The system's OpenGL library, with the entry points used here; RuntimeError without."""
    global _gl
    if _gl is None:
        errors = []
        for name in _LIBRARIES:
            try:
                lib = ctypes.CDLL(name)
                lib.glClipControl, lib.glTexImage2D, lib.glBindTexture  # noqa: B018
                lib.glPixelStorei, lib.glTexParameteri  # noqa: B018
                _gl = lib
                break
            except (OSError, AttributeError) as exc:
                errors.append(f"{name}: {exc}")
        else:
            raise RuntimeError("no OpenGL library with glClipControl (" + "; ".join(errors) + ")")
    return _gl


def upload_levels(texture, levels) -> None:
    """Give the moderngl RGBA8 ``texture`` (its context current) the mip ``levels`` 1.. of
    ``levels`` ((h, w, 3) uint8 each, level 0 first: level 0 is already in the texture), and
    make them its whole chain."""
    gl = library()
    gl.glBindTexture(GL_TEXTURE_2D, texture.glo)
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 1)
    for k, rgb in enumerate(levels[1:], start=1):
        h, w = rgb.shape[:2]
        rgb = np.ascontiguousarray(rgb, np.uint8)
        # RGB rows to the RGBA8 level: the driver adds the opaque alpha (a third faster than
        # an RGBA copy made in numpy first: the solar system's twelve chains 31 -> 20 ms)
        gl.glTexImage2D(GL_TEXTURE_2D, k, GL_RGBA8, w, h, 0, GL_RGB, GL_UNSIGNED_BYTE,
                        rgb.ctypes.data_as(ctypes.c_void_p))
    gl.glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
    gl.glPixelStorei(GL_UNPACK_ALIGNMENT, 4)
    gl.glBindTexture(GL_TEXTURE_2D, 0)
