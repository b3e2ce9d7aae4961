"""The gl backend: moderngl, headless through EGL (Mesa llvmpipe on CI) or in the window.

Importing this package imports moderngl; the registry does that only when 'gl' is asked for.
"""

from engine.backends.gl.backend import GLBackend

__all__ = ["GLBackend"]
