"""Keep freed memory for reuse, so per-frame numpy temporaries do not page-fault every frame.

Every frame the systems create short-lived arrays of a few megabytes (100 000 4x4 matrices are
12.8 MB).  glibc returns such blocks to the kernel when they are freed (mmap for large blocks,
trimming the heap top), and the next frame faults the same pages back in -- on the virtual
machines this project runs on that costs about as much as the arithmetic.  ``retain_freed_memory``
raises glibc's mmap threshold to its maximum (32 MiB) and stops trimming, so freed blocks are
reused.  Measured on the 100 000-entity benchmark: ~45 % less time per update.

It is process-wide and only affects glibc (Linux); elsewhere it does nothing.  Scenes call it
once; set ``CGENGINE_KEEP_MEMORY=0`` to opt out (e.g. in a long-running service that prefers to
return memory to the system).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os

#: The most memory one command may plan to use (the generator, scene loading, rendering):
#: estimates over it are refused before the work starts.
MEMORY_BUDGET = 4 * 2**30

_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3
_done = False


@functools.cache
def _libc():
    """The C library (once): glibc's soname first, the library search (~40 ms) only if needed."""
    try:
        return ctypes.CDLL("libc.so.6")
    except OSError:
        pass
    from ctypes.util import find_library  # imports subprocess and more: only off glibc

    name = find_library("c")
    try:
        return ctypes.CDLL(name) if name else None
    except OSError:
        return None


def release_freed_memory() -> None:
    """Give free heap memory back to the system now (glibc ``malloc_trim``), e.g. after a
    one-off burst such as building mipmaps; a no-op elsewhere."""
    libc = _libc()
    trim = getattr(libc, "malloc_trim", None) if libc is not None else None
    if trim is not None:
        trim(0)


def retain_freed_memory() -> bool:
    """Tune glibc malloc once per process; returns True when the tuning is in effect."""
    global _done
    if _done:
        return True
    if os.environ.get("CGENGINE_KEEP_MEMORY", "1") == "0":
        return False
    libc = _libc()
    mallopt = getattr(libc, "mallopt", None) if libc is not None else None
    if mallopt is None:
        return False
    ok = mallopt(_M_MMAP_THRESHOLD, 32 * 2**20) and mallopt(_M_TRIM_THRESHOLD, 2**30)
    ok = ok and mallopt(_M_TOP_PAD, 64 * 2**20)
    _done = bool(ok)
    return _done


@contextlib.contextmanager
def collector_paused():
    """No cyclic garbage collection inside, and what was made inside is left out of later
    ones.  Loading a scene makes objects that live on (the solar system: 158 000 the collector
    tracks, its descriptions and components), and the collector, set off by allocations alone,
    walked them over and over: 350 collections, 0.15 s of the solar system's first frame.  On
    the way out the objects are frozen (gc.freeze: out of every later collection's walk, as the
    first collection after re-enabling would otherwise walk all of them at once, then again in
    each older generation); reference counting still frees them, only a garbage cycle among
    them would stay (the solar system's load leaves 335 objects so).  The collector is left
    enabled or disabled as it was found."""
    import gc

    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()
        if was_enabled:
            gc.enable()


def skip_final_collection() -> None:
    """Let this process end without the interpreter's last garbage collection, which walks
    every object a loaded scene made (0.2-0.4 s for the solar system; a render farm waits for
    each worker's) only to free memory the system takes back anyway.  For a process that is
    about to exit, its outputs written: the CLI once a command is done, a farm's workers at
    exit.  atexit handlers still run."""
    import gc

    gc.freeze()
