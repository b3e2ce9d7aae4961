"""Measured errors of a mesh's levels of detail kept on disk, keyed on the mesh: each mesh's
levels are measured once, not in every run's first seconds of motion.

Measuring how far a level lies from its mesh (engine.core.surface_error) takes about 10^5
point-triangle pairs a level: the solar system's three meshes' eleven levels are 1.2 million,
some 150 moving frames of ``MEASURE_PAIRS`` each (1-3 ms of every one).  The errors are a pure
function of the mesh and of the code that makes and measures its levels, so:

- **Key**: BLAKE2b of the mesh's positions and indices, the numpy version and the source of
  engine.core.simplify and engine.core.surface_error: other code never reads an old entry.
- **Where**: ``$CGENGINE_LOD_CACHE`` (a folder, or ``off``), else
  ``$XDG_CACHE_HOME/cg-scene-engine/lod``, else ``~/.cache/cg-scene-engine/lod``; at most
  ``MAX_ENTRIES``, the least recently used removed first.
- **Entry**: the measured errors of the mesh's first levels, finest first, as many as were
  measured (a short run leaves the rest to the next; engine.io.disk_cache.pack_arrays),
  checked with CRC-32; the folder is trusted as the other caches' are.  An entry longer than
  the mesh's levels, empty, or with an error that is NaN or negative, is not used.
- **When**: read when a moving frame first asks for a mesh's levels to be measured (nothing on
  the way to a first frame); written at the process's exit, the longest run of levels measured
  for each mesh.  Any failure leaves the levels to be measured as usual.
"""

from __future__ import annotations

import atexit

import numpy as np

from engine.io.disk_cache import (cache_folder, crc32, entry_key, pack_arrays, read_usable,
                                  source_digest, unpack_arrays, write_pending)

MAX_ENTRIES = 1024
_MAGIC = b"cgengine-lod 1\n"
_SUFFIX = ".lod"
#: the modules whose code decides a mesh's levels and what their errors measure
_MODULES = ("engine.core.simplify", "engine.core.surface_error")
_pending: dict = {}  # (folder, key) -> errors: entries written at exit


def folder() -> str | None:
    """The cache folder (not made yet), or None when the cache is off."""
    return cache_folder("CGENGINE_LOD_CACHE", "lod")


def key_of(mesh) -> str | None:
    """The key of ``mesh``'s levels; None when the cache is off."""
    if folder() is None:
        return None
    return entry_key((source_digest(_MODULES), np.__version__.encode(),
                      np.ascontiguousarray(mesh.positions, "<f8").tobytes(),
                      np.ascontiguousarray(mesh.indices, "<i8").tobytes()))


def lookup(key: str, count: int) -> np.ndarray | None:
    """The measured errors (1 to ``count`` of them) of entry ``key``; None on a miss or an
    unusable entry."""
    place = folder()
    if place is None:
        return None

    def use(payload):
        listed, _ = unpack_arrays(payload, copy=True)
        errors = dict(listed).get("errors")
        if (errors is None or len(listed) != 1 or errors.dtype.str != "<f8"
                or errors.ndim != 1 or not 0 < len(errors) <= count or np.isnan(errors).any()
                or (errors < 0).any()):
            raise ValueError("not this mesh's level errors")
        return errors

    return read_usable(place, key + _SUFFIX, _MAGIC, crc32, use, "level-of-detail cache")


def keep(key: str, errors) -> None:
    """Keep the measured ``errors`` of a mesh's first levels (finest first), written at the
    process's exit; a longer run kept later for the same mesh replaces it."""
    place = folder()
    if place is None:
        return
    if not _pending:
        atexit.register(flush)
    _pending[place, key] = np.asarray(errors, "<f8")


def flush() -> None:
    """Write the waiting entries (errors are logged at debug level)."""
    waiting = [(place, key, errors) for (place, key), errors in _pending.items()]
    _pending.clear()
    write_pending(waiting, "level-of-detail cache", _SUFFIX, _MAGIC, crc32,
                  lambda item: pack_arrays([("errors", item[2])]), MAX_ENTRIES)
