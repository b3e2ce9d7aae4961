"""Finding and loading the files a scene names, each exactly once per scene.

A path resolves relative to the file that names it, then against each search folder
(``--assets DIR``) in order.  Models and textures are cached by their resolved real path, so a
model used by 4000 entities is read once, and nothing the scene does not name is read.
"""

from __future__ import annotations

import errno
import logging
import os
import stat
from pathlib import Path

import numpy as np

from engine.core.errors import EngineError, FormatError, MissingFileError
from engine.io.inputs import describe_kind as _kind
from engine.io.inputs import open_input, rooted
from engine.io.obj_read import read_obj
from engine.io.budget import AssetCost
from engine.io.scene_desc import AssetRef

log = logging.getLogger("engine.io")


def resolve(ref: AssetRef, search: list[Path]) -> Path:
    """The existing regular file ``ref`` names.  Raises FormatError listing every path tried,
    and what was wrong where something was there (a FIFO, a folder, a name too long)."""
    written = Path(ref.path)
    tried = [Path(rooted(ref.path))] if written.is_absolute() else \
        [ref.base / written, *(d / written for d in search)]
    found = []
    for candidate in tried:
        try:
            mode = candidate.stat().st_mode
        except OSError as exc:  # missing, or a name too long, a folder we may not search
            if exc.errno not in (errno.ENOENT, errno.ENOTDIR):
                found.append(f"{candidate}: {exc.strerror}")
            continue
        if stat.S_ISREG(mode):
            return candidate
        found.append(f"{candidate}: {_kind(mode)}")
    shown = ", ".join(str(p) for p in dict.fromkeys(tried))
    if found:
        raise FormatError(f"file '{ref.path}' cannot be read ({'; '.join(found)}; tried: "
                          f"{shown})", ref.pos)
    raise MissingFileError(f"file '{ref.path}' not found (tried: {shown})", ref.pos)


#: Largest texture side kept.  Larger images are downscaled (keeping their aspect ratio, with an
#: area filter) to this with a warning: 8192 is within every GL 4 driver's GL_MAX_TEXTURE_SIZE
#: (at least 16384 there) and keeps one RGBA level at most 256 MiB (the soft backend's float32
#: mip chain at most 1.3 GiB).
MAX_TEXTURE_SIDE = 8192
#: Images with more pixels than this are not decoded at all (a warning and the fallback texture):
#: decoding one would need 4 bytes a pixel before it could be downscaled (512 MiB here).  JPEGs
#: are decoded at 1/2, 1/4 or 1/8 scale when that still covers the downscaled size, so they
#: stay under it from their header alone.
MAX_TEXTURE_PIXELS = 2**27


def read_texture(path: Path) -> np.ndarray:
    """Decode an image to (h, w, 4) uint8 RGBA, bottom row first, at most
    :data:`MAX_TEXTURE_SIDE` on a side (downscaled with a warning).  Raises FormatError
    (undecodable, or more than :data:`MAX_TEXTURE_PIXELS` to decode)."""
    import warnings

    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            # the sizes are checked here; Pillow's bomb warning would be a multi-line duplicate
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            handle, _ = open_input(path)  # a FIFO or a device is refused, never waited on
            with handle, Image.open(handle) as img:
                rgba = np.asarray(_decode_within_limits(img, path))
    except Image.DecompressionBombError:
        raise FormatError(f"image is too large to decode (more than {MAX_TEXTURE_PIXELS:,} "
                          "pixels)", None) from None
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise FormatError(f"cannot decode image: {exc}", None) from None
    return np.ascontiguousarray(rgba[::-1])


def _decode_within_limits(img, path: Path):
    """img as an RGBA PIL image of at most MAX_TEXTURE_SIDE a side."""
    from PIL import Image

    width, height = img.size
    if max(width, height) <= MAX_TEXTURE_SIDE:
        return img.convert("RGBA")
    scale = MAX_TEXTURE_SIDE / max(width, height)
    size = (max(1, round(width * scale)), max(1, round(height * scale)))
    img.draft(None, size)             # JPEG: decode at a reduced scale that still covers size
    decoded = img.size[0] * img.size[1]
    if decoded > MAX_TEXTURE_PIXELS:
        raise FormatError(f"image is {width}x{height}, too large to decode (more than "
                          f"{MAX_TEXTURE_PIXELS:,} pixels)", None)
    log.warning("texture %s is %dx%d, larger than the %d pixels a side supported; downscaled "
                "to %dx%d", path, width, height, MAX_TEXTURE_SIDE, *size)
    return img.convert("RGBA").resize(size, Image.Resampling.BOX)


def _fetch(path: Path, keep: bool) -> np.ndarray:
    """read_texture through the texture cache (engine.io.texture_cache): an image read back
    comes with its mip levels; one decoded here is kept (``keep``: its levels are wanted too)
    to be written at the process's exit."""
    from engine.io import texture_cache

    key = texture_cache.key_of(path)
    if key is not None:
        image = texture_cache.lookup(key)
        if image is not None:
            return image
    image = read_texture(path)
    if key is not None and keep:
        texture_cache.keep(key, image)
    return image


