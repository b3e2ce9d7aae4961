"""A frame's triangle draws handed to llvmpipe in pieces, so that it rasterizes one piece while
the drawing thread sets up the next.

llvmpipe (Mesa's CPU driver, what CI and most headless machines draw with) runs the vertex
shader and bins the triangles into tiles on the thread that calls the draw; its raster threads
start on a scene only when it is flushed.  A frame drawn and then read back therefore ran the
two stages one after the other, and while the drawing thread worked through the vertex stage
the raster threads -- one core of two -- had nothing to do.  A glFlush after every
``FLUSH_TRIANGLES`` triangles hands what is binned so far to the raster threads and lets the
drawing thread go on with the next piece.  The same triangles are drawn in the same order into
the same framebuffer, so the pixels are the same; only the start of their rasterization moves.
Measured interleaved on 2 cores, 512x512, camera turning (bench_panda3d's scenes): the Stanford
bunny 12.6 -> 9.5 ms a frame (one draw, cut into index ranges), 100 spheres 13.5 -> 11.7 ms
(cut between instances: ``InstanceBuffers`` gives a batch as pieces of whole instances).

Other drivers queue and overlap work themselves: for them ``pieces_of`` is unbounded and no
flush is made.
"""

from __future__ import annotations

import ctypes
import os

#: triangles binned between two flushes (bunny and sphere grids: 4-16 thousand are equally
#: good; a flush costs llvmpipe a scene set-up and a hand-over to its threads)
FLUSH_TRIANGLES = 8192


def _gl_flush():
    """glFlush of the system's OpenGL library (moderngl offers only glFinish, which waits);
    None where there is none to call."""
    for name in ("libOpenGL.so.0", "libGL.so.1"):
        try:
            return ctypes.CDLL(name).glFlush
        except (OSError, AttributeError):
            continue
    return None


def is_cpu_driver(ctx) -> bool:
    """Whether ``ctx`` draws with one of Mesa's CPU drivers (llvmpipe, softpipe)."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    return "llvmpipe" in renderer or "softpipe" in renderer


def cpu_driver_threads(ctx) -> int:
    """How many threads one of Mesa's CPU drivers rasterizes and runs compute work groups on
    (LP_NUM_THREADS, else one per CPU this process may run on); 1 for any other driver."""
    if not is_cpu_driver(ctx):
        return 1
    try:
        return max(int(os.environ["LP_NUM_THREADS"]), 1)
    except (KeyError, ValueError):
        return max(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                   else os.cpu_count() or 1, 1)


class Submitter:
    """Draws triangles and flushes after every ``flush_triangles`` of them (None: never)."""

    def __init__(self, flush_triangles: int | None):
        self._flush = _gl_flush() if flush_triangles else None
        self.limit = flush_triangles if self._flush is not None else None
        self._pending = 0

    def pieces_of(self, triangles: int) -> int | None:
        """How many instances of a mesh of ``triangles`` one piece holds (None: all)."""
        return None if self.limit is None else max(1, self.limit // max(triangles, 1))

    def draw(self, vao, mode, triangles: int, instances: int) -> None:
        """``instances`` of the ``triangles``-triangle mesh of ``vao``; a lone instance over
        the limit is drawn in index ranges of about the limit each."""
        if self.limit is None:
            vao.render(mode, instances=instances)
            return
        if instances == 1 and triangles > self.limit:
            step = 3 * self.limit
            for first in range(0, 3 * triangles, step):
                vao.render(mode, vertices=min(step, 3 * triangles - first), first=first)
                self._flush()
            self._pending = 0
            return
        vao.render(mode, instances=instances)
        self._pending += triangles * instances
        if self._pending >= self.limit:
            self._flush()
            self._pending = 0

    def begin(self) -> None:
        """A new frame: nothing binned since the last flush (the previous frame's read or
        finish flushed it)."""
        self._pending = 0
