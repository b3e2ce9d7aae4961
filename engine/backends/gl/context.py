"""Standalone OpenGL contexts for the gl backend: made through EGL (headless), released cleanly.

Why releasing needs care: glcontext makes a new EGL context current and, on release, destroys it
without unbinding it.  A destroyed context that is still current poisons the thread: a GLX window
that pyglet opens afterwards (``engine run`` probed gl before opening its window) then has no
usable default framebuffer, and every draw fails with "invalid framebuffer operation" -- a black
window.  So each context made here remembers its EGL handle, and ``release`` unbinds it when it
is still the thread's current one (never another context, such as a headless pyglet window's).
"""

from __future__ import annotations

import ctypes
import functools

#: Attempts, in order: EGL with the Linux library names (skips ctypes' slow library search),
#: EGL found by the search, then the platform's default.
_ATTEMPTS = ({"backend": "egl", "libgl": "libGL.so.1", "libegl": "libEGL.so.1"},
             {"backend": "egl"}, {})


@functools.cache
def _egl():
    """libEGL with the three entry points used here, or None where it cannot be loaded."""
    try:
        lib = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return None
    lib.eglGetCurrentContext.restype = ctypes.c_void_p
    lib.eglGetCurrentDisplay.restype = ctypes.c_void_p
    lib.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    lib.eglMakeCurrent.restype = ctypes.c_uint
    return lib


def _current_egl_context() -> int | None:
    lib = _egl()
    return lib.eglGetCurrentContext() if lib is not None else None


def create_context():
    """A standalone context: EGL first (headless, Mesa llvmpipe here), then the platform's
    default.  Raises RuntimeError naming what was tried."""
    import moderngl

    errors = []
    for kwargs in _ATTEMPTS:
        try:
            ctx = moderngl.create_standalone_context(require=330, **kwargs)
        except Exception as exc:  # noqa: BLE001 - any driver failure is reported, not raised
            errors.append(f"{kwargs.get('backend', 'default')}: {exc}")
            continue
        # glcontext leaves a new context current: this is its EGL handle
        ctx.extra = {"egl": _current_egl_context() if kwargs.get("backend") == "egl" else None}
        return ctx
    raise RuntimeError("could not create an OpenGL 3.3 context (" + "; ".join(errors) + ")")


def release_context(ctx) -> None:
    """Release a context made by ``create_context``, and leave no destroyed context current."""
    handle = (getattr(ctx, "extra", None) or {}).get("egl")
    ctx.release()
    lib = _egl()
    if handle and lib is not None and lib.eglGetCurrentContext() == handle:
        lib.eglMakeCurrent(lib.eglGetCurrentDisplay(), None, None, None)


_probed = None  # the context probe() made, unbound, kept for the first backend to take


def probe() -> str:
    """'' when a standalone OpenGL 3.3 context can be made here, else why not.  The context it
    makes is kept, unbound, for :func:`take_probed` (a headless render probes and then makes
    its backend at once: one EGL context instead of two, 15-20 ms)."""
    global _probed
    try:
        ctx = create_context()
    except RuntimeError as exc:
        return str(exc)
    lib, handle = _egl(), ctx.extra.get("egl")
    if _probed is None and handle and lib is not None and lib.eglGetCurrentContext() == handle:
        lib.eglMakeCurrent(lib.eglGetCurrentDisplay(), None, None, None)
        _probed = ctx
    else:
        release_context(ctx)
    return ""


def take_probed():
    """The context the last probe made, once (not current: enter it before use), or None."""
    global _probed
    ctx, _probed = _probed, None
    return ctx
