"""Parsed models kept on disk, keyed on the model file's content: a big model is parsed once.

Reading a ``.3d``/OBJ file costs about 0.15 ms a KiB on the pure-Python path (the solar system's
three models: 0.05 s of its first frame; the Stanford bunny's 3 MB: 0.5 s), where reading its
arrays back costs about a hundredth of that.  So ``read_obj`` keeps the :class:`MeshData` of a
file of at least ``MIN_BYTES`` and gives it again when the same bytes are read under the same
name:

- **Key**: BLAKE2b of the file's bytes, the name as given (the warnings name it), the numpy
  version and the source of the reader (engine.io.obj_read, engine.io.obj_scan,
  engine.core.normals, engine.core.mesh): a changed reader never reads an old entry.
- **Where**: ``$CGENGINE_MESH_CACHE`` (a folder, or ``off``), else
  ``$XDG_CACHE_HOME/cg-scene-engine/meshes``, else ``~/.cache/cg-scene-engine/meshes``; at most
  ``MAX_ENTRIES`` and ``MAX_BYTES``, the least recently used removed first.
- **Entry**: the arrays raw after a JSON header of their names, types and shapes and of the
  warnings the parse logged (engine.io.disk_cache.pack_arrays; the warnings are logged again
  on a hit, as the parse would have), checked with CRC-32; the folder is trusted as the other
  caches' are (engine.io.disk_cache).  The arrays go through MeshData's own checks again, so
  no entry can give a NaN or an index out of range.
- **When written**: at the process's exit (or ``flush()``), never on the way to the first frame.
- Any failure to read or write the cache leaves the file parsed as usual (logged at debug level
  only); a file that does not parse is never kept.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import threading

import numpy as np

from engine.io.disk_cache import (cache_folder, crc32, entry_key, pack_arrays, read_usable,
                                  source_digest, unpack_arrays, write_pending)

log = logging.getLogger("engine.io")

#: smaller files parse in about as long as an entry's bookkeeping takes
MIN_BYTES = 32 << 10
MAX_ENTRIES = 256
MAX_BYTES = 512 << 20
#: bytes of meshes held for writing at exit before they are written at once
MAX_PENDING = 256 << 20
_MAGIC = b"cgengine-mesh 1\n"
_SUFFIX = ".mesh"
#: the modules whose code decides what a model file reads as
_READER_MODULES = ("engine.io.obj_read", "engine.io.obj_scan", "engine.core.normals",
                   "engine.core.mesh")
_FIELDS = {"positions": "<f8", "indices": "<i8", "normals": "<f8", "texcoords": "<f8"}
_pending: list = []  # [(folder, key, mesh, warnings)]: entries written at exit


def folder() -> str | None:
    """The cache folder (not made yet), or None when the cache is off."""
    return cache_folder("CGENGINE_MESH_CACHE", "meshes")


def key_of(name: str, data: bytes) -> str | None:
    """The key of model file ``name`` with content ``data``; None when the cache is off or the
    file is too small to be kept."""
    if len(data) < MIN_BYTES or folder() is None:
        return None
    return entry_key((source_digest(_READER_MODULES), np.__version__.encode(),
                      name.encode("utf-8", "surrogateescape"), data))


def lookup(key: str):
    """The MeshData of entry ``key``, its warnings logged again; None on a miss or an unusable
    entry."""
    from engine.core.mesh import MeshData

    place = folder()
    if place is None:
        return None

    def use(payload):
        arrays, warnings = _arrays(payload)
        return MeshData(**arrays), warnings

    found = read_usable(place, key + _SUFFIX, _MAGIC, crc32, use, "mesh cache")
    if found is None:
        return None
    mesh, warnings = found
    for text in warnings:
        log.warning("%s", text)
    return mesh


@contextlib.contextmanager
def warnings_said():
    """A list that gathers the text of every warning this thread logs to ``engine.io`` inside
    the block (what a parse said, to be said again when its entry is read)."""
    said: list[str] = []
    thread = threading.get_ident()

    class Gather(logging.Handler):
        def emit(self, record):
            if record.thread == thread and record.levelno >= logging.WARNING:
                said.append(record.getMessage())

    handler = Gather()
    log.addHandler(handler)
    try:
        yield said
    finally:
        log.removeHandler(handler)


def keep(key: str, mesh, warnings: list[str]) -> None:
    """Keep ``mesh`` (just parsed from the file of ``key``, saying ``warnings``), written at the
    process's exit -- or now, before it, once the meshes waiting hold more than
    ``MAX_PENDING`` bytes (a long run that loads many big models holds no more than that for
    the cache)."""
    place = folder()
    if place is None:
        return
    if not _pending:
        atexit.register(flush)
    elif sum(_nbytes(waiting[2]) for waiting in _pending) + _nbytes(mesh) > MAX_PENDING:
        flush()
    _pending.append((place, key, mesh, list(warnings)))


def _nbytes(mesh) -> int:
    return sum(getattr(mesh, name).nbytes for name in _FIELDS if getattr(mesh, name) is not None)


def flush() -> None:
    """Write the waiting entries (errors are logged at debug level; Ctrl-C while they are
    written at exit drops the rest, without a traceback)."""
    def payload(item):
        _, _, mesh, warnings = item
        return pack_arrays([(name, getattr(mesh, name).astype(dtype, copy=False))
                            for name, dtype in _FIELDS.items() if getattr(mesh, name) is not None],
                           warnings=warnings)

    write_pending(_pending, "mesh cache", _SUFFIX, _MAGIC, crc32, payload, MAX_ENTRIES,
                  MAX_BYTES)


# ---------------------------------------------------------------------- entries

def _arrays(payload) -> tuple[dict, list[str]]:
    """(name -> array, warnings) of an entry's payload; ValueError unless it holds only
    MeshData's fields in their own types, positions and indices among them.  The arrays are
    copies (a mesh's arrays are its own)."""
    listed, extra = unpack_arrays(payload, copy=True)
    arrays = dict(listed)
    warnings = extra.get("warnings")
    if (not {"positions", "indices"} <= arrays.keys() or not isinstance(warnings, list)
            or not all(isinstance(text, str) for text in warnings)
            or any(_FIELDS.get(name) != a.dtype.str for name, a in arrays.items())):
        raise ValueError("not a mesh's arrays")
    return arrays, warnings
