"""Rendering a Scene to an image, headless.

    render(scene, t, size, options, backend)        -> (h, w, 3) uint8 RGB, top row first
    render_frame(scene, t, size, options, backend)  -> the backend, to read colour, depth, ids

The backend instance is kept on the scene per name and size, so meshes and textures are uploaded
once however many frames are rendered; a new size (a resized window) replaces the old instance.
"""

from __future__ import annotations

import os

import numpy as np

from engine.core.frame import RenderOptions
from engine.core.memory import release_freed_memory
from engine.ecs.frame import build_frame
from engine.io.atomic import atomic_output


def backend_for(scene, name: str, width: int, height: int, context=None):
    """The scene's backend instance for (name, size), created and given the resources once.
    ``context``: an existing moderngl context for the gl backend (the window's)."""
    from engine.backends import choose

    cache = scene.__dict__.setdefault("_backends", {})
    key = (name, width, height)
    if key not in cache:
        for old in [k for k in cache if k[0] == name]:  # one instance per backend name
            cache.pop(old).close()
        cls, _ = choose(name)
        backend = cls(width, height, context=context) if context is not None else cls(width, height)
        backend.upload(scene.meshes.meshes, scene.textures.images)
        release_freed_memory()  # the upload's temporaries (mipmap building) are not needed again
        cache[key] = backend
    return cache[key]


def render_frame(scene, t: float = 0.0, size: tuple[int, int] | None = None,
                 options: RenderOptions | None = None, backend: str = "soft", context=None):
    """Update the scene to time t and draw it; returns the backend, whose ``read_color``,
    ``read_depth`` and ``read_ids`` give the buffers (e.g. for ``scene.pick``)."""
    width, height = size or scene.window
    scene.aspect = width / height
    scene.update(t)
    frame = build_frame(scene, width, height, options)
    target = backend_for(scene, backend, width, height, context)
    target.draw(frame)
    return target


def render(scene, t: float = 0.0, size: tuple[int, int] | None = None,
           options: RenderOptions | None = None, backend: str = "soft") -> np.ndarray:
    """The scene at time t as an (height, width, 3) uint8 RGB array, top row first."""
    return render_frame(scene, t, size, options, backend).read_color()


def to_image(rgb: np.ndarray):
    """A PIL image of an (h, w, 3) uint8 array."""
    from PIL import Image

    return Image.fromarray(np.ascontiguousarray(rgb), "RGB")


def save_image(rgb: np.ndarray, path: str | os.PathLike) -> None:
    """Write a PNG (or any format Pillow knows by the suffix) atomically."""
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".").upper() or "PNG"
    fmt = {"JPG": "JPEG"}.get(fmt, fmt)
    with atomic_output(path) as out:
        to_image(rgb).save(out, format=fmt)


def render_animation(scene, output, frames: int, fps: float, start: float = 0.0,
                     size=None, options=None, backend: str = "soft", progress=None) -> int:
    """Render ``frames`` frames from ``start`` at ``fps`` to an animated GIF/WebP, or to numbered
    PNGs when ``output`` contains a printf pattern (``frames_%04d.png``).  Every file is written
    atomically; an animation appears only once all its frames are done.  ``progress(i, n)`` is
    called after each frame.  Returns the number of frames written."""
    path = os.fspath(output)
    pattern = "%" in os.path.basename(path)
    images = []
    for i in range(frames):
        rgb = render(scene, start + i / fps, size, options, backend)
        if pattern:
            save_image(rgb, path % i)
        else:
            images.append(to_image(rgb))
        if progress is not None:
            progress(i + 1, frames)
    if not pattern:
        fmt = os.path.splitext(path)[1].lstrip(".").upper()
        if fmt not in ("GIF", "WEBP"):
            from engine.core.errors import UsageError

            raise UsageError(f"an animation is written as .gif, .webp or a pattern like "
                             f"frames_%04d.png, not '{path}'")
        with atomic_output(path) as out:
            images[0].save(out, format=fmt, save_all=True, append_images=images[1:],
                           duration=int(round(1000 / fps)), loop=0)
    return frames
