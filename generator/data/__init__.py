"""Data files shipped with the generator: patch sets found by name.

``generator patch teapot 10 out.3d`` tessellates Newell's teapot (``teapot.patch`` here, written
by :mod:`generator.data.teapot`).  A path that names an existing file always wins, so a
``teapot.patch`` of one's own in the working folder is the one used.
"""

from __future__ import annotations

import os
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: Bundled patch sets by name (the file's stem).
BUNDLED_PATCHES = {"teapot": HERE / "teapot.patch"}
TEAPOT = BUNDLED_PATCHES["teapot"]


def find_patch(name: str) -> str:
    """The file ``name`` when it exists (or names anything at all, so that reading it reports
    what is there); otherwise the bundled patch set of that name (``teapot`` or
    ``teapot.patch``, with no folder part); otherwise ``name`` unchanged, for the reader's
    error."""
    if os.path.lexists(name) or os.sep in name or (os.altsep and os.altsep in name):
        return name
    stem = name[:-len(".patch")] if name.endswith(".patch") else name
    bundled = BUNDLED_PATCHES.get(stem)
    return str(bundled) if bundled is not None and bundled.is_file() else name
