"""The project's one exception hierarchy.

Every error a user can cause is an :class:`EngineError`.  The command-line tools catch it, print
``str(error)`` as one line on stderr and exit with code 2.  Any other exception is a bug.

``str(error)`` starts with the source position when there is one (``file:line:col: message``), so
editors and CI logs can jump to it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class SourcePos:
    """Where in a file something is: 1-based line and column (0 = unknown)."""

    path: str
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        text = self.path
        if self.line:
            text += f":{self.line}"
            if self.column:
                text += f":{self.column}"
        return text


class EngineError(Exception):
    """Base of every error the user can cause; ``pos`` says where, when known."""

    def __init__(self, message: str, pos: SourcePos | None = None):
        super().__init__(message)
        self.message = message
        self.pos = pos

    def __str__(self) -> str:
        one_line = " ".join(self.message.split())
        return f"{self.pos}: {one_line}" if self.pos else one_line


class FormatError(EngineError):
    """A file does not follow its format (a model, a patch, a scene)."""


class MissingFileError(FormatError):
    """A file a scene names is not there (in any folder looked in): for a model or a texture a
    warning and a fallback, not the end of the load (an error under --strict)."""


class UsageError(EngineError):
    """A command line or an API call has wrong arguments."""


class RegistryError(EngineError):
    """An unknown name was asked of a registry; the message lists what is available."""


class PluginError(EngineError):
    """A plugin is malformed or clashes with another (e.g. a duplicate name)."""


class BudgetError(EngineError):
    """A request would need more memory than allowed; the message carries the estimate."""


class BackendError(EngineError):
    """A render backend could not start or take the scene's resources (e.g. no GL context)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is so that its clean-ups run as for Ctrl-C (the
    command-line tools exit 143 on it, 130 on a plain KeyboardInterrupt)."""
