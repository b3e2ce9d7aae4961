"""Files that appear whole or not at all -- and never destroy what the output path is.

A regular file is written to a hidden temporary file in its folder, which is renamed over it only
after everything was written and flushed to disk: an exception, Ctrl-C or a kill never leaves a
partial file at the target path (a kill may leave the hidden ``.NAME.*.tmp`` behind, never a
truncated ``NAME``).  What is at the path is respected:

- a symlink is followed, and its target is what gets replaced (the link stays a link);
- a character device or a FIFO (``/dev/null``, ``/dev/stdout``, a named pipe) is written straight
  through: renaming a temporary over it would turn ``/dev/null`` into a regular file, and a
  non-root user cannot make temporaries in ``/dev`` anyway;
- a directory, a block device or a socket is refused by name;
- an existing file keeps its permissions;
- a long legal name still works: the temporary's name is cut to fit the folder's name limit.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
from pathlib import Path

from engine.core.errors import UsageError

_RANDOM_AND_SUFFIX = 8 + len(".tmp")  # what mkstemp adds after the prefix


def _describe(mode: int) -> str | None:
    """Why a file of this mode cannot be an output, or None when it can."""
    if stat.S_ISDIR(mode):
        return "it is a directory"
    if stat.S_ISBLK(mode):
        return "it is a block device"
    if stat.S_ISSOCK(mode):
        return "it is a socket"
    return None


def temporary_prefix(folder: Path, name: str) -> str:
    """``.NAME.``, NAME cut (in bytes) so that the temporary's whole name fits the folder."""
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    room = max(1, limit - _RANDOM_AND_SUFFIX - 2)
    cut = os.fsencode(name)[:room].decode(sys.getfilesystemencoding(), "ignore")  # whole chars
    return "." + cut + "."


def _resolve(target: Path) -> Path:
    """Where the bytes go: a symlink's final target (also a dangling link's)."""
    return Path(os.path.realpath(target)) if target.is_symlink() else target


@contextlib.contextmanager
def _write_through(target: Path, shown: Path, mode: str):
    try:
        handle = open(target, mode)  # noqa: SIM115 - closed below
    except OSError as exc:
        raise UsageError(f"cannot write {shown}: {exc.strerror or exc}") from None
    try:
        with handle:
            yield handle
            handle.flush()
    except OSError as exc:
        raise UsageError(f"cannot write {shown}: {exc.strerror or exc}") from None


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "wb"):
    """Open the output for ``path``; on success a regular file replaces ``path`` atomically
    (devices and FIFOs are written through, symlinks followed: see the module's docstring).

    Raises:
        UsageError: the folder does not exist or is not writable, or ``path`` is a directory,
            a block device or a socket.  Checked when the context is entered, before any work.
    """
    shown = Path(path)
    try:
        target = _resolve(shown)
        try:
            existing = os.stat(target)
        except FileNotFoundError:
            existing = None
    except OSError as exc:  # a name too long, a loop of links, a folder we may not search
        raise UsageError(f"cannot write {shown}: {exc.strerror or exc}") from None
    if existing is not None:
        refused = _describe(existing.st_mode)
        if refused:
            raise UsageError(f"cannot write {shown}: {refused}")
        if stat.S_ISCHR(existing.st_mode) or stat.S_ISFIFO(existing.st_mode):
            with _write_through(target, shown, mode) as handle:
                yield handle
            return
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=temporary_prefix(folder, target.name),
                                   suffix=".tmp", dir=folder)
    except FileNotFoundError:
        raise UsageError(f"cannot write {shown}: folder {folder} does not exist") from None
    except OSError as exc:
        raise UsageError(f"cannot write {shown}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        if existing is not None:  # an overwritten file keeps its permissions
            os.chmod(tmp, stat.S_IMODE(existing.st_mode))
        else:  # mkstemp creates 0600; give the file what a plain open() would have
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):  # disk full, quota, a vanished folder: the user's to fix
            raise UsageError(f"cannot write {shown}: {exc.strerror or exc}") from None
        raise
