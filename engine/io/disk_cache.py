"""What the on-disk caches (scene_cache: parsed world files; texture_cache: decoded images and
their mip levels; mesh_cache: parsed models; path_cache: a scene's path chunks) share: where
they live, which folders and files they trust, how an entry is written and read back whole or
not at all (:func:`read_usable`, :func:`write_pending`), and the one format of entries made of
arrays (:func:`pack_arrays`, checked with :func:`crc32`).

An entry is ``magic``, a digest of the payload, the payload.  It is written to a temporary file
of its own (O_EXCL, mode 0600) and renamed into place, so a reader never sees half of one; it
is read only from a folder of this user's that nobody else may write, only when it is a regular
file of this user's (not followed through a symlink, a FIFO never waited on), and only when its
digest matches.  A folder is pruned to a number of entries and of bytes, the least recently
used first (reading an entry marks it used).
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import stat
import sys
import zlib

log = logging.getLogger("engine.io")

#: what reading or using an entry raises when it is missing, foreign, damaged or lying
ENTRY_ERRORS = (OSError, ValueError, KeyError, TypeError, IndexError)


def cache_folder(variable: str, name: str) -> str | None:
    """The folder named by the environment ``variable`` (None when it says ``off``), else
    ``$XDG_CACHE_HOME/cg-scene-engine/<name>``, else ``~/.cache/cg-scene-engine/<name>``
    (not made yet)."""
    given = os.environ.get(variable)
    if given is not None:
        return None if given.strip().lower() in ("", "off", "0", "no") else given
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(home, "cg-scene-engine", name)


def entry_key(parts) -> str:
    """An entry's name: BLAKE2b of ``parts`` (bytes), each after its length, so no two lists
    of parts run together into the same bytes."""
    h = hashlib.blake2b(digest_size=20)
    for part in parts:
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return h.hexdigest()


@functools.cache
def source_digest(modules: tuple[str, ...]) -> bytes:
    """A digest of the source files of ``modules`` (imported here), once a process: a key part
    that makes an entry written by other code never read."""
    h = hashlib.blake2b(digest_size=20)
    for module in modules:
        __import__(module)
        with open(sys.modules[module].__file__, "rb") as source:
            h.update(source.read())
    return h.digest()


def private(place: str) -> bool:
    """Whether ``place`` is a folder of this user's that no one else may write (never where
    files have no owner to check: there the caches are not used)."""
    if not hasattr(os, "getuid"):
        return False
    info = os.stat(place)
    return (stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()
            and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _open_entry(path: str):
    """The entry file at ``path`` opened for reading, once it is known to be a regular file of
    this user's (not followed through a symlink; a FIFO is never waited on)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    entry = os.fdopen(os.open(path, flags | getattr(os, "O_NONBLOCK", 0)), "rb")
    info = os.fstat(entry.fileno())
    if not stat.S_ISREG(info.st_mode) or info.st_uid != os.getuid():
        entry.close()
        raise ValueError("not a regular file of this user's")
    return entry


def read_entry(path: str, magic: bytes, digest) -> memoryview:
    """The payload of the entry at ``path``, checked with ``digest`` (payload -> bytes).
    Raises OSError or ValueError when it is missing, not a regular file of this user's, not an
    entry of this kind, or damaged."""
    with _open_entry(path) as entry:
        blob = memoryview(entry.read())
    size = len(digest(b""))
    if blob[:len(magic)] != magic or len(blob) < len(magic) + size:
        raise ValueError("not an entry of this cache")
    stored, payload = blob[len(magic):len(magic) + size], blob[len(magic) + size:]
    if digest(payload) != stored:
        raise ValueError("its digest does not match")
    os.utime(path)  # recently used
    return payload


def peek_entry(path: str, magic: bytes, digest_size: int, count: int) -> bytes:
    """At most the first ``count`` bytes of the payload of the entry at ``path``, its digest not
    checked (that is for :func:`read_entry`, when the payload is used): a size written ahead
    of the payload, read without reading the rest.  Raises OSError or ValueError as
    read_entry does, short of the digest."""
    with _open_entry(path) as entry:
        head = entry.read(len(magic) + digest_size + count)
    if head[:len(magic)] != magic or len(head) < len(magic) + digest_size:
        raise ValueError("not an entry of this cache")
    return head[len(magic) + digest_size:]


def crc32(payload) -> bytes:
    """The digest of the array caches' entries: nothing in them is run, so a digest against
    tampering buys nothing there, and CRC-32 takes a third of BLAKE2b's time."""
    return zlib.crc32(payload).to_bytes(4, "little")


def read_usable(place: str, name: str, magic: bytes, digest, use, what: str,
                errors=ENTRY_ERRORS):
    """``use(payload)`` of the entry ``name`` of the folder ``place``, or None: on a miss, in a
    folder that is not private, or when reading or using it raises one of ``errors`` -- then
    the entry is removed (logged at debug level, ``what`` naming the cache) and made anew."""
    path = os.path.join(place, name)
    try:
        if not private(place):
            return None
        return use(read_entry(path, magic, digest))
    except errors as exc:
        log.debug("%s: %s not used (%s)", what, path, exc)
        if not isinstance(exc, FileNotFoundError):
            remove(path)
        return None


