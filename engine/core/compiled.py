"""Importing a module of numba-compiled kernels (``cache=True``) wherever the process runs.

numba keeps compiled code next to the source (``__pycache__``) or, when that is not writable, in
the user's cache folder; with neither -- a system-wide install run by a user without a home, as
``nobody`` -- decorating a cached function raises "cannot cache function ...: no locator
available" and the module does not import.  Then the code is cached in a private folder of the
temporary directory instead, and if even that fails the caller's numpy path is used.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import tempfile

log = logging.getLogger("engine")


def available() -> bool:
    """Whether numba (the ``[fast]`` extra) is installed."""
    return importlib.util.find_spec("numba") is not None


def import_kernels(name: str):
    """The module ``name`` (its functions numba-compiled and cached), or None when numba is not
    installed or nowhere can hold its cache (one warning; the caller falls back to numpy)."""
    if not available():
        return None
    try:
        return importlib.import_module(name)
    except RuntimeError as exc:
        if "cannot cache" not in str(exc):
            raise
    import numba

    numba.config.CACHE_DIR = os.path.join(tempfile.gettempdir(), f"cgengine-numba-{os.getuid()}")
    try:
        return importlib.import_module(name)
    except (RuntimeError, OSError) as exc:
        log.warning("compiled code unavailable (%s); using the numpy path", exc)
        return None
