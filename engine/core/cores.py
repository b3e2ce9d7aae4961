"""How many cores this process may use, for the render farm and the soft rasterizer's threads."""

from __future__ import annotations

import contextlib
import os


def machine_cores() -> int:
    """The cores this process may run on (a container's or taskset's limit, not the host's)."""
    with contextlib.suppress(AttributeError):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)
