"""A scene's path chunks and their finest level kept on disk, keyed on the loops' points.

Building the solar system's 4014 loops into chunks (engine.core.paths.build_levels: every
level's chord counts and errors, the chunks' bounding spheres) and sampling the finest level the
first frame draws take 0.12-0.25 s of its time to the first frame; reading the same 24 MB back
takes about 0.02 s.  So the scene's paths, when they have at least ``MIN_SEGMENTS`` segments,
are kept after the first run and read back by the next one with the same loops:

- **Key**: BLAKE2b of the loops' points, their periods, the finest error, the numpy version and
  the source of engine.core.paths and engine.core.curves (a changed builder never reads an
  old entry).  The scene file is not part of it: the same orbits in another file are a hit.
- **Where**: ``$CGENGINE_PATH_CACHE`` (a folder, or ``off``), else
  ``$XDG_CACHE_HOME/cg-scene-engine/paths``, else ``~/.cache/cg-scene-engine/paths``; at most
  ``MAX_ENTRIES`` and ``MAX_BYTES``, the least recently used removed first.
- **Entry**: PathLevels' arrays (engine.io.disk_cache.pack_arrays), and the finest level's
  points when they were sampled, checked with CRC-32; their shapes, ranges and values are
  checked again on reading (the folder is trusted as the other caches' are), and they are
  read-only views of the entry (nothing changes a PathLevels' arrays).  The curves
  themselves are rebuilt from the loops.
- **Coarser levels**: each sampled one in an entry of its own (``<key>-<level>``), read when a
  frame first draws that level (PathLevels.stored): a render of the solar system's opening
  view wants level 1 for six chunks, and sampling the whole level took 40-45 ms of its first
  frame, reading it 5; the window's first frame draws the finest level only, so it reads no
  more than before.
- **When written**: at the process's exit (or ``flush()``), never on the way to the first frame:
  the chunks' entry (again when it lacked the finest level and this run sampled it) and the
  levels this run sampled that are not kept yet.
- Any failure to read or write the cache leaves the paths built as usual (logged at debug level).
"""

from __future__ import annotations

import atexit
import logging
import os

import numpy as np

from engine.io.disk_cache import (cache_folder, crc32, entry_key, pack_arrays, read_usable,
                                  source_digest, unpack_arrays, write_pending)

log = logging.getLogger("engine.io")

#: fewer segments are built in a few milliseconds
MIN_SEGMENTS = 4096
MAX_ENTRIES = 128  # a scene's chunks and its levels are an entry each
MAX_BYTES = 512 << 20
_MAGIC = b"cgengine-paths 1\n"
_SUFFIX = ".paths"
_BUILDER_MODULES = ("engine.core.paths", "engine.core.curves")
#: PathLevels' arrays by name: their types (the ``pieces`` of level k are named ``pieces<k>``)
_TYPES = {"seg_chunk": "<i8", "chunk_loop": "<i8", "first": "<i8", "count": "<i8",
          "error": "<f8", "centre": "<f8", "radius": "<f8", "loop_centre": "<f8",
          "points0": "<f8"}
_pending: list = []  # [(folder, key, paths)]: entries written at exit


def folder() -> str | None:
    """The cache folder (not made yet), or None when the cache is off."""
    return cache_folder("CGENGINE_PATH_CACHE", "paths")


def levels(loops: list[np.ndarray], periods, key, color, finest: float):
    """engine.core.paths.build_levels(loops, periods, key, color, finest), read back from the
    cache when these loops were built before (the finest level's points with it), else built
    and kept."""
    from engine.core.paths import build_levels

    name = _key(loops, periods, finest)
    if name is None:
        return build_levels(loops, periods, key, color, finest)
    paths = _lookup(name, loops, periods, key, color)
    finest_read = paths is not None and 0 in paths._points
    if paths is None:
        paths = build_levels(loops, periods, key, color, finest)
    paths.stored = _StoredLevels(folder(), name, paths.first, paths.count)
    # written at exit (an entry read without the finest level: again if this run samples it;
    # the levels it samples that are not kept yet); only the latest scene's waits, an earlier
    # one's is written now: a long run holds one scene's paths for the cache
    if _pending:
        flush()
    else:
        atexit.register(flush)
    _pending.append((folder(), name, paths, finest_read))
    return paths


def flush() -> None:
    """Write the waiting entries (errors are logged at debug level; Ctrl-C while they are
    written at exit drops the rest, without a traceback)."""
    def kept(place, name) -> bool:
        return os.path.exists(os.path.join(place, name + _SUFFIX))

    def payload(item):
        place, name, paths, level = item
        if level is not None:  # a coarser level, once
            return None if kept(place, name) else pack_arrays([("points", paths._points[level])])
        if kept(place, name) and (finest_read[name] or 0 not in paths._points):
            return None  # read back, and nothing it lacked was sampled
        arrays = [(field, getattr(paths, field)) for field in _TYPES if field != "points0"]
        arrays += [(f"pieces{k}", np.asarray(p, np.int64)) for k, p in enumerate(paths.pieces)]
        if 0 in paths._points:
            arrays.append(("points0", paths._points[0]))
        return pack_arrays(arrays)

    items, finest_read = [], {}
    for place, name, paths, finest_read[name] in _pending:
        items.append((place, name, paths, None))
        items += [(place, _level_name(name, k), paths, k) for k in sorted(paths._points) if k]
    _pending.clear()
    write_pending(items, "path cache", _SUFFIX, _MAGIC, crc32, payload, MAX_ENTRIES,
                  MAX_BYTES)


