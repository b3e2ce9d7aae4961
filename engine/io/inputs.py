"""Opening input files: regular files only, and never a hang.

Opening a FIFO for reading blocks until someone writes to it, and ``/dev/zero`` or
``/dev/urandom`` never end: a scene, model, patch file or texture naming one would hang the
command.  ``open_input`` opens without blocking, checks on the open descriptor (no race between
a check and the open) that it is a regular file, and only then reads as usual.  What it refuses
raises ``NotRegularFile``, an ``OSError`` whose ``strerror`` the readers' existing messages
already print ("cannot read model: is not a regular file (a FIFO)").
"""

from __future__ import annotations

import contextlib
import contextvars
import fcntl
import os
import stat

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


_MIB = 1024 * 1024


#: The folder a render-farm worker unpacked a scene's files into (``engine.render.cluster``):
#: an absolute path the scene names is looked up under it, as the files were on the client.
_ROOT: contextvars.ContextVar[str | None] = contextvars.ContextVar("engine_input_root",
                                                                  default=None)


@contextlib.contextmanager
def rooted_at(root: str):
    """Within the block, absolute paths a scene names are found under ``root``."""
    token = _ROOT.set(os.fspath(root))
    try:
        yield
    finally:
        _ROOT.reset(token)


def rooted(path: str) -> str:
    """``path``, under the current root (see :func:`rooted_at`) when it is absolute."""
    root = _ROOT.get()
    if root is None or not os.path.isabs(path) or path.startswith(root + os.sep):
        return path
    return os.path.join(root, path.lstrip(os.sep))


class NotRegularFile(OSError):
    """An input path that is not a regular file."""


def describe_kind(mode: int) -> str:
    """What a non-regular file is, in words ("a FIFO")."""
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def open_input(path: str | os.PathLike):
    """A binary file object for reading ``path``, which must be a regular file.

    Returns (file object, size in bytes).  Raises NotRegularFile, or the OSError of the open."""
    name = os.fspath(path)
    fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = describe_kind(info.st_mode)
            raise NotRegularFile(0, f"is not a regular file ({kind})", name)
        flags = fcntl.fcntl(fd, fcntl.F_GETFL)
        fcntl.fcntl(fd, fcntl.F_SETFL, flags & ~os.O_NONBLOCK)
        return os.fdopen(fd, "rb"), info.st_size
    except BaseException:
        os.close(fd)
        raise


def read_at_most(handle, expected: int, limit: int) -> bytes:
    """At most ``limit`` bytes of ``handle``: the ``expected`` size (the file's st_size) and one
    more in one read, then 1 MiB at a time (a pipe, a growing file).  ``read(limit)`` would make
    a ``limit``-byte buffer for every file, however small."""
    parts, total, want = [], 0, min(expected, limit - 1) + 1
    while total < limit:
        chunk = handle.read(min(want, limit - total))
        if not chunk:
            break
        parts.append(chunk)
        total += len(chunk)
        want = _MIB
    return b"".join(parts)
