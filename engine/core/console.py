"""How both command-line tools print warnings: ``warning: ...`` lines on the current stderr.

The handler looks ``sys.stderr`` up at every record instead of keeping the stream it was made
with, so a program (or a test) that swaps stderr and calls ``main()`` again still sees its
warnings, and calling ``configure_logging`` twice adds nothing.
"""

from __future__ import annotations

import logging
import re
import sys

#: control characters (C0, DEL, C1), the bidirectional overrides and the line and paragraph
#: separators: what could move the cursor, recolour the terminal or fake a line of output
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


def printable(text: str) -> str:
    """``text`` safe to print on one terminal line: every control character (newlines, ESC,
    backspace...) written as its ``\\xNN`` / ``\\uNNNN`` escape.  Messages echo paths and
    names taken from files; none of their bytes may drive the terminal."""
    return _UNPRINTABLE.sub(lambda m: ascii(m.group())[1:-1], text)


class _PrintableFormatter(logging.Formatter):
    """``warning: message``, the message made printable."""

    def format(self, record):
        return f"warning: {printable(record.getMessage())}"


class _CurrentStderr(logging.StreamHandler):
    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ assigns it; the property decides
        pass


def configure_logging() -> None:
    """Warnings and above as one ``warning: message`` line each, once per process."""
    root = logging.getLogger()
    if not any(isinstance(h, _CurrentStderr) for h in root.handlers):
        handler = _CurrentStderr()
        # the handler's own level too: a library's logger set to INFO (Dask's) propagates its
        # records here past the root's level
        handler.setLevel(logging.WARNING)
        handler.setFormatter(_PrintableFormatter())
        root.addHandler(handler)
    root.setLevel(logging.WARNING)


class KeptWarnings(logging.Handler):
    """Collects the messages of warnings while attached (engine info's report, --strict)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def process_seconds() -> float | None:
    """Seconds since this process started (the kernel's own start time, so the interpreter's
    start-up and every import count), or None where that cannot be read (not Linux)."""
    import os
    import time

    try:
        with open("/proc/self/stat", "rb") as stat:
            fields = stat.read().rsplit(b")", 1)[1].split()
        ticks = os.sysconf("SC_CLK_TCK")
        return time.clock_gettime(time.CLOCK_BOOTTIME) - int(fields[19]) / ticks
    except (OSError, ValueError, IndexError, AttributeError):
        return None