def write_pending(pending: list, what: str, suffix: str, magic: bytes, digest, payload,
                  entries: int, size: int | None = None) -> None:
    """Write the entries waiting in ``pending`` -- (folder, key, ...) each, its payload
    ``payload(item)`` (None: nothing to write) -- then prune each folder written to ``entries``
    and ``size``.  Errors are logged at debug level (``what`` naming the cache); Ctrl-C while
    they are written at exit drops the rest, without a traceback."""
    written = set()
    while pending:
        item = pending.pop()
        place, key = item[0], item[1]
        try:
            data = payload(item)
            if data is None:
                continue
            write_entry(place, key + suffix, magic, data, digest)
            written.add(place)
        except (OSError, ValueError, MemoryError) as exc:
            log.debug("%s: not written in %s (%s)", what, place, exc)
        except KeyboardInterrupt:
            pending.clear()
            return
    for place in written:
        try:
            prune(place, suffix, entries, size)
        except OSError as exc:
            log.debug("%s: %s not pruned (%s)", what, place, exc)


def write_entry(place: str, name: str, magic: bytes, payload, digest) -> None:
    """Write ``payload`` (bytes-like) as the entry ``name`` of the folder ``place`` (made,
    private, when missing).  Raises OSError when the folder is not private or the disk says
    no; nothing half-written is left."""
    os.makedirs(place, mode=0o700, exist_ok=True)
    if not private(place):
        raise OSError(f"{place} is not a private folder of this user's")
    temporary = os.path.join(place, f".{name}.{os.getpid()}.tmp")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    handle = os.open(temporary, flags, 0o600)
    try:
        with os.fdopen(handle, "wb") as entry:
            entry.write(magic)
            entry.write(digest(payload))
            entry.write(payload)
        os.replace(temporary, os.path.join(place, name))
    except BaseException:
        remove(temporary)
        raise


def prune(place: str, suffix: str, entries: int, size: int | None = None) -> None:
    """Keep at most ``entries`` entries (names ending in ``suffix``) and ``size`` bytes of
    them in ``place``: the least recently used go first."""
    found = []
    with os.scandir(place) as listing:
        for entry in listing:
            if entry.name.endswith(suffix) and entry.is_file(follow_symlinks=False):
                info = entry.stat(follow_symlinks=False)
                found.append((info.st_mtime, info.st_size, entry.path))
    found.sort(reverse=True)  # the most recently used first
    total = 0
    for rank, (_, nbytes, path) in enumerate(found):
        total += nbytes
        if rank >= entries or (size is not None and total > size):
            remove(path)


#: the element types an array entry may hold (nothing that numpy would read as objects)
ARRAY_TYPES = frozenset({"|u1", "<u4", "<i4", "<i8", "<f4", "<f8"})


def pack_arrays(arrays, **extra) -> bytes:
    """A payload of named arrays: a JSON header (each array's name, type and shape, and the
    ``extra`` fields) after its length, then the arrays' bytes in order.  ``arrays``:
    (name, array) pairs of :data:`ARRAY_TYPES` (a big-endian machine's arrays are of none of
    them: its entries are never read back)."""
    import numpy as np

    arrays = [(name, np.ascontiguousarray(a)) for name, a in arrays]
    header = json.dumps({"arrays": [[name, a.dtype.str, list(a.shape)] for name, a in arrays],
                         **extra}).encode()
    return b"".join([len(header).to_bytes(4, "little"), header,
                     *(a.tobytes() for _, a in arrays)])


def unpack_arrays(payload, copy: bool = False) -> tuple[list, dict]:
    """([(name, array), ...], the header's other fields) of a :func:`pack_arrays` payload: the
    arrays read-only views of it (``copy``: arrays of their own).  Raises ValueError unless
    the header is a list of distinct names of known types and shapes that fill the payload
    exactly (what the names and shapes must be is the caller's to check)."""
    import numpy as np

    size, listed, header = _array_header(payload)
    offset, arrays = 4 + size, []
    for name, dtype, shape in listed:
        count = int(np.prod(shape, dtype=np.int64))
        nbytes = count * np.dtype(dtype).itemsize
        if offset + nbytes > len(payload):
            raise ValueError("shorter than its arrays")
        array = np.frombuffer(payload, dtype, count, offset).reshape(shape)
        arrays.append((name, array.copy() if copy else array))
        offset += nbytes
    if offset != len(payload):
        raise ValueError("longer than its arrays")
    return arrays, header


def peek_arrays(path: str, magic: bytes, digest_size: int, limit: int = 4096) -> list:
    """[[name, type, shape], ...] of the :func:`pack_arrays` entry at ``path``, from a header of
    at most ``limit`` bytes, nothing else read (its digest unchecked: :func:`peek_entry`)."""
    return _array_header(peek_entry(path, magic, digest_size, 4 + limit))[1]


def _array_header(payload) -> tuple[int, list, dict]:
    """(its size, [[name, type, shape], ...], the other fields) of a pack_arrays header."""
    size = int.from_bytes(payload[:4], "little")
    if not 0 < size <= len(payload) - 4:
        raise ValueError("no header")
    header = json.loads(bytes(payload[4:4 + size]))
    listed = header.pop("arrays") if isinstance(header, dict) else None
    if not isinstance(listed, list) or len({str(e[0]) for e in listed}) != len(listed):
        raise ValueError("not a list of distinct arrays")
    for name, dtype, shape in listed:
        if (dtype not in ARRAY_TYPES or not isinstance(shape, list)
                or not all(isinstance(n, int) and n >= 0 for n in shape)):
            raise ValueError(f"{name}: not an array of a known type and shape")
    return size, listed, header
