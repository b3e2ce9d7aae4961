"""How both command-line tools print warnings: ``warning: ...`` lines on the current stderr.

The handler looks ``sys.stderr`` up at every record instead of keeping the stream it was made
with, so a program (or a test) that swaps stderr and calls ``main()`` again still sees its
warnings, and calling ``configure_logging`` twice adds nothing.
"""

from __future__ import annotations

import logging
import sys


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
        handler.setFormatter(logging.Formatter("warning: %(message)s"))
        root.addHandler(handler)
    root.setLevel(logging.WARNING)


class KeptWarnings(logging.Handler):
    """Collects the messages of warnings while attached (engine info's report, --strict)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())
