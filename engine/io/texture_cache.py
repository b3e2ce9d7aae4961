"""Decoded images and their mip levels kept on disk, keyed on the image file's content.

Decoding the solar system's twelve JPEGs takes 0.16 s and making their mip levels 0.26 s of
CPU: on two cores, about a fifth of its time to the first frame even on the prefetch threads
(they take the cores the scene is built on).  Reading the same 36 MB back takes 0.02 s.  So an
image the scene loader decodes at its own size (AssetCache's prefetch) is kept, with every mip
level, and a later load of a file with the same bytes gets both without decoding anything:

- **Key**: BLAKE2b of the file's bytes, the Pillow and numpy versions and the source of the
  decoder and of the mip filter (engine.io.assets, engine.core.mipmaps): a changed decoder or
  filter never reads an old entry.  The name is not part of it: the same image under two names
  is kept once.
- **Where**: ``$CGENGINE_TEXTURE_CACHE`` (a folder, or ``off``), else
  ``$XDG_CACHE_HOME/cg-scene-engine/textures``, else ``~/.cache/cg-scene-engine/textures``; at
  most ``MAX_BYTES`` and ``MAX_ENTRIES``, the least recently used removed first.
- **Entry**: raw 8-bit arrays after a small JSON header of their shapes
  (engine.io.disk_cache.pack_arrays), checked with CRC-32
  (a third of BLAKE2b's time on 3 MB; nothing in an entry is run, so a digest against tampering
  buys nothing here, and the folder is trusted as the scene cache's is: engine.io.disk_cache).
  A header whose sizes do not make the image's mip chain, or a payload of another length, is a
  damaged entry: removed, and the image decoded again.
- **Sizes**: the memory budget (engine.io.budget) takes a kept image's size from its entry's
  header (:func:`kept_pixels`), so a scene whose images are all kept never imports Pillow on
  the way to its first frame; each file is hashed once a process for both.
- **When written**: at the process's exit (or ``flush()``), never on the way to the first frame.
- Any failure to read or write the cache leaves the image decoded as usual (logged at debug
  level only).
"""

from __future__ import annotations

import atexit
import hashlib
import logging
import os

import numpy as np

from engine.io.disk_cache import (ENTRY_ERRORS, cache_folder, crc32, entry_key, pack_arrays,
                                  peek_arrays, private, read_usable, source_digest,
                                  unpack_arrays, write_pending)

log = logging.getLogger("engine.io")

MAX_ENTRIES = 256
MAX_BYTES = 512 << 20
_MAGIC = b"cgengine-texture 2\n"
_SUFFIX = ".texture"
#: the modules whose code decides the pixels an image file decodes and filters to
_DECODER_MODULES = ("engine.io.assets", "engine.core.mipmaps")
_pending: list = []  # [(folder, key, image)]: entries written at exit
_keys: dict = {}      # (path, device, inode, size, mtime) -> key: each file hashed once
#: the largest JSON header of shapes read by kept_pixels (a mip chain of 16 levels: ~250 bytes)
_HEADER_BYTES = 4096


def folder() -> str | None:
    """The cache folder (not made yet), or None when the cache is off."""
    return cache_folder("CGENGINE_TEXTURE_CACHE", "textures")


def key_of(path) -> str | None:
    """The key of the image file at ``path`` (None when the cache is off or the file cannot be
    read; the decoder then says why).  A file is hashed once a process while it stays the same
    file of the same size and time (the memory budget asks before the loader does)."""
    if folder() is None:
        return None
    from engine.io.inputs import open_input

    try:
        handle, _ = open_input(path)  # a FIFO or a device is refused, never waited on
        with handle:
            info = os.fstat(handle.fileno())
            same = (os.fspath(path), info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns)
            if same in _keys:
                return _keys[same]
            content = hashlib.file_digest(handle, "blake2b")
    except OSError:  # NotRegularFile is one
        return None
    import PIL

    key = _keys[same] = entry_key((source_digest(_DECODER_MODULES), PIL.__version__.encode(),
                                   np.__version__.encode(), content.digest()))
    return key


def kept_pixels(path) -> int | None:
    """The pixels of the image kept for the file at ``path``, from its entry's header alone (the
    whole entry is checked when the image is read: :func:`lookup`), or None on a miss.  An entry
    is only made of an image decoded at its own size, so this is also what decoding it would
    give; the memory budget asks it instead of opening the image with Pillow (which, with its
    import, cost 25-40 ms of the solar system's first frame)."""
    key = key_of(path)
    place = folder()
    if key is None or place is None:
        return None
    entry = os.path.join(place, key + _SUFFIX)
    try:
        if not private(place):
            return None
        _, dtype, shape = peek_arrays(entry, _MAGIC, 4, _HEADER_BYTES)[0]  # level 0
        height, width, channels = shape  # ValueError unless three
        if dtype != "|u1" or min(height, width) <= 0 or channels != 4:
            raise ValueError("not an RGBA image")
    except ENTRY_ERRORS as exc:
        log.debug("texture cache: %s not used (%s)", entry, exc)
        return None
    return height * width


def lookup(key: str) -> np.ndarray | None:
    """The decoded image of entry ``key`` ((h, w, 4) uint8, bottom row first, read-only), its
    mip levels known to engine.core.mipmaps; None on a miss or an unusable entry."""
    place = folder()
    if place is None:
        return None
    levels = read_usable(place, key + _SUFFIX, _MAGIC, crc32, _levels, "texture cache")
    if levels is None:
        return None
    from engine.core.mipmaps import known_levels

    image = levels[0]
    known_levels(image, [image[..., :3], *levels[1:]])
    return image


def keep(key: str, image: np.ndarray) -> None:
    """Keep ``image`` (just decoded from the file of ``key``) with its mip levels, written at
    the process's exit."""
    place = folder()
    if place is None:
        return
    if not _pending:
        atexit.register(flush)
    _pending.append((place, key, image))


def flush() -> None:
    """Write the waiting entries (errors are logged at debug level; Ctrl-C while they are
    written at exit drops the rest, without a traceback)."""
    from engine.core.mipmaps import mip_levels

    def payload(item):
        levels = [item[2], *mip_levels(item[2])[1:]]
        return pack_arrays([(str(k), level) for k, level in enumerate(levels)])

    write_pending(_pending, "texture cache", _SUFFIX, _MAGIC, crc32, payload, MAX_ENTRIES,
                  MAX_BYTES)


# ---------------------------------------------------------------------- entries

def _levels(payload) -> list[np.ndarray]:
    """The arrays of an entry's payload, read-only views of it; ValueError unless they are 8-bit
    levels shaped as an RGBA image and then its RGB mip chain."""
    from engine.core.mipmaps import mip_sizes

    levels = [a for _, a in unpack_arrays(payload)[0]]
    if not levels or any(a.dtype != np.uint8 or a.ndim != 3 for a in levels):
        raise ValueError("no 8-bit levels")
    height, width, _ = levels[0].shape
    expected = [(height, width, 4)] + [(h, w, 3) for w, h in mip_sizes(width, height)[1:]]
    if [a.shape for a in levels] != expected:
        raise ValueError("its levels are not an image's mip chain")
    return levels