def _level_name(name: str, level: int) -> str:
    return f"{name}-{level}"


class _StoredLevels:
    """PathLevels.stored for one entry: a coarser level's points read back from its own entry
    (None when it is not kept, or not usable: removed, and the level sampled instead)."""

    def __init__(self, place: str | None, name: str, first: np.ndarray, count: np.ndarray):
        self.place, self.name, self.first, self.count = place, name, first, count

    def __call__(self, level: int):
        if level == 0 or self.place is None:
            return None  # the finest level comes with the chunks' entry
        return read_usable(self.place, _level_name(self.name, level) + _SUFFIX, _MAGIC, crc32,
                           lambda payload: self._points(payload, level), "path cache")

    def _points(self, payload, level: int) -> np.ndarray:
        arrays = dict(unpack_arrays(payload)[0])
        points = arrays.get("points")
        first, count = self.first[:, level], self.count[:, level]
        if (set(arrays) != {"points"} or points.dtype != np.float64
                or points.shape != (int(count.sum()), 3) or (first + count > len(points)).any()
                or not np.isfinite(points).all()):
            raise ValueError(f"its points are not level {level}'s strips")
        return points


# ---------------------------------------------------------------------- entries

def _key(loops, periods, finest: float) -> str | None:
    """The entry name of these loops, or None (the cache off, or too few segments to keep)."""
    if sum(len(loop) for loop in loops) < MIN_SEGMENTS or folder() is None:
        return None
    counts = np.array([len(loop) for loop in loops], np.int64)
    points = np.concatenate([np.asarray(loop, np.float64).reshape(-1, 3) for loop in loops])
    return entry_key((source_digest(_BUILDER_MODULES), np.__version__.encode(),
                      np.float64(finest).tobytes(), counts.tobytes(),
                      np.asarray(periods, np.float64).tobytes(), points.tobytes()))


def _lookup(name: str, loops, periods, key, color):
    """The PathLevels of entry ``name`` (None on a miss or an unusable entry)."""
    return read_usable(folder(), name + _SUFFIX, _MAGIC, crc32,
                       lambda payload: _paths(dict(unpack_arrays(payload)[0]), loops, periods,
                                              key, color), "path cache")


def _paths(arrays: dict, loops, periods, key, color):
    """PathLevels of an entry's arrays; ValueError unless they are the chunks of ``loops``:
    every field of its type and shape, indices in range, errors finite and growing with the
    level, counts of at least one chord, and the finest points filling level 0's strips."""
    from engine.core.curves import CurveSet
    from engine.core.paths import PathLevels

    levels = sum(1 for field in arrays if field.startswith("pieces"))
    pieces = [arrays.pop(f"pieces{k}") for k in range(levels)]
    points = arrays.pop("points0", None)
    if (set(arrays) != set(_TYPES) - {"points0"} or not levels
            or any(arrays[f].dtype.str != _TYPES[f] for f in arrays)):
        raise ValueError("not a set of path chunks")
    curves = CurveSet(loops, periods)
    segments, chunks = int(curves.counts.sum()), len(arrays["chunk_loop"])
    shapes = {"seg_chunk": (segments,), "chunk_loop": (chunks,), "first": (chunks, levels),
              "count": (chunks, levels), "error": (chunks, levels), "centre": (chunks, 3),
              "radius": (chunks,), "loop_centre": (len(loops), 3)}
    first, count, error = arrays["first"], arrays["count"], arrays["error"]
    if (any(arrays[f].shape != shape for f, shape in shapes.items())
            or any(p.shape != (segments,) or p.dtype != np.int64 or (p < 1).any()
                   for p in pieces)
            or not _within(arrays["chunk_loop"], len(loops))
            or not _within(arrays["seg_chunk"], chunks)
            or (count < 2).any() or (first < 0).any()
            or not all(np.isfinite(arrays[f]).all() for f in ("error", "centre", "radius",
                                                              "loop_centre"))
            or (np.diff(error, axis=1) < 0).any()):
        raise ValueError("its chunks are not these loops'")
    paths = PathLevels(key, curves, pieces, arrays["seg_chunk"], arrays["chunk_loop"], first,
                       count, error, arrays["centre"], arrays["radius"], arrays["loop_centre"],
                       tuple(color))
    if points is not None:
        if (points.dtype != np.float64 or points.shape != (int(count[:, 0].sum()), 3)
                or (first[:, 0] + count[:, 0] > len(points)).any()
                or not np.isfinite(points).all()):
            raise ValueError("its finest points are not its strips'")
        paths._points[0] = points
    return paths


def _within(index: np.ndarray, n: int) -> bool:
    return not len(index) or (int(index.min()) >= 0 and int(index.max()) < n)
