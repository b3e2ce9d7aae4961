"""Files that appear whole or not at all.

Output goes to a hidden temporary file in the target folder, which is renamed over the target only
after everything was written and flushed to disk.  An exception, Ctrl-C or a kill therefore never
leaves a partial file at the target path (a kill may leave the hidden ``.NAME.*.tmp`` behind,
never a truncated ``NAME``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from engine.core.errors import UsageError


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, mode: str = "wb"):
    """Open a temporary file beside ``path``; on success it replaces ``path`` atomically.

    Raises:
        UsageError: the folder does not exist, is not writable, or ``path`` is a folder.  This is
            checked when the context is entered, before any work is done.
    """
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"cannot write {target}: it is a directory")
    folder = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except FileNotFoundError:
        raise UsageError(f"cannot write {target}: folder {folder} does not exist") from None
    except OSError as exc:
        raise UsageError(f"cannot write {target}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        # mkstemp creates 0600; give the file the permissions a plain open() would have.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):  # disk full, quota, a vanished folder: the user's to fix
            raise UsageError(f"cannot write {target}: {exc.strerror or exc}") from None
        raise