def _levels_of(decoded) -> None:
    """The prefetch's second job: the mip levels of the image ``decoded`` (a Future of it),
    kept for the backends' upload (engine.core.mipmaps.levels_ahead)."""
    from engine.core.mipmaps import levels_ahead

    if decoded.exception() is None:
        levels_ahead(decoded.result())


class AssetCache:
    """Resolved path -> loaded resource, for one scene.

    ``prefetch_textures`` decodes the scene's images, and makes their mip levels, on threads
    of its own while the caller builds the scene: Pillow's decoder and numpy's array passes
    release the GIL, so on two cores the solar system's twelve textures cost its first frame
    little of their 0.3 s.  Only images the loader would keep as they are (no downscale, which
    warns) are prefetched, through the texture cache (engine.io.texture_cache: an image whose
    file was decoded before comes back with its levels, nothing decoded); a failure to decode
    is raised where ``texture`` asks for it, as before."""

    def __init__(self, search: list[Path] | None = None):
        self.search = [Path(p) for p in (search or [])]
        self._meshes: dict[str, object] = {}
        self._textures: dict[str, np.ndarray | None] = {}
        self._keys: dict[tuple[Path, str], tuple[Path, str]] = {}
        self._plain: dict[str, Path] = {}   # key -> path of images decoded at their own size
        self._decoding: dict[str, object] = {}  # key -> Future of read_texture
        self._pool = None

    def _resolve(self, ref: AssetRef) -> tuple[Path, str]:
        """(path, canonical key) of ``ref``; the same (folder, text) is looked up once."""
        memo = (ref.base, ref.path)
        found = self._keys.get(memo)
        if found is None:
            path = resolve(ref, self.search)
            found = self._keys[memo] = (path, os.path.realpath(path))
        return found

    def cost(self, desc) -> AssetCost:
        """The sizes of the scene's distinct models and textures, from the files' sizes and the
        images' headers (nothing parsed or decoded): for the memory budget.  What cannot be
        found is left out here and reported when it is loaded."""
        from engine.io.budget import texture_pixels

        # the groups in the builder's order (each group's models, then its children): the
        # prefetch decodes the images in the order they are asked for
        cost, stack = AssetCost(), list(reversed(desc.groups))
        while stack:
            group = stack.pop()
            stack.extend(reversed(group.children))
            for model in group.models:
                refs = [(model.file, cost.model_bytes)]
                if model.texture is not None:
                    refs.append((model.texture, cost.texture_pixels))
                for ref, table in refs:
                    try:
                        path, key = self._resolve(ref)
                    except EngineError:
                        continue
                    if key in table:
                        continue
                    if table is cost.model_bytes:
                        table[key] = os.path.getsize(path)
                    else:
                        table[key], cost.decode_pixels[key] = texture_pixels(path)
                        if 0 < table[key] == cost.decode_pixels[key]:
                            self._plain[key] = path
        return cost

    def prefetch_textures(self, levels: bool = True) -> None:
        """Start decoding the images ``cost`` found, then (``levels``) making their mip levels
        (see the class docstring); ``finish`` waits for it."""
        if not self._plain or self._pool is not None:
            return
        from concurrent.futures import ThreadPoolExecutor

        from engine.core.cores import machine_cores

        # two even on two cores: one decodes while the other waits for the GIL (the solar
        # system's load 0.64 -> 0.56 s; more threads slowed the building thread down)
        self._pool = ThreadPoolExecutor(min(4, max(2, machine_cores())),
                                        thread_name_prefix="textures")
        for key, path in self._plain.items():
            self._decoding[key] = self._pool.submit(_fetch, path, levels)
        if levels:
            for key in self._plain:  # the levels after every image: texture() waits less
                self._pool.submit(_levels_of, self._decoding[key])

    def finish(self, cancel: bool = False) -> None:
        """Wait for the prefetch thread to end (``cancel``: after what it is doing now, for a
        scene that failed to load).  Nothing it made is lost; nothing runs after the load."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=cancel)
            self._pool = None

    def mesh(self, ref: AssetRef):
        """(canonical path, MeshData).  Raises FormatError (missing file or bad model)."""
        path, key = self._resolve(ref)
        if key not in self._meshes:
            self._meshes[key] = read_obj(path)
        return key, self._meshes[key]

    def texture(self, ref: AssetRef):
        """(key, image) or (key, None) when missing or unreadable -- a warning, not an error:
        the caller shows a fallback texture and rendering continues."""
        try:
            path, key = self._resolve(ref)
        except EngineError as exc:
            key = f"missing:{ref.path}"
            if key not in self._textures:
                log.warning("%s; using the fallback texture", exc)
                self._textures[key] = None
            return key, None
        if key not in self._textures:
            decoding = self._decoding.pop(key, None)
            try:
                self._textures[key] = (decoding.result() if decoding is not None
                                       else read_texture(path))
            except FormatError as exc:
                where = f"{ref.pos}: " if ref.pos else ""
                log.warning("%stexture %s: %s; using the fallback texture", where, path, exc.message)
                self._textures[key] = None
        return key, self._textures[key]
