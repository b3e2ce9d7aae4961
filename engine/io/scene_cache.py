"""Parsed world files kept on disk, keyed on their content: a big scene's XML is read once.

The original project's solar system is 7 MB of XML (4016 models, 64 000 curve points); reading
and checking it is about a third of the time to its first frame (0.3-0.5 s), where loading its
parsed form back takes 0.08-0.1 s.  So ``read_scene`` keeps the :class:`SceneDesc` of a world
file of at least ``MIN_BYTES`` without includes, pickled, and uses it again when the same bytes
are read under the same name:

- **Key**: BLAKE2b of the file's bytes, the name as given (the description's paths are
  relative to it), ``strict``, the Python and numpy versions and the reader's own source code
  (a changed reader never reads an old entry).  A file with includes is not kept: its
  description also depends on the other files and on where they were found.
- **Where**: ``$CGENGINE_SCENE_CACHE`` (a folder, or ``off``), else
  ``$XDG_CACHE_HOME/cg-scene-engine/scenes``, else ``~/.cache/cg-scene-engine/scenes``; at most
  ``MAX_ENTRIES`` files, the least recently used removed first.
- **Trust**: unpickling can run code, so an entry is read only from a folder this user owns that
  nobody else may write, and only when it is a regular file of this user's whose digest matches
  its payload (a truncated or altered entry is removed and the file parsed again).
- **Warnings**: those the parse logged are logged again on a hit, as the parse would have.
- **When written**: at the process's exit (or ``flush()``), not on the way to the first frame:
  pickling the solar system takes 0.2 s.
- Any failure to read or write the cache (a read-only or full disk, a foreign folder) leaves the
  scene parsed as usual; it is logged at debug level only.

Pickling goes through a dispatch table of its own, each description class rebuilt by calling it
with its fields: the dataclasses' generated ``__setstate__`` made loading four times slower.
"""

from __future__ import annotations

import atexit
import copyreg
import dataclasses
import hashlib
import io
import logging
import pickle
import sys

from engine.io.disk_cache import (cache_folder, entry_key, prune, read_usable, source_digest,
                                  write_entry)

log = logging.getLogger("engine.io")

#: smaller files parse in well under the time an entry's bookkeeping is worth
MIN_BYTES = 1 << 20
MAX_ENTRIES = 16
_MAGIC = b"cgengine-scene 1\n"
_DIGEST = 32
_SUFFIX = ".scene"
#: the modules whose code decides what a world file reads as
_READER_MODULES = ("engine.io.scene_xml", "engine.io.scene_xml_view", "engine.io.xml_fields",
                   "engine.io.xml_safe", "engine.io.scene_schema", "engine.io.scene_desc",
                   "engine.io.inputs", "engine.core.steps", "engine.core.errors")
_pending: list = []  # [(folder, key, desc)]: the entry written at exit


def folder() -> str | None:
    """The cache folder (not made yet), or None when the cache is off."""
    return cache_folder("CGENGINE_SCENE_CACHE", "scenes")


def lookup(name: str, data: bytes, strict: bool):
    """The cached SceneDesc of world file ``name`` with content ``data``, or None (a miss, or
    the cache off or unusable).  Its warnings are logged again."""
    place = folder()
    if place is None or len(data) < MIN_BYTES:
        return None
    desc = read_usable(place, _key(name, data, strict) + _SUFFIX, _MAGIC, _digest, pickle.loads,
                       "scene cache", (OSError, pickle.UnpicklingError, EOFError, AttributeError,
                                       ImportError, TypeError, ValueError, IndexError,
                                       RecursionError, MemoryError))
    if desc is None:
        return None
    for text in desc.warnings:
        log.warning("%s", text)
    return desc


def keep(name: str, data: bytes, strict: bool, desc) -> None:
    """Keep ``desc`` (just parsed from ``data``) for the next read of ``name``: written at the
    process's exit.  Only the latest description waits (an earlier one is written now)."""
    place = folder()
    if place is None or len(data) < MIN_BYTES or len(desc.files) != 1:
        return
    if _pending:
        flush()
    else:
        atexit.register(flush)
    _pending.append((place, _key(name, data, strict), desc))


def flush() -> None:
    """Write the waiting entry, if any (errors are logged at debug level; Ctrl-C while it is
    written at exit drops it, without a traceback)."""
    while _pending:
        place, key, desc = _pending.pop()
        try:
            _write(place, key, desc)
        except (OSError, pickle.PicklingError, RecursionError, TypeError, MemoryError) as exc:
            log.debug("scene cache: not written in %s (%s)", place, exc)
        except KeyboardInterrupt:
            _pending.clear()
            return


# ---------------------------------------------------------------------- key and trust

def _key(name: str, data: bytes, strict: bool) -> str:
    import numpy

    return entry_key((source_digest(_READER_MODULES), sys.version.encode(),
                      numpy.__version__.encode(), name.encode("utf-8", "surrogateescape"),
                      b"strict" if strict else b"lenient", data))


# ---------------------------------------------------------------------- reading and writing

def _digest(payload) -> bytes:
    return hashlib.blake2b(payload, digest_size=_DIGEST).digest()


def _write(place: str, key: str, desc) -> None:
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = _dispatch_table()
    pickler.dump(desc)
    write_entry(place, key + _SUFFIX, _MAGIC, buffer.getbuffer(), _digest)
    prune(place, _SUFFIX, MAX_ENTRIES)


_TABLE: dict | None = None


def _dispatch_table() -> dict:
    """Each description class pickled as a call of itself with its fields in order."""
    global _TABLE
    if _TABLE is None:
        from engine.core import steps
        from engine.core.errors import SourcePos
        from engine.io import scene_desc

        classes = (SourcePos, scene_desc.AssetRef, scene_desc.MaterialDesc,
                   scene_desc.ModelDesc, scene_desc.GroupDesc, scene_desc.LightDesc,
                   scene_desc.CameraDesc, scene_desc.SceneDesc, *steps.STATIC_STEPS,
                   *steps.TIMED_STEPS)
        _TABLE = dict(copyreg.dispatch_table)
        for cls in classes:
            _TABLE[cls] = _by_fields(cls)
    return _TABLE


def _by_fields(cls):
    names = tuple(field.name for field in dataclasses.fields(cls))
    assert all(field.init for field in dataclasses.fields(cls)), cls

    def reduce(obj):
        return cls, tuple(getattr(obj, name) for name in names)

    return reduce
