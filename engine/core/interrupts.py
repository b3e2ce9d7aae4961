"""Ctrl-C and SIGTERM as exceptions that are not lost.

The command-line tools turn SIGINT and SIGTERM into KeyboardInterrupt and Terminated, raised
where the main thread is, so that every clean-up on the way out runs.  Python runs a signal's
handler at the next bytecode the main thread executes -- and when that is inside a ``__del__``
or a weakref callback, the exception is reported as "ignored" and the program goes on: an
``engine render --workers 3`` told to stop went on drawing frames (caught once in about a
hundred runs, tests/test_render_farm.py's interrupt test waiting out its 60 s).  So
:func:`handler` also keeps the signal as pending, and the loops that go on for long call
:func:`check` once per frame, which raises it again; the tool marks it :func:`taken` when
its own handler has it.  A pending signal is raised again only there, never in a clean-up.
"""

from __future__ import annotations

import signal

from engine.core.errors import Terminated

_pending: int | None = None  # the signal raised and not yet taken by the tool's handler


def _exception(signum: int) -> KeyboardInterrupt:
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def handler(signum, frame) -> None:
    """The signal handler the tools install for SIGINT and SIGTERM."""
    global _pending
    _pending = signum
    raise _exception(signum)


def check() -> None:
    """Raise the signal a handler raised where Python dropped it (see the module docstring)."""
    if _pending is not None:
        raise _exception(_pending)


def taken() -> None:
    """The tool has the interrupt in hand: nothing is pending any more."""
    global _pending
    _pending = None
