"""Rendering a Scene to an image, headless.

    render(scene, t, size, options, backend)        -> (h, w, 3) uint8 RGB, top row first
    render_frame(scene, t, size, options, backend)  -> the backend, to read colour, depth, ids

The backend instance is kept on the scene per name and size, so meshes and textures are uploaded
once however many frames are rendered; a new size (a resized window) replaces the old instance.

An image size (and an animation's frame count) whose estimated memory exceeds
:data:`MEMORY_BUDGET` is refused with a :class:`BudgetError` giving the estimate, before anything
is allocated: :data:`BYTES_PER_PIXEL` per backend (the soft backend's buffers, visibility buffer
and shading temporaries, measured at 127 bytes a pixel on a fully covered, lit and textured
frame; the gl backend's read-backs), plus 4 bytes a pixel for each frame an animated GIF/WebP
keeps until it is written.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

import numpy as np

from engine.core import interrupts
from engine.core.errors import BackendError, BudgetError, EngineError, UsageError
from engine.core.frame import RenderOptions
from engine.core.memory import MEMORY_BUDGET, release_freed_memory
from engine.io.budget import texture_backend_bytes
from engine.ecs.frame import build_frame
from engine.io.atomic import atomic_output, temporary_prefix


#: Peak bytes per pixel of one frame, per backend (another backend: the soft backend's figure);
#: gl measured on llvmpipe: colour, ids, depth, the read-back and the driver's copies (the
#: 16 of its buffers alone let a 16384^2 frame through as 4 GiB, which then peaked at 7.1 GB)
BYTES_PER_PIXEL = {"soft": 160, "gl": 28}
#: Bytes per pixel of each frame an animated GIF/WebP holds until it is written.  Frames go to
#: the encoder as they are drawn (engine.render.stream): Pillow's GIF writer keeps a palette
#: copy of each (1 byte a pixel, and its change against the frame before), the WebP encoder
#: only its compressed frames.  240 solar frames at 640x480 (74 Mpixels) peaked at 359 MB as
#: GIF and 282 MB as WebP, against 600 and 555 MB when every RGB frame was held.
ANIMATION_BYTES_PER_PIXEL = {"GIF": 2, "WEBP": 1}


def check_budget(backend: str, width: int, height: int, frames_held: int = 0,
                 texture_pixels: int = 0, animation: str = "GIF") -> None:
    """Refuse up front an image (and ``frames_held`` frames kept for an ``animation`` in that
    format, and the backend's copies of ``texture_pixels`` texture pixels) that would need
    more than MEMORY_BUDGET.  Raises BudgetError with the estimate."""
    per_pixel = BYTES_PER_PIXEL.get(backend, BYTES_PER_PIXEL["soft"])
    memory = width * height * (per_pixel
                               + frames_held * ANIMATION_BYTES_PER_PIXEL.get(animation, 4))
    textures = texture_backend_bytes(backend, texture_pixels)
    if memory + textures > MEMORY_BUDGET:
        if textures > memory:
            raise BudgetError(f"the scene's textures ({texture_pixels / 1e6:,.0f} Mpixels) "
                              f"would need about {(memory + textures) / 2**30:,.1f} GiB of "
                              f"memory with the {backend} backend (budget "
                              f"{MEMORY_BUDGET / 2**30:g} GiB); use smaller textures")
        held = f" and {frames_held} frames held for the animation" if frames_held else ""
        fewer = " or fewer --frames (or a frames_%04d.png pattern)" if frames_held else ""
        raise BudgetError(f"a {width}x{height} image{held} would need about "
                          f"{(memory + textures) / 2**30:,.1f} GiB of memory with the {backend} backend "
                          f"(budget {MEMORY_BUDGET / 2**30:g} GiB); use a smaller --size{fewer}")


def texture_pixels(scene) -> int:
    """Pixels of every texture the scene holds (the backends copy each)."""
    return sum(image.shape[0] * image.shape[1] for image in scene.textures.images)


def backend_for(scene, name: str, width: int, height: int, context=None):
    """The scene's backend instance for (name, size), created and given the resources once.
    ``context``: an existing moderngl context for the gl backend (the window's).
    Raises BudgetError, before allocating anything, when the size is over the memory budget,
    and BackendError (one line) when the backend cannot start, e.g. a size over the GPU's."""
    from engine.backends import backend_class, choose

    cache = scene.__dict__.setdefault("_backends", {})
    key = (name, width, height)
    if key not in cache:
        # a lent context is proof enough that the backend can run: no standalone probe
        cls = backend_class(name) if context is not None else choose(name)[0]
        check_budget(cls.name, width, height, texture_pixels=texture_pixels(scene))
        for old in [k for k in cache if k[0] == name]:  # one instance per backend name
            cache.pop(old).close()
        try:
            backend = cls(width, height, context=context) if context is not None \
                else cls(width, height)
            scene.meshes.build_lods()  # every level a frame may choose is uploaded with the rest
            backend.upload(scene.meshes.meshes, scene.textures.images)
        except EngineError:
            raise
        except Exception as exc:  # noqa: BLE001 - a driver's refusal (size, memory), in one line
            raise BackendError(f"the {cls.name} backend failed to start at {width}x{height}: "
                               f"{type(exc).__name__}: {exc}") from exc
        release_freed_memory()  # the upload's temporaries (mipmap building) are not needed again
        cache[key] = backend
    return cache[key]


def render_frame(scene, t: float = 0.0, size: tuple[int, int] | None = None,
                 options: RenderOptions | None = None, backend: str = "soft", context=None):
    """Update the scene to time t and draw it; returns the backend, whose ``read_color``,
    ``read_depth`` and ``read_ids`` give the buffers (e.g. for ``scene.pick``).  Without
    ``options``, the defaults with the scene's own axes switch (``<window axis>``)."""
    interrupts.check()  # every frame: a Ctrl-C or SIGTERM Python dropped is raised here
    if options is None:
        options = RenderOptions(axes=scene.desc.axes)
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


def encoded(rgb: np.ndarray, fmt: str) -> bytes:
    """An (h, w, 3) uint8 array as the bytes of an image file in Pillow's format ``fmt``."""
    buffer = io.BytesIO()
    to_image(rgb).save(buffer, format=fmt)
    return buffer.getvalue()


def image_format(path: str | os.PathLike) -> str:
    """Pillow's format name for the suffix of ``path`` (PNG without one).  Raises UsageError
    for a suffix Pillow cannot write."""
    from PIL import Image

    Image.init()  # Image.SAVE is filled by the plugins (PNG alone would find it empty)
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    fmt = Image.registered_extensions().get(suffix) if suffix else "PNG"
    if fmt not in Image.SAVE:
        raise UsageError(f"cannot write images as '{suffix}' ({os.fspath(path)}); use .png, "
                         ".jpg, .bmp, .tif, .webp or .gif")
    return fmt


def save_image(rgb: np.ndarray, path: str | os.PathLike) -> None:
    """Write a PNG (or any format Pillow writes, by the suffix) atomically.  Raises UsageError
    (an unknown suffix, an unwritable path, an image the format cannot hold)."""
    fmt = image_format(path)
    with atomic_output(path) as out:
        try:
            to_image(rgb).save(out, format=fmt)
        except (ValueError, KeyError) as exc:      # OSError: atomic_output says why
            raise UsageError(f"cannot write {os.fspath(path)} as {fmt}: {exc}") from None


#: Longest frame an animated GIF stores (16-bit hundredths of a second).
MAX_FRAME_MS = 655_350
#: A frame file name: one %d conversion (%04d, %3d...), any other percent sign written %%.
_FRAME_PATTERN = re.compile(r"^(?:[^%]|%%)*%0?[1-9]?[0-9]?d(?:[^%]|%%)*$")


def _frame_job(scene, size, options, backend: str, encode: str | None):
    """The farm job of an animation of ``scene`` (the options resolved here, as ``render``
    would, so that every worker draws the frame this process would)."""
    from engine.render.farm import SceneJob

    return SceneJob(scene=os.path.abspath(scene.path),
                    assets=tuple(os.path.abspath(a) for a in scene.assets),
                    size=tuple(size or scene.window),
                    options=options if options is not None else RenderOptions(axes=scene.desc.axes),
                    backend=backend, encode=encode)


def _frames(scene, times, size, options, backend: str, progress, farm, encode: str | None):
    """Each frame at ``times`` in order: arrays, or bytes in the format ``encode``; drawn here
    (``farm`` None) or by the farm's workers."""
    if farm is not None:
        from engine.render.farm import frame_images

        yield from frame_images(_frame_job(scene, size, options, backend, encode), times, farm,
                                progress, scene)
        return
    for i, t in enumerate(times):
        rgb = render(scene, t, size, options, backend)
        yield rgb if encode is None else encoded(rgb, encode)
        if progress is not None:
            progress(i + 1, len(times))


def _render_frame_files(scene, folder: str, name: str, times, size, options, backend: str,
                        progress, farm) -> None:
    """Numbered frames, all or nothing: rendered into a hidden folder beside them (made before
    the first frame, so a missing or read-only folder fails at once), then each put in place
    atomically; an error or a signal removes the hidden folder and any frame this run placed."""
    import shutil
    import tempfile

    where = folder or "."
    try:
        staging = tempfile.mkdtemp(prefix=temporary_prefix(Path(where), name), suffix=".tmp",
                                   dir=where)
    except FileNotFoundError:
        raise UsageError(f"cannot write {os.path.join(folder, name)}: folder {where} does not "
                         "exist") from None
    except OSError as exc:
        raise UsageError(f"cannot write {os.path.join(folder, name)}: {exc.strerror}") from None
    placed = []
    fmt = image_format(name % 0)  # staged in the frames' own format (PNG without a suffix)
    try:
        for i, encoded in enumerate(_frames(scene, times, size, options, backend, progress,
                                            farm, fmt)):
            _write_bytes(encoded, os.path.join(staging, str(i)))
        for i in range(len(times)):
            target = os.path.join(folder, name % i)
            new = not os.path.lexists(target)
            with open(os.path.join(staging, str(i)), "rb") as done, \
                    atomic_output(target) as out:
                shutil.copyfileobj(done, out)
            if new:
                placed.append(target)
    except BaseException:
        for target in placed:  # the set is whole or absent: take back the frames this run made
            with contextlib.suppress(OSError):
                os.unlink(target)
        raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _write_bytes(data: bytes, path: str) -> None:
    try:
        with open(path, "wb") as out:
            out.write(data)
    except OSError as exc:  # a full disk: one line, and the caller removes the staging folder
        raise UsageError(f"cannot write a frame into {os.path.dirname(path)}: "
                         f"{exc.strerror}") from None


def render_animation(scene, output, frames: int, fps: float, start: float = 0.0,
                     size=None, options=None, backend: str = "soft", progress=None,
                     farm=None) -> int:
    """Render ``frames`` frames from ``start`` at ``fps`` to an animated GIF/WebP, or to numbered
    PNGs when ``output`` contains a printf pattern (``frames_%04d.png``).  Every file is written
    atomically; an animation appears only once all its frames are done.  ``progress(i, n)`` is
    called as frames finish.  ``farm``: an ``engine.render.farm`` farm whose workers draw the
    frames (the same bytes as drawing them here).  Returns the number of frames written."""
    path = os.fspath(output)
    name = os.path.basename(path)
    pattern = "%" in name
    if pattern and not _FRAME_PATTERN.match(name):
        raise UsageError(f"a frame pattern holds one frame number like %04d (and %% for a "
                         f"percent sign), got '{name}'")
    if frames < 1 or not fps > 0:
        raise UsageError(f"an animation needs frames >= 1 and fps > 0, got {frames} and {fps:g}")
    fmt = os.path.splitext(path)[1].lstrip(".").upper()
    if not pattern and fmt not in ("GIF", "WEBP"):
        raise UsageError(f"an animation is written as .gif, .webp or a pattern like "
                         f"frames_%04d.png, not '{path}'")
    duration = 1000 / fps
    if not pattern and not duration <= MAX_FRAME_MS:
        raise UsageError(f"a GIF/WebP frame lasts at most {MAX_FRAME_MS / 1000:g} s: fps must be "
                         f"at least {1000 / MAX_FRAME_MS:g}, got {fps:g}")
    folder = os.path.dirname(path)
    if pattern:
        image_format(name % 0)
    from engine.backends import choose

    backend = choose(backend)[0].name  # every worker draws with the one chosen here
    width, height = size or scene.window
    check_budget(backend, width, height, 0 if pattern else frames, texture_pixels(scene),
                 animation=fmt)
    times = [start + i / fps for i in range(frames)]
    if pattern:
        _render_frame_files(scene, folder, name, times, size, options, backend, progress, farm)
        return frames
    where = folder or "."  # fail before the first frame, not after the last
    if not os.path.isdir(where):
        raise UsageError(f"cannot write {path}: folder {where} does not exist")
    if not os.access(where, os.W_OK):
        raise UsageError(f"cannot write {path}: folder {where} is not writable")
    from engine.render.stream import DrawFailed, FrameStream

    drawn = _frames(scene, times, size, options, backend, progress, farm, None)
    try:
        first = to_image(next(drawn))  # before the output exists: a first failure leaves none
        rest = [FrameStream(drawn, frames - 1, first)] if frames > 1 else []
        # the encoder takes each frame as it is drawn (engine.render.stream), not at the end
        with atomic_output(path) as out:
            first.save(out, format=fmt, save_all=True, append_images=rest,
                       duration=round(duration), loop=0)
    except DrawFailed as failed:
        raise failed.error from None
    finally:
        drawn.close()  # a farm's workers stop here, whatever ended the writing
    return frames
