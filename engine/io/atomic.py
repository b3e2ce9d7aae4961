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

Only ``os`` and ``stat``: ``generator plane 1 1`` starts in about 0.14 s, and pathlib and
tempfile were 15 ms of it (issue 16).  The temporary is made as ``tempfile.mkstemp`` makes it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import sys

from engine.core.errors import UsageError

_RANDOM_AND_SUFFIX = 8 + len(".tmp")  # what the temporary's name adds after the prefix
#: mkstemp's flags: created here and now (never an existing file or a planted link), closed on
#: exec, mode 0600 until the output is complete
_CREATE = (os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
           | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0))


def _describe(mode: int) -> str | None:
    """Why a file of this mode cannot be an output, or None when it can."""
    if stat.S_ISDIR(mode):
        return "it is a directory"
    if stat.S_ISBLK(mode):
        return "it is a block device"
    if stat.S_ISSOCK(mode):
        return "it is a socket"
    return None


def temporary_prefix(folder, name: str) -> str:
    """``.NAME.``, NAME cut (in bytes) so that the temporary's whole name fits the folder."""
    try:
        limit = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    room = max(1, limit - _RANDOM_AND_SUFFIX - 2)
    cut = os.fsencode(name)[:room].decode(sys.getfilesystemencoding(), "ignore")  # whole chars
    return "." + cut + "."


def _resolve(target: str) -> str:
    """Where the bytes go: a symlink's final target (also a dangling link's)."""
    return os.path.realpath(target) if os.path.islink(target) else target


def _temporary(folder: str, prefix: str) -> tuple[int, str]:
    """A new file ``PREFIX`` + 8 random hex digits + ``.tmp`` in ``folder``, open for writing
    (mkstemp's contract)."""
    for _ in range(100):
        name = os.path.join(folder, prefix + os.urandom(4).hex() + ".tmp")
        try:
            return os.open(name, _CREATE, 0o600), name
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no unused temporary name", folder)


@contextlib.contextmanager
def _write_through(target: str, shown: str, mode: str):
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
    shown = os.fspath(path)
    try:
        # a trailing slash names the same file for pathlib (and the message shows it as typed)
        target = _resolve(shown.rstrip("/") or shown)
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
    folder = os.path.dirname(target) or "."
    try:
        fd, tmp = _temporary(folder, temporary_prefix(folder, os.path.basename(target)))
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
        else:  # created 0600; give the file what a plain open() would have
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
